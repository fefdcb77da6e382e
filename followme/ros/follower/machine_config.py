"""follower_node's configuration helpers: its ~params' relations, the machine's config, the safety circle.

:func:`check_relations` rejects values that are each valid but disagree (a fatal error at start);
:func:`machine_config` turns the node's params into the
:class:`followme.core.follower.interface.FollowerConfig` (at start and on each dynamic reconfigure);
:func:`safety_circle` is the rviz marker of d_safe around the robot.
"""
import math

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker

from followme.core.follower import interface, navigation
from followme.ros import follower_search

CIRCLE_POINTS = 48


def check_relations(params):
    """``params`` when the values agree with each other; ValueError naming the pair otherwise."""
    if params["retry_backoff_max"] < params["retry_backoff_initial"]:
        raise ValueError(f"~retry_backoff_max ({params['retry_backoff_max']!r}) must be >= "
                         f"~retry_backoff_initial ({params['retry_backoff_initial']!r})")
    step = params["search_step_angle"] / params["search_angular_speed"]
    if params["search_with_cmd_vel"] and params["search_step_period"] < step:
        raise ValueError(f"~search_step_period ({params['search_step_period']!r} s) is shorter than one step "
                         f"at ~search_angular_speed ({step!r} s)")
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
            search_step_period=params["search_step_period"], **follower_search.config_fields(params))
    except ValueError as exc:
        raise ValueError(f"~{exc}") from None


def safety_circle(robot, d_safe, inside, frame_id, stamp):
    """A line strip of radius ``d_safe`` around ``robot`` (x, y, yaw), red when ``inside``, else green."""
    x, y = robot[0], robot[1]
    marker = Marker(type=Marker.LINE_STRIP, action=Marker.ADD, ns="safety_circle", id=0)
    marker.header.frame_id, marker.header.stamp = frame_id, stamp
    marker.pose.orientation.w = 1.0
    marker.scale.x = 0.03
    marker.color = ColorRGBA(1.0, 0.1, 0.1, 1.0) if inside else ColorRGBA(0.1, 0.8, 0.2, 1.0)
    marker.points = [Point(x + d_safe * math.cos(a), y + d_safe * math.sin(a), 0.02)
                     for a in (2 * math.pi * i / CIRCLE_POINTS for i in range(CIRCLE_POINTS + 1))]
    return marker
