"""Following decisions: the Steady / Follow / Search / Wait state machine, navigation and
search geometry.

machine (SMACH-style states and containers), interface (observation, actions, config), fsm (the
follower's table-driven machine, pure step(observation, now) -> actions), search_states (Search's
nested sub-steps), navigation (safety distance, stand-off goals, goal throttle, sweep plan),
occupancy (the map grid: clearance, line of sight), prediction (the target's motion on the map),
search (the search's goals). Pure Python + numpy + scipy, clock injected; imports
followme.core.checks, followme.core.camera_view (what the camera sees) and followme.core.target
(its TargetFilter) only.
"""
