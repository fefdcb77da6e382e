"""Search planner: the goals of a search that goes where the target was going.

ROS-free and pure geometry on an :class:`~followme.core.follower.occupancy.OccupancyGrid`, with a
:class:`~followme.core.follower.prediction.MotionPrediction`. In the order the search uses them:

1. :func:`last_seen_goal`: where the target was last seen (the nearest cell with ``clearance``
   to the walls when that spot itself has less), facing the predicted position.
2. :func:`lookout_goal`: a pose from which the predicted position is in line of sight on the map,
   within ``view_range`` of it and no closer than ``d_safe``; of those, the one nearest to the
   robot (so the robot goes along the predicted direction only as far as it has to), facing the
   predicted position.
3. :func:`hidden_lookout`: when the prediction was wrong (nobody at the look-out's view), the
   pose that sees most of the places where the target could be now and the robot cannot see:
   free places a person walks to within ``reach`` (its walking speed times the time since the
   last sighting, on the map: round the furniture, not through it) from the last seen spot that
   are out of the robot's line of sight or ``view_range`` (behind the
   cabinet, round a corner, back toward the robot's side) and not looked at already, each
   weighted by that walk (a walking target is likelier near the edge
   of its reach); of the poses that see at least half the best weight, the nearest, facing the
   hidden places it sees.
4. then the in-place sweep (:func:`followme.core.follower.navigation.search_rotation_plan`).

Every goal keeps ``d_safe`` from every tracked person given (:func:`clear_of_people`; planned with
``PERSON_DEPTH_MARGIN`` more, as a measured position lies in front of the person's centre), stays
within ``max_distance`` of where the search started, and has ``clearance`` to the walls.

Follow uses :func:`free_standoff` with the map: a stand-off point in a wall or a piece of furniture
(the target just behind a cabinet, seen past its corner) becomes the nearest free pose that still
sees the target, so move_base does not abort goal after goal while the target stands there.
"""
import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from followme.core.checks import check_number, check_point, check_positive
from followme.core.follower.occupancy import OccupancyGrid
from followme.core.follower.prediction import MotionPrediction

Point = Tuple[float, float]
Pose = Tuple[float, float, float]
#: candidate look-out cells are taken on a lattice of this spacing (metres, at least one cell)
LOOKOUT_SPACING = 0.1
#: hiding places and the look-outs that could see them: coarser lattices (metres)
HIDDEN_SPACING = 0.3
HIDDEN_LOOKOUT_SPACING = 0.5
#: a person fits where a cell is this far from the nearest non-free one (metres)
PERSON_CLEARANCE = 0.2
#: a look-out counts on seeing a hidden place only past corners by this much (metres): the robot
#: stops within its goal tolerance, and a sight line that grazes the cabinet's corner is lost then
SIGHT_MARGIN = 0.2
#: a person's position is the centroid of the surface the camera sees, up to about half a body's
#: depth in front of its centre (0.09 m in the simulator): goals keep d_safe plus this from people
PERSON_DEPTH_MARGIN = 0.15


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


def clear_of_people(point: Sequence[float], people: Sequence[Sequence[float]],
                    d_safe: float) -> bool:
    """True when ``point`` (x, y) is farther than ``d_safe`` from every person (x, y)."""
    x, y = check_point("point", point, 2)
    return all(math.hypot(x - p[0], y - p[1]) > d_safe for p in people)


def _heading(a: Sequence[float], b: Sequence[float], fallback: float) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    return math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-6 else fallback


def _lattice(grid: OccupancyGrid, centre: Sequence[float], radius: float, clearance: float,
             spacing: float) -> np.ndarray:
    """Cell centres [N, 2] on a ``spacing`` lattice within ``radius`` of ``centre``
    with ``clearance``."""
    stride = max(1, int(round(spacing / grid.resolution)))
    rows, cols = grid.cells(np.asarray(centre, dtype=np.float64))
    span = int(math.ceil(radius / grid.resolution)) + 1
    r = np.arange(max(0, rows[0] - span), min(grid.height, rows[0] + span + 1), stride)
    c = np.arange(max(0, cols[0] - span), min(grid.width, cols[0] + span + 1), stride)
    if r.size == 0 or c.size == 0:
        return np.zeros((0, 2))
    rr, cc = np.meshgrid(r, c, indexing="ij")
    rr, cc = rr.ravel(), cc.ravel()
    keep = grid.clearance_map()[rr, cc] >= clearance
    points = grid.centers(rr[keep], cc[keep])
    return points[np.hypot(*(points - np.asarray(centre)).T) <= radius]


def _candidates(grid: OccupancyGrid, centre: Sequence[float], radius: float, limits: SearchLimits,
                people: Sequence[Sequence[float]], start: Sequence[float],
                spacing: float = LOOKOUT_SPACING) -> np.ndarray:
    """Cell centres [N, 2] within ``radius`` of ``centre`` that are valid goal positions."""
    points = _lattice(grid, centre, radius, limits.clearance, spacing)
    keep = np.hypot(*(points - np.asarray(start)).T) <= limits.max_distance
    for person in people:
        keep &= np.hypot(*(points - np.asarray(person[:2])).T) > limits.d_safe + PERSON_DEPTH_MARGIN
    return points[keep]


def last_seen_goal(grid: OccupancyGrid, last_seen: Sequence[float],
                   facing: Optional[Sequence[float]], robot: Sequence[float],
                   start: Sequence[float], limits: SearchLimits,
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


def walking_distances(grid: OccupancyGrid, places: np.ndarray,
                      origin: Sequence[float]) -> np.ndarray:
    """[N] metres a person walks from the place nearest ``origin`` to each of ``places`` (a lattice
    of free places), from neighbour to neighbour (8-connected, the step's midpoint free for a
    person); inf where the lattice does not connect."""
    places = np.asarray(places, dtype=np.float64).reshape(-1, 2)
    if len(places) == 0:
        return np.zeros(0)
    step = max(1, int(round(HIDDEN_SPACING / grid.resolution))) * grid.resolution
    pairs = cKDTree(places).query_pairs(step * 1.5, output_type="ndarray")
    if len(pairs):
        mid = (places[pairs[:, 0]] + places[pairs[:, 1]]) / 2.0
        rows, cols = grid.cells(mid)
        inside = (rows >= 0) & (rows < grid.height) & (cols >= 0) & (cols < grid.width)
        ok = np.zeros(len(pairs), dtype=bool)
        ok[inside] = grid.clearance_map()[rows[inside], cols[inside]] >= PERSON_CLEARANCE
        pairs = pairs[ok]
    length = np.hypot(*(places[pairs[:, 0]] - places[pairs[:, 1]]).T) if len(pairs) else np.zeros(0)
    edges = (pairs[:, 0], pairs[:, 1]) if len(pairs) else (np.zeros(0), np.zeros(0))
    graph = coo_matrix((length, edges), shape=(len(places), len(places)))
    first = int(np.argmin(np.hypot(*(places - check_point("origin", origin, 2)).T)))
    return dijkstra(graph.tocsr(), directed=False, indices=first)


def hidden_places(grid: OccupancyGrid, last_seen: Sequence[float], reach: float,
                  robot: Sequence[float], view_range: float) -> Tuple[np.ndarray, np.ndarray]:
    """``(places, walk)``: places [N, 2] (a ``HIDDEN_SPACING`` lattice) a person fits in and walks
    to within ``reach`` metres of ``last_seen`` (:func:`walking_distances`, ``walk`` [N]), that
    ``robot`` (x, y) does not surely see: out of its line of sight, or seen only past a corner
    closer than ``SIGHT_MARGIN`` (as a look-out does not count on such a view, the robot here does
    not either), or farther than ``view_range``."""
    last_seen = check_point("last_seen", last_seen, 2)
    places = _lattice(grid, last_seen, check_number("reach", reach, low=0.0), PERSON_CLEARANCE,
                      HIDDEN_SPACING)
    if places.size == 0:
        return places, np.zeros(0)
    walk = walking_distances(grid, places, last_seen)
    keep = (walk <= reach) & ~grid.sees(check_point("robot", robot, 2), places, view_range,
                                        SIGHT_MARGIN)
    return places[keep], walk[keep]


def hidden_lookout(grid: OccupancyGrid, last_seen: Sequence[float], reach: float,
                   robot: Sequence[float], start: Sequence[float], limits: SearchLimits,
                   people: Sequence[Sequence[float]] = (),
                   looked: Optional[np.ndarray] = None) -> Optional[Tuple[Pose, np.ndarray]]:
    """``(pose, places)``: the look-out over the places the target could be hidden in (module
    docstring, 3.) and the hidden places it sees; None when none is hidden from the robot (or all
    were ``looked`` at: places [M, 2] within half a lattice step count as looked at) or no valid
    pose sees any."""
    robot = check_point("robot", robot, 3)
    start = check_point("start", start, 2)
    hidden, walk = hidden_places(grid, last_seen, reach, robot[:2], limits.view_range)
    if looked is not None and len(looked) and hidden.size:
        looked = np.asarray(looked, dtype=np.float64).reshape(-1, 2)
        gap = np.hypot(hidden[:, None, 0] - looked[None, :, 0],
                       hidden[:, None, 1] - looked[None, :, 1]).min(axis=1)
        hidden, walk = hidden[gap > HIDDEN_SPACING / 2], walk[gap > HIDDEN_SPACING / 2]
    if hidden.size == 0:
        return None
    poses = _candidates(grid, robot[:2], limits.view_range, limits, people, start,
                        HIDDEN_LOOKOUT_SPACING)
    if poses.size == 0:
        return None
    # a place counts by the walk to it from the last sighting: after a few seconds a walking target
    # is more likely near the edge of its reach than right behind the spot where it vanished
    weight = np.maximum(walk, HIDDEN_SPACING)
    seen = [grid.sees(pose, hidden, limits.view_range, SIGHT_MARGIN) for pose in poses]
    scores = np.array([float(weight[v].sum()) for v in seen])
    best = float(scores.max())
    if best <= 0.0:
        return None
    eligible = np.flatnonzero(scores >= best / 2)
    index = eligible[np.argmin(np.hypot(*(poses[eligible] - robot[:2]).T))]
    pose, places = poses[index], hidden[seen[index]]
    focus = places.mean(axis=0)
    return (float(pose[0]), float(pose[1]), _heading(pose, focus, float(robot[2]))), places


def reached(robot: Optional[Sequence[float]], goal: Sequence[float], tolerance: float) -> bool:
    """True when ``robot`` (x, y, yaw) is within ``tolerance`` metres of ``goal`` (x, y, ...)."""
    tolerance = check_positive("tolerance", tolerance)
    if robot is None:
        return False
    return (math.hypot(robot[0] - goal[0], robot[1] - goal[1])
            <= check_number("tolerance", tolerance))


def free_standoff(grid: OccupancyGrid, goal: Sequence[float], target: Sequence[float],
                  d_safe: float, clearance: float, radius: float = 1.0,
                  people: Sequence[Sequence[float]] = ()) -> Optional[Pose]:
    """``goal`` (x, y, yaw) when it has ``clearance`` to the walls; else the pose nearest to it,
    within ``radius``, with that clearance, farther than ``d_safe`` from ``target`` and every
    person, and in line of sight of ``target``, facing it; None when there is none."""
    goal = check_point("goal", goal, 3)
    target = check_point("target", target, 2)
    if grid.clearance(goal[:2]) >= clearance:
        return (float(goal[0]), float(goal[1]), float(goal[2]))
    radius = check_positive("radius", radius)
    limits = SearchLimits(d_safe=d_safe, clearance=clearance, max_distance=radius + 1.0,
                          view_range=d_safe + radius)
    points = _candidates(grid, goal[:2], radius, limits, tuple(people) + (tuple(target),),
                         goal[:2])
    order = np.argsort(np.hypot(*(points - goal[:2]).T), kind="stable") if points.size else ()
    for index in order:
        point = points[index]
        if grid.line_of_sight(point, target):
            return (float(point[0]), float(point[1]), _heading(point, target, float(goal[2])))
    return None
