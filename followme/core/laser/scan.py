"""Laser scans as points, and points as clusters.

:class:`Scan` holds what a sensor_msgs/LaserScan says (ranges, angle_min, angle_increment,
range_min, range_max, stamp); :meth:`Scan.points` turns it into :class:`ScanPoints`: the x, y
(metres, scan frame: x forward, y left) of every beam whose range is finite and strictly inside
(range_min, range_max), with its beam index. NaN, +-inf, 0 and out-of-limit ranges are no return.

:func:`cluster_points` groups points transitively by euclidean jump distance: two points closer
than ``distance`` are in one cluster (the rule of Leigh et al.'s leg_tracker, whose clusters the
training labels were made on; not only consecutive beams, so one spurious beam in front of a leg
does not split it). Clusters are returned in beam order, each as the sorted indices of its
points; clusters with fewer than ``min_points`` points are dropped.
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from followme.core.checks import check_int, check_number, check_positive

#: leg_tracker's defaults, the ones its training labels were made with
DEFAULT_CLUSTER_DISTANCE = 0.13
DEFAULT_MIN_POINTS = 3


@dataclass(frozen=True)
class ScanPoints:
    """The valid returns of one scan: ``xy`` (n, 2) m, ``ranges`` (n,) m, ``index`` (n,) beam
    indices (increasing), and ``beams``: the scan's number of beams."""

    xy: np.ndarray
    ranges: np.ndarray
    index: np.ndarray
    beams: int

    def __len__(self) -> int:
        return len(self.index)


@dataclass(frozen=True)
class Scan:
    """One planar laser scan (the numbers of a sensor_msgs/LaserScan). ``ranges`` in metres, beam i
    at angle ``angle_min + i * angle_increment`` (radians, counter-clockwise from x); ``stamp`` in
    seconds; ``frame_id`` for the caller's bookkeeping."""

    ranges: np.ndarray
    angle_min: float
    angle_increment: float
    range_min: float = 0.0
    range_max: float = math.inf
    stamp: float = 0.0
    frame_id: str = ""

    def __post_init__(self):
        ranges = (np.asarray(self.ranges, dtype=np.float64).reshape(-1)
                  if np.ndim(self.ranges) <= 1 else None)
        if ranges is None or ranges.size == 0:
            raise ValueError(f"ranges must be a non-empty 1-d sequence of numbers, "
                             f"got shape {np.shape(self.ranges)}")
        object.__setattr__(self, "ranges", ranges)
        object.__setattr__(self, "angle_min", check_number("angle_min", self.angle_min))
        increment = check_number("angle_increment", self.angle_increment)
        if increment == 0.0 or abs(increment) * (ranges.size - 1) > 2.0 * math.pi + 1e-6:
            raise ValueError(f"angle_increment must be non-zero and the scan at most one turn, "
                             f"got {increment!r} for {ranges.size} beams")
        object.__setattr__(self, "angle_increment", increment)
        low = check_number("range_min", self.range_min, low=0.0)
        high = float(self.range_max)
        if not high > low:
            raise ValueError(f"range_max must be > range_min ({low}), got {self.range_max!r}")
        object.__setattr__(self, "range_min", low)
        object.__setattr__(self, "range_max", high)
        object.__setattr__(self, "stamp", check_number("stamp", self.stamp))

    @classmethod
    def from_message(cls, msg, stamp: Optional[float] = None) -> "Scan":
        """A :class:`Scan` of a sensor_msgs/LaserScan (read by attribute, any message class that has
        them); ``stamp`` defaults to the header's."""
        header = msg.header
        if stamp is None:
            stamp = (header.stamp.to_sec() if hasattr(header.stamp, "to_sec")
                     else float(header.stamp))
        return cls(ranges=np.asarray(msg.ranges, dtype=np.float64), angle_min=msg.angle_min,
                   angle_increment=msg.angle_increment, range_min=msg.range_min,
                   range_max=msg.range_max, stamp=stamp, frame_id=header.frame_id)

    @property
    def angles(self) -> np.ndarray:
        """Every beam's angle (radians)."""
        return self.angle_min + self.angle_increment * np.arange(self.ranges.size)

    def points(self, max_range: Optional[float] = None) -> ScanPoints:
        """The valid returns (see the module doc), optionally only those nearer than
        ``max_range`` m."""
        ranges = self.ranges
        high = (self.range_max if max_range is None
                else min(self.range_max, check_positive("max_range", max_range)))
        with np.errstate(invalid="ignore"):
            valid = np.isfinite(ranges) & (ranges > self.range_min) & (ranges < high)
        index = np.flatnonzero(valid)
        r = ranges[index]
        angles = self.angle_min + self.angle_increment * index
        xy = np.stack([r * np.cos(angles), r * np.sin(angles)], axis=1)
        return ScanPoints(xy=xy, ranges=r, index=index, beams=ranges.size)


def cluster_points(points: ScanPoints, distance: float = DEFAULT_CLUSTER_DISTANCE,
                   min_points: int = DEFAULT_MIN_POINTS) -> List[np.ndarray]:
    """Clusters of ``points`` (indices into it, sorted), in beam order; see the module doc."""
    distance = check_positive("distance", distance)
    min_points = check_int("min_points", min_points, low=1)
    n = len(points)
    if n == 0:
        return []
    pairs = cKDTree(points.xy).query_pairs(distance, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])),
                       shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    order = np.argsort(labels, kind="stable")        # points of a label stay in beam order
    bounds = np.flatnonzero(np.diff(labels[order])) + 1
    groups = np.split(order, bounds)
    groups = [g for g in groups if len(g) >= min_points]
    groups.sort(key=lambda g: int(g[0]))
    return groups


def split_clusters(points: ScanPoints, clusters: Sequence[np.ndarray]) -> List[np.ndarray]:
    """Each cluster's (k, 2) points."""
    return [points.xy[c] for c in clusters]
