<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile of glider_ros: the DDS transport on the loopback interface only (UDPv4 on
  127.0.0.1, discovery multicast kept on that interface) plus shared memory, so that a graph
  is invisible from the network. ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST alone still binds
  UDP sockets on 0.0.0.0. Use it with (README "Loopback only"):

    export FASTRTPS_DEFAULT_PROFILES_FILE=<this file> ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET

  (SUBNET: the range LOCALHOST makes rmw_fastrtps open further sockets on every interface;
  with this profile no packet leaves the loopback interface whatever the range.)

  The shared-memory transport's health check waits 30 s (Fast DDS's default: 1 s): a process
  that does not run for 1 s (a recorder SIGSTOPped or starved on a loaded machine) had its
  ports declared dead by the other processes, which then re-created them; in that race a
  writer went on pushing into a port nobody read, and every sample after it, the
  resends included, was dropped without a loss reported (a bag whose /clock ended at the
  stall, test/test_graph_lossless.py). config/fastdds_shm.xml is the same for a process
  started without a profile (glider_ros.isolation.default_profile).

  Writers send a heartbeat every 0.1 s while a reader has not acknowledged a sample (Fast
  DDS's default: 3 s): a node that stops waits until its subscribers acknowledged what it
  published (glider_ros.ros.node_params.deliver_published), 0.1 s instead of 3 s.

  Writers and readers keep as many samples as their QoS history depth says (max_samples 0:
  no limit of its own; Fast DDS's default, 5000, cut the 10000 of the graph's streams and of
  the recorder's queue_depth to 5000 without a word: a stalled recorder lost what came after).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>glider_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>glider_shm</transport_id>
        <type>SHM</type>
        <healthy_check_timeout_ms>30000</healthy_check_timeout_ms>
      </transport_descriptor>
    </transport_descriptors>
    <data_writer profile_name="glider_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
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
    <participant profile_name="glider_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>glider_shm</transport_id>
          <transport_id>glider_loopback_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
