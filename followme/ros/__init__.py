"""rospy adapters: one subpackage per node (``<node>/node.py``: a class + ``main()``, beside its
helpers), the install check (setup_check_node.py), and the helpers the nodes share (params,
node_start, conversions, bad_input, tf_wait, rosout_logging, rgbd_bag). sim/ holds the
simulator's adapters (test harness and demo only)."""
