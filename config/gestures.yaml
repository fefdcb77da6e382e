# gesture_node deployment overrides, loaded into its private namespace by launch/gestures.launch.
# The defaults, types and limits of every ~parameter are declared once, in the node's table
# (followme.ros.gestures.node.PARAMETERS): put here only what this robot needs differently. A key
# the table does not declare fails test/unit/test_params_tables.py.
#
# e.g. a faster CPU: the full MediaPipe landmark model on every image
# model_complexity: 1
# max_rate: 0.0
