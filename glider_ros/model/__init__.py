"""Pure numpy/scipy core (thesis equations); imports no rclpy and no message package."""
