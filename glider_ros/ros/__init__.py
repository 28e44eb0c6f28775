"""ROS-side helpers shared by the nodes: conversions, QoS profiles, parameters."""
