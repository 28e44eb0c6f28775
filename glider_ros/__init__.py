"""glider_ros: ROS 2 Jazzy node graph for a simulated buoyancy-driven underwater glider."""
