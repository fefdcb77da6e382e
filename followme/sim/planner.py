"""A grid path planner: Dijkstra (scipy.sparse.csgraph) on the map inflated by the robot radius.

The occupancy grid is a boolean (rows = y, cols = x) array whose cell (0, 0) has its lower-left
corner at ``origin``. A cell is blocked when its centre is within ``robot_radius`` of an occupied
cell (a Euclidean distance transform) or within ``person_radius + robot_radius`` of a person.
Moves go to the 8 neighbours (diagonals only when both side cells are free, so paths never cut a
corner). Edges near obstacles cost more (x ``1 + 2 exp(-d / 0.2 m)`` at clearance d beyond the
inflation, as a costmap's inflation layer), so paths keep to the middle of passages and a
pure-pursuit controller that cuts corners stays clear of them. A start inside the inflated area
(the robot brushed a wall, a person stepped close) is left by the shortest way to the nearest free
cell; a goal inside it fails with the reason.
"""
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra


@dataclass
class PlanResult:
    """``path`` (n x 2 map-frame points, start first) or None, and why not."""

    path: Optional[np.ndarray]
    reason: str = ""


def inflate(occupied, radius, resolution):
    """Cells whose centre lies within ``radius`` (m) of an occupied cell's centre."""
    occupied = np.asarray(occupied, bool)
    if not occupied.any():
        return occupied.copy()
    distance = ndimage.distance_transform_edt(~occupied) * resolution
    return distance <= radius + 1e-9


class GridPlanner:
    """Shortest paths on an occupancy grid inflated by the robot radius, people as discs."""

    def __init__(self, occupied, origin, resolution, robot_radius, person_radius=0.25):
        occupied = np.asarray(occupied, bool)
        if occupied.ndim != 2 or occupied.size == 0:
            raise ValueError(f"occupied must be a non-empty 2D grid, got shape {occupied.shape}")
        if not resolution > 0:
            raise ValueError(f"resolution must be > 0, got {resolution!r}")
        if not robot_radius >= 0:
            raise ValueError(f"robot_radius must be >= 0, got {robot_radius!r}")
        if not person_radius >= 0:
            raise ValueError(f"person_radius must be >= 0, got {person_radius!r}")
        self.occupied = occupied
        self.origin = np.asarray(origin, np.float64)
        self.resolution = float(resolution)
        self.robot_radius = float(robot_radius)
        self.person_radius = float(person_radius)
        self.static_blocked = inflate(occupied, self.robot_radius, self.resolution)
        clearance = (ndimage.distance_transform_edt(~occupied) * self.resolution if occupied.any()
                     else np.full(occupied.shape, np.inf))
        self.cell_cost = 1.0 + 2.0 * np.exp(-np.maximum(clearance - self.robot_radius, 0.0) / 0.2)
        rows, cols = occupied.shape
        self._cy, self._cx = np.mgrid[0:rows, 0:cols]

    def cell(self, xy):
        """(row, col) of the cell holding map point ``xy``, or None outside the grid."""
        col = int(math.floor((xy[0] - self.origin[0]) / self.resolution))
        row = int(math.floor((xy[1] - self.origin[1]) / self.resolution))
        if 0 <= row < self.occupied.shape[0] and 0 <= col < self.occupied.shape[1]:
            return row, col
        return None

    def center(self, rows, cols):
        """Map-frame centres of cells (rows, cols) as an n x 2 array."""
        return np.stack([self.origin[0] + (np.asarray(cols) + 0.5) * self.resolution,
                         self.origin[1] + (np.asarray(rows) + 0.5) * self.resolution], axis=-1)

    def blocked(self, people=()):
        """The static inflated grid plus a disc of person_radius + robot_radius
        around each person."""
        grid = self.static_blocked.copy()
        reach = self.person_radius + self.robot_radius
        centres = self.center(self._cy, self._cx)
        for px, py in people:
            grid |= (centres[..., 0] - px) ** 2 + (centres[..., 1] - py) ** 2 <= reach * reach
        return grid

    def plan(self, start, goal, people=()):
        """A :class:`PlanResult` from map point ``start`` to ``goal`` around ``people`` (x, y)."""
        start_cell, goal_cell = self.cell(start), self.cell(goal)
        if start_cell is None:
            return PlanResult(None, "start ({:.2f}, {:.2f}) is outside the map".format(
                *tuple(start[:2])))
        if goal_cell is None:
            return PlanResult(None, "goal ({:.2f}, {:.2f}) is outside the map".format(
                *tuple(goal[:2])))
        if self.static_blocked[goal_cell]:
            return PlanResult(None, f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is in an obstacle "
                                    f"(map inflated by the robot radius {self.robot_radius:.2f} m)")
        blocked = self.blocked(people)
        if blocked[goal_cell]:
            reach = self.person_radius + self.robot_radius
            return PlanResult(None, f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is within {reach:.2f} m "
                                    "of a person")
        free = ~blocked
        lead_in = []
        if not free[start_cell]:
            _, (rr, cc) = ndimage.distance_transform_edt(blocked, return_indices=True)
            lead_in = [start_cell]
            start_cell = (int(rr[start_cell]), int(cc[start_cell]))
        rows, cols = free.shape
        index = np.arange(free.size).reshape(free.shape)
        sources, targets, weights = [], [], []
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            r0, r1 = max(0, -dr), rows - max(0, dr)
            c0, c1 = max(0, -dc), cols - max(0, dc)
            ok = free[r0:r1, c0:c1] & free[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
            if dr and dc:          # no corner cutting
                ok &= free[r0 + dr:r1 + dr, c0:c1] & free[r0:r1, c0 + dc:c1 + dc]
            a = index[r0:r1, c0:c1][ok]
            b = index[r0 + dr:r1 + dr, c0 + dc:c1 + dc][ok]
            sources += [a, b]
            targets += [b, a]
            cost = (0.5 * (self.cell_cost.ravel()[a] + self.cell_cost.ravel()[b])
                    * math.hypot(dr, dc) * self.resolution)
            weights += [cost, cost]
        graph = coo_matrix((np.concatenate(weights),
                            (np.concatenate(sources), np.concatenate(targets))),
                           shape=(free.size, free.size)).tocsr()
        source, target = index[start_cell], index[goal_cell]
        distances, predecessors = dijkstra(graph, indices=source, return_predecessors=True)
        if not np.isfinite(distances[target]):
            return PlanResult(None, f"no path from ({start[0]:.2f}, {start[1]:.2f}) "
                                    f"to ({goal[0]:.2f}, {goal[1]:.2f})")
        chain = [target]
        while chain[-1] != source:
            chain.append(predecessors[chain[-1]])
        chain = np.array(chain[::-1])
        cells = [c for c in lead_in] + list(zip(chain // cols, chain % cols))
        points = self.center([c[0] for c in cells], [c[1] for c in cells])
        points[0] = start[:2]
        if len(points) > 1:
            points[-1] = goal[:2]
        else:
            points = np.vstack([points, np.asarray(goal[:2], np.float64)])
        return PlanResult(points)
