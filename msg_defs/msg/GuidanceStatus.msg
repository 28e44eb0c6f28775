# Mission status published by the guidance node.

# Mission states
# no target: nothing to do
uint8 STATE_IDLE=0
# flying toward the target
uint8 STATE_TRANSIT=1
# target reached or passed: climbing to the surface
uint8 STATE_SURFACING=2
# mission over (at the surface after the target)
uint8 STATE_COMPLETE=3

# stamp: sim time of the status; frame_id: odom
std_msgs/Header header

# one of STATE_*
uint8 mission_state

# current course mode, one of GlideSetpoint MODE_*
uint8 mode

# m: horizontal distance from the glider to the target
float64 distance_to_target

# the target as accepted, converted to frame odom (ENU, m)
geometry_msgs/PointStamped target

# human-readable description of the last event
string message
