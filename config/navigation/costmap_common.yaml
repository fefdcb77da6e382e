# Both costmaps of move_base (loaded into global_costmap/ and local_costmap/ by launch/navigation.launch).
# A round base of the simulator's radius; people and furniture come from the 2D scan, walls also from
# the map (global costmap). The person the robot follows is an obstacle too: the follower's stand-off
# goal (follow_distance 1.5 m before the target) stays outside robot_radius + inflation_radius.
robot_radius: 0.25
transform_tolerance: 0.5      # s; AMCL's map -> odom is post-dated by its transform_tolerance (0.2 s)
obstacle_layer:
  observation_sources: scan
  scan:
    topic: scan
    sensor_frame: laser
    data_type: LaserScan
    marking: true
    clearing: true
    inf_is_valid: true        # no return = free up to the range (people walk away; raytrace clears)
    obstacle_range: 5.0       # m; marks nearer than this
    raytrace_range: 6.0       # m; clears up to this (a person who walked on leaves no ghost)
    expected_update_rate: 0.5 # s of simulated time; older: move_base stops ("sensor data out of date")
inflation_layer:
  inflation_radius: 0.6       # m; the cost falls off from the inscribed radius to this
  cost_scaling_factor: 5.0
