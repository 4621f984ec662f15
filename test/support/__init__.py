"""Helpers shared by the tests: ROS 2 isolation and real node processes."""
