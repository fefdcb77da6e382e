"""follower_node's ~params -> the state machine's config, and the relations between ~params.

:func:`check_relations` rejects values that are each valid but disagree (a fatal error at start);
:func:`machine_config` turns the node's params into the
:class:`followme.core.follower.interface.FollowerConfig` (at start and on each dynamic reconfigure).
"""
from followme.core.follower import interface, navigation
from followme.ros.follower import search_inputs


def check_relations(params):
    """``params`` when the values agree with each other; ValueError naming the pair otherwise."""
    if params["retry_backoff_max"] < params["retry_backoff_initial"]:
        raise ValueError(f"~retry_backoff_max ({params['retry_backoff_max']!r}) must be >= "
                         f"~retry_backoff_initial ({params['retry_backoff_initial']!r})")
    step = params["search_step_angle"] / params["search_angular_speed"]
    if params["search_with_cmd_vel"] and params["search_step_period"] < step:
        raise ValueError(f"~search_step_period ({params['search_step_period']!r} s) is shorter "
                         f"than one step at ~search_angular_speed ({step!r} s)")
    return params


def machine_config(params):
    """The :class:`interface.FollowerConfig` for ``params`` (ValueError names a bad value)."""
    d_safe = navigation.safety_distance(params["v_max"], params["t_exp"], params["safety_factor"])
    try:
        return interface.FollowerConfig(
            d_safe=d_safe, follow_distance=params["follow_distance"],
            goal_min_displacement=params["goal_min_displacement"],
            goal_min_period=params["goal_min_period"],
            search_step_angle=params["search_step_angle"],
            search_step_period=params["search_step_period"], **search_inputs.config_fields(params))
    except ValueError as exc:
        raise ValueError(f"~{exc}") from None
