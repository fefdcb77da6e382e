"""Cutting false laser people: candidates on the map's obstacles, and tracks that never move.

Two filters, both optional, for what a leg classifier mistakes for legs (table and chair legs,
door frames, corners of boxes):

* :class:`MapMask`: an occupancy grid (the map the robot localises in; its walls and furniture)
  as a distance field; :meth:`MapMask.near_obstacle` is True for points within ``clearance`` m
  of an occupied cell (and outside the map), so candidates there are dropped before tracking. A
  person leaning on a wall is dropped too: keep ``clearance`` small (default 0.15 m: a leg's
  centre is at least its radius off the wall). :meth:`MapMask.line_of_sight` says whether a
  straight line between two points crosses no occupied cell (laser_node: a held track behind a
  wall is not "in the camera's view").
* :class:`StaticTracks`: a confirmed track at least ``duration`` s old that has never been more
  than ``distance`` m from where it was first seen is *static*: published as such, not as a
  person (it stops being static once it moves). A person who stands still from the moment they
  appear (a waiting target) is static too, so the fusion (:mod:`~followme.core.laser.fusion`)
  uses every confirmed track: only the ``laser_people`` output is filtered.
"""
import math
from typing import Dict, Iterable, Sequence, Tuple

import numpy as np
from scipy import ndimage

from followme.core.checks import check_number, check_positive
from followme.core.laser.tracker import LaserTrack


class MapMask:
    """Distance to the nearest occupied cell of a grid (rows = y, from ``origin``, cells of
    ``resolution`` m)."""

    def __init__(self, occupied: np.ndarray, origin: Sequence[float], resolution: float):
        occupied = np.asarray(occupied, dtype=bool)
        if occupied.ndim != 2 or occupied.size == 0:
            raise ValueError(f"occupied must be a non-empty 2-d grid, got shape {occupied.shape}")
        self.origin = (check_number("origin x", origin[0]), check_number("origin y", origin[1]))
        self.resolution = check_positive("resolution", resolution)
        self.shape = occupied.shape
        if occupied.any():
            self.distance = ndimage.distance_transform_edt(~occupied) * self.resolution
        else:
            self.distance = np.full(occupied.shape, np.inf)

    def near_obstacle(self, points: np.ndarray, clearance: float) -> np.ndarray:
        """(n,) True for ``points`` (n, 2) within ``clearance`` m of an occupied cell or off
        the map."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        cols = np.floor((points[:, 0] - self.origin[0]) / self.resolution).astype(np.int64)
        rows = np.floor((points[:, 1] - self.origin[1]) / self.resolution).astype(np.int64)
        inside = (rows >= 0) & (rows < self.shape[0]) & (cols >= 0) & (cols < self.shape[1])
        near = np.ones(len(points), dtype=bool)
        near[inside] = self.distance[rows[inside], cols[inside]] <= clearance
        return near


    def line_of_sight(self, start: Sequence[float], end: Sequence[float]) -> bool:
        """True when the segment ``start`` -> ``end`` (map points) crosses no occupied cell (sampled
        every half cell; the end cells themselves are not tested, off the map counts as free)."""
        (x0, y0), (x1, y1) = (float(start[0]), float(start[1])), (float(end[0]), float(end[1]))
        steps = int(math.ceil(math.hypot(x1 - x0, y1 - y0) / (self.resolution / 2.0)))
        if steps < 2:
            return True
        f = np.linspace(0.0, 1.0, steps + 1)[1:-1]
        cols = np.floor((x0 + f * (x1 - x0) - self.origin[0]) / self.resolution).astype(np.int64)
        rows = np.floor((y0 + f * (y1 - y0) - self.origin[1]) / self.resolution).astype(np.int64)
        inside = (rows >= 0) & (rows < self.shape[0]) & (cols >= 0) & (cols < self.shape[1])
        return not bool((self.distance[rows[inside], cols[inside]] == 0.0).any())


class StaticTracks:
    """Which confirmed tracks have stood still since they appeared (see the module doc)."""

    def __init__(self, duration: float = 5.0, distance: float = 0.3):
        self.duration = check_positive("duration", duration)
        self.distance = check_positive("distance", distance)
        self._first: Dict[int, Tuple[float, float, float]] = {}     # id -> (t, x, y) first seen
        self._moved: Dict[int, bool] = {}

    def reset(self) -> None:
        """Forget every track."""
        self._first.clear()
        self._moved.clear()

    def update(self, tracks: Iterable[LaserTrack], stamp: float) -> Dict[int, bool]:
        """{track_id: static} of the confirmed ``tracks`` after the scan at ``stamp`` s (a track
        younger than ``duration`` that has not moved yet is not static yet)."""
        out, alive = {}, set()
        for track in tracks:
            alive.add(track.track_id)
            first = self._first.setdefault(track.track_id,
                                           (stamp, track.position[0], track.position[1]))
            if not self._moved.get(track.track_id, False):
                gap = math.hypot(track.position[0] - first[1], track.position[1] - first[2])
                self._moved[track.track_id] = gap > self.distance
            if track.confirmed:
                out[track.track_id] = (not self._moved[track.track_id]
                                       and stamp - first[0] >= self.duration)
        for gone in set(self._first) - alive:
            del self._first[gone]
            self._moved.pop(gone, None)
        return out
