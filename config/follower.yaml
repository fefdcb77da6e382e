# follower_node (followme.ros.follower_node): loaded into its private namespace by
# launch/follower.launch. Every value is read once at start and validated.
rate: 10.0                    # Hz, state machine period
map_frame: map                # goals, target and safety circle are in this frame
base_frame: base_link         # robot pose = tf map_frame -> base_frame
tf_timeout: 0.05              # s, per tf lookup / transform

# Safety distance, paper Eq. 2: d_safe = safety_factor * v_max * t_exp = 1.4 * 0.3 * 3 = 1.26 m
t_exp: 3.0                    # s, perception's target expiration (used here for d_safe)
target_timeout: 1.0           # s, a target_pose older than this counts as no target (then Search):
                              # perception publishes only while its filter is valid, so this
                              # only adds to t_exp when perception itself stops
v_max: 0.3                    # m/s, the base's maximum speed (set move_base's max_vel_x to match)
safety_factor: 1.4
follow_distance: 1.5          # m, the goal stands this far before the target (>= d_safe)

# Goal throttle: re-send when the target moved more than this or this period passed
goal_min_displacement: 0.3    # m
goal_min_period: 2.0          # s

# Search: in-place rotation steps toward the last seen side, at most one full turn
search_step_angle: 0.7853981633974483   # rad (45 deg) per step
search_step_period: 2.0                 # s allowed per step (8 steps: 16 s, then Steady)
search_with_cmd_vel: false              # true: rotate with a Twist on cmd_vel_topic, not move_base
search_angular_speed: 0.5               # rad/s, only with search_with_cmd_vel

stop_with_zero_twist: false   # true: publish a zero Twist on cmd_vel_topic at every stop
cmd_vel_topic: cmd_vel

move_base_action: move_base   # action namespace (relative: followme/move_base by default)
server_wait: 5.0              # s, bounded wait for move_base at start (then keeps trying)
retry_backoff_initial: 0.5    # s, first retry after an aborted/rejected goal, doubling...
retry_backoff_max: 8.0        # s, ...up to this
diagnostic_period: 1.0        # s, read by diagnostic_updater
