"""status_node and its ROS-free text helpers."""
