"""perception_node and its helpers: identity parameters, TargetStatus, diagnostics, rviz markers."""
