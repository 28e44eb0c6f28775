<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile of a glider_ros process started without one (every node, the recorder,
  and glider-mission with any-interface set FASTRTPS_DEFAULT_PROFILES_FILE to this file when
  no profile is named: glider_ros.isolation.default_profile): Fast DDS's built-in
  transports (shared memory, UDPv4 on every interface) with the shared-memory health check
  at 30 s instead of 1 s. With 1 s, a process that does not run for a second (SIGSTOP, a
  starved recorder) has its ports declared dead by the others, which re-create them, and
  in that race a writer can go on pushing into a port nobody reads: every later sample
  from it is dropped, resends included, and no loss is reported (config/fastdds_loopback.xml
  has the same setting). A port's check is the one its reading process created it with.

  Writers and readers keep as many samples as their QoS history depth says (max_samples 0:
  no limit of its own; Fast DDS's default, 5000, cut the 10000 of the graph's streams and of
  the recorder's queue_depth to 5000 without a word: a stalled recorder lost what came after).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>glider_shm</transport_id>
        <type>SHM</type>
        <healthy_check_timeout_ms>30000</healthy_check_timeout_ms>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>glider_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <data_writer profile_name="glider_writer" is_default_profile="true">
      <topic>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_samples_per_instance>0</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
    </data_writer>
    <data_reader profile_name="glider_reader" is_default_profile="true">
      <topic>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_samples_per_instance>0</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
    </data_reader>
    <participant profile_name="glider_shm" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>glider_shm</transport_id>
          <transport_id>glider_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
