"""Search planner: the goals of a search that goes where the target was going.

ROS-free and pure geometry on an :class:`~followme.core.follower.occupancy.OccupancyGrid`, with a
:class:`~followme.core.follower.prediction.MotionPrediction`. In the order the search uses them:

1. :func:`last_seen_goal`: where the target was last seen (the nearest cell with ``clearance``
   to the walls when that spot itself has less), facing the predicted position.
2. :func:`lookout_goal`: a pose from which the predicted position is in line of sight on the map,
   within ``view_range`` of it and no closer than ``d_safe``; of those, the one nearest to the
   robot (so the robot goes along the predicted direction only as far as it has to), facing the
   predicted position.
3. then the in-place sweep (:func:`followme.core.follower.navigation.search_rotation_plan`).

Every goal keeps ``d_safe`` from every tracked person given (:func:`clear_of_people`), stays
within ``max_distance`` of where the search started, and has ``clearance`` to the walls.
"""
import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

from followme.core.checks import check_number, check_point, check_positive
from followme.core.follower.occupancy import OccupancyGrid
from followme.core.follower.prediction import MotionPrediction

Point = Tuple[float, float]
Pose = Tuple[float, float, float]
#: candidate look-out cells are taken on a lattice of this spacing (metres, at least one cell)
LOOKOUT_SPACING = 0.1


@dataclass(frozen=True)
class SearchLimits:
    """What every search goal must respect: ``d_safe`` (m) from each tracked person, ``clearance``
    (m) to the nearest non-free cell, at most ``max_distance`` (m) from the search's start, and
    (look-out) within ``view_range`` (m) of the predicted position."""

    d_safe: float
    clearance: float = 0.3
    max_distance: float = 8.0
    view_range: float = 4.0

    def __post_init__(self):
        for name in ("d_safe", "clearance", "max_distance", "view_range"):
            check_positive(name, getattr(self, name))
        if self.view_range <= self.d_safe:
            raise ValueError(f"view_range ({self.view_range!r}) must be > d_safe ({self.d_safe!r})")


def clear_of_people(point: Sequence[float], people: Sequence[Sequence[float]], d_safe: float) -> bool:
    """True when ``point`` (x, y) is farther than ``d_safe`` from every person (x, y)."""
    x, y = check_point("point", point, 2)
    return all(math.hypot(x - p[0], y - p[1]) > d_safe for p in people)


def _heading(a: Sequence[float], b: Sequence[float], fallback: float) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    return math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-6 else fallback


def _candidates(grid: OccupancyGrid, centre: Sequence[float], radius: float, limits: SearchLimits,
                people: Sequence[Sequence[float]], start: Sequence[float]) -> np.ndarray:
    """Cell centres [N, 2] within ``radius`` of ``centre`` that are valid goal positions."""
    stride = max(1, int(round(LOOKOUT_SPACING / grid.resolution)))
    rows, cols = grid.cells(np.asarray(centre, dtype=np.float64))
    span = int(math.ceil(radius / grid.resolution)) + 1
    r = np.arange(max(0, rows[0] - span), min(grid.height, rows[0] + span + 1), stride)
    c = np.arange(max(0, cols[0] - span), min(grid.width, cols[0] + span + 1), stride)
    if r.size == 0 or c.size == 0:
        return np.zeros((0, 2))
    rr, cc = np.meshgrid(r, c, indexing="ij")
    rr, cc = rr.ravel(), cc.ravel()
    keep = grid.clearance_map()[rr, cc] >= limits.clearance
    points = grid.centers(rr[keep], cc[keep])
    keep = np.hypot(*(points - np.asarray(centre)).T) <= radius
    keep &= np.hypot(*(points - np.asarray(start)).T) <= limits.max_distance
    for person in people:
        keep &= np.hypot(*(points - np.asarray(person[:2])).T) > limits.d_safe
    return points[keep]


def last_seen_goal(grid: OccupancyGrid, last_seen: Sequence[float], facing: Optional[Sequence[float]],
                   robot: Sequence[float], start: Sequence[float], limits: SearchLimits,
                   people: Sequence[Sequence[float]] = ()) -> Optional[Pose]:
    """The goal at the last seen position (see the module docstring), or None when no valid pose
    lies within ``limits.d_safe`` of it. ``facing``: the point the goal turns to (the predicted
    position; None: the direction of travel from ``robot``)."""
    last_seen = check_point("last_seen", last_seen, 2)
    robot = check_point("robot", robot, 3)
    start = check_point("start", start, 2)
    near = _candidates(grid, last_seen, limits.d_safe, limits, people, start)
    if near.size == 0:
        return None
    best = near[np.argmin(np.hypot(*(near - last_seen).T))]
    travel = _heading(robot, best, float(robot[2]))
    yaw = travel if facing is None else _heading(best, check_point("facing", facing, 2), travel)
    return (float(best[0]), float(best[1]), yaw)


def lookout_goal(grid: OccupancyGrid, prediction: MotionPrediction, robot: Sequence[float],
                 start: Sequence[float], limits: SearchLimits,
                 people: Sequence[Sequence[float]] = ()) -> Optional[Pose]:
    """A pose with line of sight to ``prediction.position`` (see the module docstring), or None.

    None also when the robot already sees the predicted position from where it is (then turning
    to look is all that is left: the sweep).
    """
    robot = check_point("robot", robot, 3)
    start = check_point("start", start, 2)
    target = np.asarray(prediction.position, dtype=np.float64)
    reach = math.hypot(*(target - robot[:2]))
    if reach <= limits.view_range and grid.line_of_sight(robot[:2], target):
        return None
    points = _candidates(grid, target, limits.view_range, limits, people, start)
    if points.size == 0:
        return None
    points = points[np.hypot(*(points - target).T) > limits.d_safe]
    order = np.argsort(np.hypot(*(points - robot[:2]).T), kind="stable")
    for index in order:
        point = points[index]
        if grid.line_of_sight(point, target):
            return (float(point[0]), float(point[1]), _heading(point, target, float(robot[2])))
    return None


def reached(robot: Optional[Sequence[float]], goal: Sequence[float], tolerance: float) -> bool:
    """True when ``robot`` (x, y, yaw) is within ``tolerance`` metres of ``goal`` (x, y, ...)."""
    tolerance = check_positive("tolerance", tolerance)
    if robot is None:
        return False
    return math.hypot(robot[0] - goal[0], robot[1] - goal[1]) <= check_number("tolerance", tolerance)
