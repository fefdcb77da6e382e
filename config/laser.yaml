# laser_node parameters (loaded into the node's private namespace by launch/laser.launch); only
# deployment overrides: every default is in followme.ros.laser.node.PARAMETERS.
fixed_frame: map
base_frame: base_link
