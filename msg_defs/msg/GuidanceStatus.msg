# Mission status published by the guidance node.

# Mission states
# no target: nothing to do
uint8 STATE_IDLE=0
# flying toward the target
uint8 STATE_TRANSIT=1
# target reached, passed or unreachable (outcome decided): climbing to the surface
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

# Mission outcomes; same numbers as glider_ros.model.outcome.Outcome
# not decided yet (no mission, or in flight)
uint8 OUTCOME_NONE=0
# came within the reach radius (2D) / entered the proximity cylinder (3D)
uint8 OUTCOME_REACHED=1
# passed the target farther than the reach radius (miss_distance)
uint8 OUTCOME_MISSED=2
# known not to be reachable (outcome_reason); the glider surfaces
uint8 OUTCOME_UNREACHABLE=3
# guidance lost, cancelled, halted, a node died (outcome_reason)
uint8 OUTCOME_ABORTED=4
# the time limit passed before the mission ended
uint8 OUTCOME_TIMEOUT=5
# a glide schedule (no target) ran to its end
uint8 OUTCOME_FINISHED=6

# Outcome reasons; same numbers as glider_ros.model.outcome.OutcomeReason
uint8 REASON_NONE=0
# unreachable: behind a planar glider, which cannot turn back
uint8 REASON_BEHIND=1
# unreachable: the line of sight is steeper than the glide allows
uint8 REASON_TOO_STEEP=2
# unreachable: the current is faster than the glider
uint8 REASON_AGAINST_CURRENT=3
# aborted: the controller lost the guidance and flew to the surface
uint8 REASON_GUIDANCE_LOST=4
# aborted: the run was stopped
uint8 REASON_CANCELLED=5
# aborted: the simulation halted (state diverged, above the surface)
uint8 REASON_HALTED=6
# aborted: a node of the graph exited
uint8 REASON_NODE_DIED=7
# timeout: the scenario's simulated time limit
uint8 REASON_TIME_LIMIT=8
# timeout: the runner's wall-time limit
uint8 REASON_WALL_LIMIT=9
# aborted: the battery fell below the mission's limit (energy.end_below); the glider surfaced
uint8 REASON_LOW_BATTERY=10
# aborted: no navigation estimate for navigation.lost_after s: glided up to the surface
uint8 REASON_NAVIGATION_LOST=11
# aborted: the battery ran out: the actuators stopped (pump off, shifter holding), the
# simulation ended there
uint8 REASON_BATTERY_EMPTY=12

# one of OUTCOME_*, set as soon as it is decided (mission_state may still be SURFACING)
uint8 outcome

# one of REASON_*
uint8 outcome_reason

# m: closest approach to the target of a reached or missed pass (NaN otherwise)
float64 miss_distance

# rad: crab angle of the 3D guidance in moving water, the heading it commands minus the course
# over ground to the target (it allows for its current estimate); 0 in still water, without
# compensation and in the vertical plane
float64 crab_angle

# the kinds of the guidance events of the step this status reports (glider_ros.model.guidance
# GuidanceEvent kinds: turn_complete, dive, surfacing, boundary, mode, ...), in order; empty
# when nothing happened (the metrics read them: docs/CONTRACT.md)
string[] events
