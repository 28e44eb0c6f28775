"""Every QoS profile of the glider graph, named in one place .

- Streams that a recorder or the lockstep barrier must not lose (state, command, set-point
  updates) are reliable keep-last with a depth of several periods: a reader that falls a
  few periods behind still gets every sample, a dead reader never blocks the writer.
- Mission data a late joiner needs are transient-local ("latched"): the mission status and
  the set-point, with the same deep history as the streams (see STATUS, SETPOINT).
- ``/clock``: rclpy's TimeSource subscribes best effort, keep-last 1; the publisher is
  reliable with a deep history, compatible with it and lossless for a reliable recorder.
"""

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

#: samples a writer (and a reader) keeps for a slow reader: about 7 s of uncapped lockstep
#: (about 1,500 samples/s). A sample the reader's transport dropped is resent only after the
#: writer's next heartbeat (Fast DDS: 3 s), and must still be in the history then (with
#: 1,000, a mission runner starved by two test suites on 2 cores lost 77 of 33,752 samples).
#: The history costs no memory up front (measured: node RSS unchanged).
STREAM_DEPTH = 10000

#: odom, internal_state: one sample per control period
STATE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                   reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)

#: actuator_cmd: one per control period, the lockstep barrier waits for it
COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)

#: guidance_status: latched, so a node started late gets the current mission state (the last
#: sample of the history); the deep history lets a reader starved for seconds (a recorder
#: behind 2D guidance, which publishes every period) still get every one: with 10 samples a
#: 2 s SIGSTOP of the recorder lost 767 of them (test_graph_lossless.py)
STATUS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: setpoint: latched too, with the same deep history (a late joiner's last sample is the
#: current set-point)
SETPOINT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: follow_waypoints feedback (one per guidance period of a mission): reliable with the stream
#: history, so that a client behind an uncapped lockstep graph gets every one (rclpy's
#: default, depth 10, lost 878 of 16,316 to glider-mission on a loaded machine)
FEEDBACK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
#: target (user -> guidance): reliable, a target is never dropped silently; volatile, the most
#: forgiving reader (it matches volatile and transient-local writers, e.g. ros2 topic pub)
TARGET = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)

#: /clock as published by the simulator (rclpy's TimeSource reads best effort depth 1; the
#: writer's history is for a reliable reader such as the recorder)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                   reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)

#: /clock_owner (each simulator's claim, glider_ros.ros.clock_owner): latched, one per writer
CLAIM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                   reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: /tf (odom -> base_link, one per state sample): reliable volatile as tf2_ros' broadcaster,
#: with the stream history so that a recorder loses none
TF = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.VOLATILE)

#: /tf_static: tf2_ros' static broadcaster profile (reliable, transient local, keep last 1)
TF_STATIC = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: glider_markers, mission_markers (MarkerArray): latched, the latest array of each topic
#: reaches a viewer started late. A history of 100 arrays (one per 10 s of sim time: over
#: 10 s of uncapped lockstep) so that a recorder starved for seconds loses none (with 1, a
#: 2 s stall lost 6); not the stream depth, as each array holds the whole path so far
MARKERS_DEPTH = 100
MARKERS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=MARKERS_DEPTH,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: mission_path, mission_legs (the waypoint plan in flight): latched, each new goal or
#: re-plan one message; a short history so that a recorder starved for seconds still has
#: each plan of a mission re-planned in quick succession, the last one the current plan
PLAN = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                  reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: /diagnostics: diagnostic_updater's publisher profile (reliable, volatile, keep last 10)
DIAGNOSTICS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
