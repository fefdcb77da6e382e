# follower_node deployment overrides, loaded into its private namespace by launch/follower.launch.
# The defaults, types and limits of every ~parameter are declared once, in the node's table
# (followme.ros.follower.node.PARAMETERS): put here only what this robot needs differently. A key
# the table does not declare fails test/unit/test_params_tables.py. ~t_exp is set for perception
# and follower together by launch/followme.launch (arg t_exp), not here.
#
# e.g. the base's speed limit (d_safe = safety_factor * v_max * t_exp; match move_base's max_vel_x):
# v_max: 0.3
#
# the paper's in-place search only (no drive while searching; the moving search needs a map on ~map_topic):
# moving_search: false
