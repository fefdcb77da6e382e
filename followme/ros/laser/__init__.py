"""laser_node and its rviz markers / people poses."""
