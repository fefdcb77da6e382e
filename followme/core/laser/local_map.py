"""LocalMap: a local occupancy grid of the scans in the tracking frame, to keep static things from
starting person tracks.

What the leg classifier mistakes for legs in a new place is mostly furniture (chair and table
legs), and from a moving robot its false tracks are short (seen from a changing viewpoint they
die and are born again, so a static-track filter that waits for seconds of stillness never fires).
Furniture stays where it is in a fixed frame: each scan's returns (its points moved into the
tracking frame) add ``hit`` to the log-odds of their cells, the cells its beams cross before them
lose ``free`` (clamped to [``low``, ``high``]), and a candidate whose cell is above ``occupied``
(so: returned for about occupied / hit scans without a beam through it since) is *static*: it may
continue a track, not start one. Points within ``person_radius`` m of a confirmed track that has
moved (a walking person) add nothing, and a walking person's cells are crossed by beams once they
step on. The grid is ``size`` m square around the scanner, at ``resolution`` m, moved (cleared
where new) when the scanner gets within ``size`` / 4 of its edge. (leg_tracker, A. Leigh et al.
2015, keeps such a map for the same purpose.)
"""
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from followme.core.checks import check_number, check_positive
from followme.core.laser.scan import Scan
from followme.core.laser.tracker import Transform2D, to_frame


@dataclass(frozen=True)
class LocalMapParams:
    """LocalMap parameters (see the module doc): resolution / size / person_radius / max_range m,
    hit / free / occupied / low / high log-odds."""

    resolution: float = 0.1
    size: float = 20.0
    hit: float = 0.3
    free: float = 0.1
    occupied: float = 0.9
    low: float = -1.0
    high: float = 3.0
    person_radius: float = 0.4
    max_range: float = 8.0

    def __post_init__(self):
        for name in ("resolution", "size", "hit", "free", "occupied", "high", "person_radius",
                     "max_range"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(self, "low", check_number("low", self.low, high=0.0))
        if self.occupied >= self.high:
            raise ValueError(f"occupied ({self.occupied}) must be below high ({self.high})")


class LocalMap:
    """The occupancy grid of the module doc; :meth:`update` once per scan, :meth:`static` for the
    candidates of that scan."""

    def __init__(self, params: Optional[LocalMapParams] = None, **overrides):
        self.params = params or LocalMapParams(**overrides)
        self.cells = int(round(self.params.size / self.params.resolution))
        self.log_odds = np.zeros((self.cells, self.cells), dtype=np.float32)
        self.origin: Optional[np.ndarray] = None       # the grid's corner in the tracking frame

    def _recentre(self, scanner: np.ndarray) -> None:
        half = self.params.size / 2.0
        if self.origin is None:
            self.origin = scanner - half
            return
        if np.all(np.abs(scanner - (self.origin + half)) < half / 2.0):
            return
        shift = np.round((scanner - half - self.origin) / self.params.resolution).astype(int)
        moved = np.zeros_like(self.log_odds)
        n = self.cells
        (sx, sy) = shift
        src_x, dst_x = slice(max(sx, 0), n + min(sx, 0)), slice(max(-sx, 0), n + min(-sx, 0))
        src_y, dst_y = slice(max(sy, 0), n + min(sy, 0)), slice(max(-sy, 0), n + min(-sy, 0))
        moved[dst_y, dst_x] = self.log_odds[src_y, src_x]
        self.log_odds = moved
        self.origin = self.origin + shift * self.params.resolution

    def _index(self, points: np.ndarray):
        """(rows, cols, inside) of ``points`` (n, 2) of the tracking frame."""
        cells = np.floor((points - self.origin) / self.params.resolution).astype(np.int64)
        inside = np.all((cells >= 0) & (cells < self.cells), axis=1)
        return cells[:, 1], cells[:, 0], inside

    def update(self, scan: Scan, transform: Optional[Transform2D],
               people: Sequence[Sequence[float]] = ()) -> None:
        """Add ``scan`` (its frame at ``transform`` in the tracking frame; None: the same) with
        the positions of moving people ``people`` (n, 2, tracking frame) left out."""
        p = self.params
        pose = (0.0, 0.0, 0.0) if transform is None else tuple(transform)
        scanner = np.array(pose[:2], dtype=np.float64)
        self._recentre(scanner)
        points = scan.points(p.max_range)
        ends = to_frame(points.xy, transform)
        ranges = np.hypot(points.xy[:, 0], points.xy[:, 1])
        steps = np.arange(0.0, p.max_range, p.resolution)
        along = steps[None, :] < (ranges[:, None] - 2.0 * p.resolution)
        unit = (ends - scanner) / np.maximum(ranges, 1e-9)[:, None]
        crossed = scanner + unit[:, None, :] * steps[None, :, None]
        rows, cols, inside = self._index(crossed[along])
        free = np.zeros(self.log_odds.shape, dtype=bool)
        free[rows[inside], cols[inside]] = True
        people = np.asarray(people, dtype=np.float64).reshape(-1, 2)
        if len(people):
            near = np.linalg.norm(ends[:, None] - people[None], axis=2).min(axis=1)
            ends = ends[near > p.person_radius]
        rows, cols, inside = self._index(ends)
        hit = np.zeros(self.log_odds.shape, dtype=bool)
        hit[rows[inside], cols[inside]] = True
        self.log_odds[free & ~hit] -= p.free
        self.log_odds[hit] += p.hit
        np.clip(self.log_odds, p.low, p.high, out=self.log_odds)

    def static(self, positions: Sequence[Sequence[float]]) -> np.ndarray:
        """(n,) True for ``positions`` (n, 2, tracking frame) on an occupied cell (or a cell next
        to one)."""
        positions = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        out = np.zeros(len(positions), dtype=bool)
        if self.origin is None or not len(positions):
            return out
        rows, cols, inside = self._index(positions)
        for k in np.flatnonzero(inside):
            r, c = rows[k], cols[k]
            window = self.log_odds[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2]
            out[k] = bool(window.max() > self.params.occupied)
        return out
