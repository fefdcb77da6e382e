# sim_node parameters (loaded into the node's private namespace by launch/sim.launch).
# The scenario (map, robot limits, people, gestures) is a YAML file of its own: the `scenario` arg.
dt: 0.02                    # s, the fixed world step (never wall-clock dependent)
camera_period: 0.1          # s of simulated time between frames (10 Hz), a multiple of dt
ground_truth_period: 0.1    # s, sim/ground_truth, sim/people, sim/markers
width: 320                  # a RealSense D415 colour stream scaled to 320 x 240 (fx = fy = 307.5)
height: 240
max_range: 10.0             # m; farther surfaces have colour but depth 0
camera_x: 0.1               # camera_link in base_link (m, rad); the camera is level
camera_y: 0.0
camera_z: 1.2
camera_yaw: 0.0
odom_noise_v: 0.0           # relative std of the executed v / w in the odom frame (0: no drift)
odom_noise_w: 0.0
seed: 0
person_radius: 0.25         # m; every person (the target too) is a disc obstacle of this radius
xy_tolerance: 0.15          # move_base stand-in goal tolerances (m, rad)
yaw_tolerance: 0.2
lookahead: 0.4              # m, pure pursuit
replan_period: 0.5          # s
blocked_timeout: 2.0        # s without a path before a goal aborts
cmd_vel_timeout: 0.5        # s a cmd_vel lasts (used only while no goal is active)
