"""MCAP bags in the rosbag2 layout: writing, reading, recovery, replay and analysis."""
