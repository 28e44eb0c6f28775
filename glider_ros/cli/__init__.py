"""Console entry points (`glider-<name>` and `ros2 run glider_ros <name>`)."""
