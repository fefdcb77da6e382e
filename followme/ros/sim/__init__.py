"""The simulator's ROS adapters (test harness and demo only, never part of the robot's graph).

sim_node (world, camera, tf, /clock), the move_base stand-in action server, the scenario director
and monitor. They wrap the ROS-free followme.sim; they may import followme.ros, followme.sim and
followme.core, and nothing in followme.ros outside this package imports them.
"""
