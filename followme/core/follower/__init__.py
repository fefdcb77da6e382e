"""Following decisions: the Steady / Follow / Search / Wait state machine and navigation geometry.

fsm (table-driven state machine, pure step(observation, now) -> actions), navigation (safety
distance, stand-off goals, goal throttle, search plan). Pure Python + numpy, clock injected;
imports followme.core.checks only.
"""
