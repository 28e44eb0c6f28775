"""Thin rclpy node adapters around glider_ros.model."""
