"""Every QoS profile of the glider graph, named in one place (STYLE.md item 8).

- Streams that a recorder or the lockstep barrier must not lose (state, command, set-point
  updates) are reliable keep-last with a depth of several periods: a reader that falls a
  few periods behind still gets every sample, a dead reader never blocks the writer.
- Mission data a late joiner needs are transient-local ("latched"): the mission status
  depth 1, the set-point depth 10 (see SETPOINT).
- ``/clock`` is what rclpy's TimeSource subscribes with: best effort, keep-last 1. The
  publisher is reliable, which is compatible with a best-effort reader.
"""

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

#: samples a writer keeps for a slow reader: about 1 s of lockstep at 100x with a 0.1 s
#: period (a runner or recorder that falls behind that far starts losing samples)
STREAM_DEPTH = 1000

#: odom, internal_state: one sample per control period
STATE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                   reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)

#: actuator_cmd: one per control period, the lockstep barrier waits for it
COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)

#: guidance_status: latched, so a node started late gets the current mission state
STATUS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: setpoint: latched too, but with a few samples of history so that a recorder reading
#: slower than guidance writes (lockstep) still gets every one; a late joiner's last sample
#: is the current set-point
SETPOINT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: target (user -> guidance): reliable, a target is never dropped silently
TARGET = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)

#: /clock as published by the simulator (rclpy's TimeSource reads best effort depth 1)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                   reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)
