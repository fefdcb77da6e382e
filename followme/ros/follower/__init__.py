"""follower_node and its helpers: machine config, per-frame step, search inputs, move_base client,
the safety-circle marker and the simulator's lock-step answer."""
