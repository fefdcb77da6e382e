# move_base for a person follower: the robot's starting point (launch/navigation.launch loads it into
# move_base's private namespace). The follower (followme.ros.follower) sends a stand-off goal at most
# every goal_min_period while the target walks; each new goal replans once (planner_frequency 0), and
# DWA keeps driving meanwhile, so the robot does not stop and go.
base_global_planner: navfn/NavfnROS
base_local_planner: dwa_local_planner/DWAPlannerROS
controller_frequency: 10.0    # Hz of simulated time; the simulator's lock-step expects cmd_vel at it
planner_frequency: 0.0        # plan once per goal (and when the controller fails); goals come often
planner_patience: 3.0         # s without a valid plan before the recoveries
controller_patience: 3.0      # s without a valid command before the recoveries
max_planning_retries: 5       # then ABORTED: the follower retries with back-off
oscillation_timeout: 0.0
shutdown_costmaps: false
# no rotation in place to clear the costmap: it turns the camera away from the person
clearing_rotation_allowed: false
recovery_behavior_enabled: true
recovery_behaviors:
  - {name: conservative_reset, type: clear_costmap_recovery/ClearCostmapRecovery}
  - {name: aggressive_reset, type: clear_costmap_recovery/ClearCostmapRecovery}
conservative_reset:
  reset_distance: 2.0
  layer_names: [obstacle_layer]
aggressive_reset:
  reset_distance: 0.5
  layer_names: [obstacle_layer]

NavfnROS:
  allow_unknown: true
  default_tolerance: 0.3      # m; a goal on an inflated cell plans to the nearest free one

DWAPlannerROS:
  # the simulator's base (test/scenarios: v_max 0.5 m/s, w_max 1.0 rad/s); the follower's v_max
  # (d_safe) must match max_vel_x on the robot
  max_vel_x: 0.5
  min_vel_x: 0.0
  max_vel_y: 0.0
  min_vel_y: 0.0
  max_vel_trans: 0.5
  min_vel_trans: 0.05
  max_vel_theta: 1.0
  min_vel_theta: 0.3
  acc_lim_x: 1.0
  acc_lim_y: 0.0
  acc_lim_theta: 2.0
  acc_lim_trans: 1.0
  holonomic_robot: false
  xy_goal_tolerance: 0.25
  yaw_goal_tolerance: 0.3
  latch_xy_goal_tolerance: true
  sim_time: 1.5
  vx_samples: 10
  vy_samples: 1
  vth_samples: 20
  controller_frequency: 10.0
  path_distance_bias: 24.0
  goal_distance_bias: 32.0
  occdist_scale: 0.02
  forward_point_distance: 0.325
  stop_time_buffer: 0.2
  scaling_speed: 0.25
  max_scaling_factor: 0.2
  oscillation_reset_dist: 0.05
  prune_plan: true
  publish_traj_pc: false
  publish_cost_grid_pc: false
