"""Navigation maths for following: safety distance, stand-off goal, goal throttle, search rotation.

ROS-free and pure. Positions are ``(x, y)`` in the map frame (metres), poses ``(x, y, yaw)``
(radians, counter-clockwise from the map x axis).

- :func:`safety_distance`: the paper's Eq. 2, ``d_safe = 1.4 * v_max * t_exp``: the distance
  the robot may cover at full speed while the filtered position is still believed (1.26 m for
  0.3 m/s and 3 s).
- :func:`standoff_goal`: never the person's own position (unreachable, and it aims the robot at
  them) but a point ``follow_distance`` before the target on the robot-target line, facing it.
- :class:`GoalThrottle`: move_base replans on every new goal, so a goal is re-sent only when the
  target moved by more than a threshold or a minimum period passed.
- :func:`search_rotation_plan`: in-place rotation steps toward the side where the target was last
  seen, at most one full turn in total.
"""
import math
from typing import List, Optional, Sequence, Tuple

from followme.core.checks import FULL_TURN, check_number, check_point, check_positive, wrap_angle

PAPER_SAFETY_FACTOR = 1.4
ANGLE_TOLERANCE = 1e-6      # rad: a search step shorter than this is not worth a step


def safety_distance(v_max: float, t_exp: float, factor: float = PAPER_SAFETY_FACTOR) -> float:
    """The safety-circle radius ``factor * v_max * t_exp`` (paper Eq. 2), in metres."""
    return (check_positive("factor", factor) * check_positive("v_max", v_max)
            * check_positive("t_exp", t_exp))


def distance(a: Sequence[float], b: Sequence[float]) -> float:
    """Euclidean distance between two ``(x, y, ...)`` points, using x and y only."""
    return math.hypot(b[0] - a[0], b[1] - a[1])


def inside_safety_circle(robot_pose: Sequence[float], target: Sequence[float],
                         d_safe: float) -> bool:
    """True when ``target`` (x, y) is within ``d_safe`` of the robot (the paper's event beta)."""
    robot = check_point("robot_pose", robot_pose, 3)
    person = check_point("target", target, 2)
    return distance(robot, person) <= check_positive("d_safe", d_safe)


def standoff_goal(robot_pose: Sequence[float], target: Sequence[float],
                  follow_distance: float) -> Tuple[float, float, float]:
    """The goal ``(x, y, yaw)``: ``follow_distance`` before ``target`` on the robot-target line.

    The goal faces the target. When the robot is already within ``follow_distance`` of the target
    it is not sent backwards: the goal is the robot's own position, turned to face the target.
    """
    rx, ry, _ = (float(v) for v in check_point("robot_pose", robot_pose, 3))
    tx, ty = (float(v) for v in check_point("target", target, 2))
    follow_distance = check_positive("follow_distance", follow_distance)
    dx, dy = tx - rx, ty - ry
    gap = math.hypot(dx, dy)
    if gap == 0.0:
        raise ValueError(f"target {target!r} coincides with robot_pose {robot_pose!r}: "
                         f"no direction to face")
    yaw = math.atan2(dy, dx)
    if gap <= follow_distance:
        return (rx, ry, yaw)
    goal = (tx - follow_distance * dx / gap, ty - follow_distance * dy / gap, yaw)
    # the geometry overflowed (coordinates near 1e308)
    if not all(math.isfinite(v) for v in goal):
        raise ValueError(f"target {target!r} and robot_pose {robot_pose!r} are too far apart "
                         f"for a goal")
    return goal


def relative_bearing(robot_pose: Sequence[float], target: Sequence[float]) -> float:
    """The target's bearing relative to the robot heading, in [-pi, pi) (positive = on the left)."""
    rx, ry, yaw = (float(v) for v in check_point("robot_pose", robot_pose, 3))
    tx, ty = (float(v) for v in check_point("target", target, 2))
    return wrap_angle(math.atan2(ty - ry, tx - rx) - yaw)


def search_rotation_plan(bearing: Optional[float], step_angle: float,
                         total: float = FULL_TURN) -> List[float]:
    """Signed in-place rotation steps (radians) that turn toward ``bearing``, ``total`` in all.

    ``bearing`` is the last seen target bearing relative to the robot heading (None when unknown:
    turn left). The first step turns to face that bearing (beyond the paper, which only says
    "toward that side": a target lost straight ahead, e.g. behind a passer-by or during a camera
    outage, is looked for where it was before the camera sweeps on, instead of a whole step past
    it); then steps of ``step_angle`` the same way, the last one shorter, so the steps add up to
    ``total`` (at most one full turn; a remainder under :data:`ANGLE_TOLERANCE` is dropped).
    """
    step_angle = check_positive("step_angle", step_angle)
    total = check_positive("total", total)
    if total > FULL_TURN + ANGLE_TOLERANCE:
        raise ValueError(f"total must be <= 2*pi (one full turn), got {total!r}")
    if step_angle > total:
        raise ValueError(f"step_angle must be <= total ({total!r}), got {step_angle!r}")
    if bearing is not None:
        bearing = check_number("bearing", bearing)
    direction = -1.0 if bearing is not None and bearing < 0 else 1.0
    steps = []
    if bearing is not None and abs(bearing) > ANGLE_TOLERANCE:
        steps.append(min(abs(bearing), total))
    left = total - sum(steps)
    full_steps = int(math.floor(left / step_angle + ANGLE_TOLERANCE))
    steps += [step_angle] * full_steps
    rest = left - full_steps * step_angle
    if rest > ANGLE_TOLERANCE:
        steps.append(rest)
    return [direction * s for s in steps]


class GoalThrottle:
    """Decides when a new goal is worth sending (move_base replans on every new goal).

    A goal is due when none was sent yet (or after :meth:`reset`), when the target moved more than
    ``min_displacement`` metres from where it was at the last sent goal, or when ``min_period``
    seconds passed since then (so the stand-off point follows the robot's own motion too).
    """

    def __init__(self, min_displacement: float, min_period: float) -> None:
        self.min_displacement = check_positive("min_displacement", min_displacement)
        self.min_period = check_positive("min_period", min_period)
        self._last_target = None
        self._last_time = None

    def due(self, target: Sequence[float], now: float) -> bool:
        """True when a goal for ``target`` (x, y) should be sent at time ``now`` (seconds)."""
        check_point("target", target, 2)
        now = check_number("now", now)
        if self._last_target is None:
            return True
        return (distance(self._last_target, target) > self.min_displacement
                or now - self._last_time >= self.min_period)

    def sent(self, target: Sequence[float], now: float) -> None:
        """Record that a goal for ``target`` was sent at ``now``."""
        x, y = check_point("target", target, 2)
        self._last_target = (float(x), float(y))
        self._last_time = check_number("now", now)

    def reset(self) -> None:
        """Forget the last goal (it was cancelled): the next :meth:`due` is True."""
        self._last_target = None
        self._last_time = None
