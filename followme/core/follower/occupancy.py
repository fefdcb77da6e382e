"""OccupancyGrid: the map as nav_msgs/OccupancyGrid gives it, with the queries the search needs.

ROS-free: built from the message's flat ``data`` (row-major from the lower-left cell, values
-1 unknown, 0..100 occupancy probability), ``width``, ``height``, ``resolution`` and the origin
pose ``(x, y, yaw)`` of the lower-left cell's corner. Queries are in map coordinates (metres):

- :meth:`OccupancyGrid.occupied` / :meth:`OccupancyGrid.free`: per point; outside the grid is
  unknown (neither free nor occupied).
- :meth:`OccupancyGrid.clearance`: the distance from a point to the nearest occupied or unknown
  cell (scipy.ndimage.distance_transform_edt, computed once per grid).
- :meth:`OccupancyGrid.line_of_sight`: True when the segment between two points crosses no
  occupied cell. Hand-written: the segment is sampled every quarter cell (numpy, vectorised),
  since neither numpy nor scipy ships a grid ray cast (skimage.draw.line does, but scikit-image is
  not a dependency and is too large for this one function). A sample step of a quarter cell misses
  at most a corner of a cell clipped by less than that, which a camera ray does not care about.
"""
import math
from typing import Optional, Sequence, Tuple

import numpy as np
from scipy import ndimage

from followme.core.checks import check_int, check_number, check_point, check_positive

#: map_server's default occupied_thresh (0.65) on the 0..100 scale
OCCUPIED_THRESHOLD = 65
#: map_server's default free_thresh (0.196) on the 0..100 scale
FREE_THRESHOLD = 20
UNKNOWN = -1


class OccupancyGrid:
    """A 2D occupancy grid in the map frame (see the module docstring for the conventions).

    A cell is occupied at ``>= occupied_threshold``, free at ``0 <= value < free_threshold``,
    unknown otherwise (-1, or between the thresholds).
    """

    def __init__(self, data: Sequence[int], width: int, height: int, resolution: float,
                 origin: Sequence[float] = (0.0, 0.0, 0.0),
                 occupied_threshold: int = OCCUPIED_THRESHOLD,
                 free_threshold: int = FREE_THRESHOLD) -> None:
        self.width = check_int("width", width, low=1)
        self.height = check_int("height", height, low=1)
        self.resolution = check_positive("resolution", resolution)
        origin = check_point("origin (x, y, yaw)", origin, 3)
        self.origin = (float(origin[0]), float(origin[1]), float(origin[2]))
        occupied_threshold = check_int("occupied_threshold", occupied_threshold, low=1, high=100)
        free_threshold = check_int("free_threshold", free_threshold, low=1, high=occupied_threshold)
        values = np.asarray(data)
        if values.dtype.kind not in "iu" or values.size != self.width * self.height:
            raise ValueError(f"data must be width * height = {self.width * self.height} integers, "
                             f"got {values.size} of dtype {values.dtype}")
        values = values.astype(np.int16).reshape(self.height, self.width)
        if values.min() < UNKNOWN or values.max() > 100:
            raise ValueError(f"data values must be -1 (unknown) or 0..100, "
                             f"got [{values.min()}, {values.max()}]")
        self.occupied_cells = values >= occupied_threshold
        self.free_cells = (values >= 0) & (values < free_threshold)
        self._cos, self._sin = math.cos(self.origin[2]), math.sin(self.origin[2])
        self._clearance: Optional[np.ndarray] = None
        # margin -> cells within it of an occupied one (sight lines, :meth:`sees`)
        self._blocking = {}

    @classmethod
    def from_array(cls, occupied: np.ndarray, resolution: float,
                   origin: Sequence[float] = (0.0, 0.0, 0.0)) -> "OccupancyGrid":
        """A fully known grid from a boolean ``occupied[row, col]`` array (row 0 at the origin)."""
        occupied = np.asarray(occupied, dtype=bool)
        if occupied.ndim != 2:
            raise ValueError(f"occupied must be a 2D array, got shape {occupied.shape}")
        return cls(np.where(occupied, 100, 0).ravel(), occupied.shape[1], occupied.shape[0],
                   resolution, origin)

    # -- coordinates ---------------------------------------------------------------------------
    def cells(self, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """``(rows, cols)`` integer arrays of the cells holding ``points`` [N, 2]
        (may be outside)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        dx, dy = p[:, 0] - self.origin[0], p[:, 1] - self.origin[1]
        gx = (self._cos * dx + self._sin * dy) / self.resolution
        gy = (-self._sin * dx + self._cos * dy) / self.resolution
        return np.floor(gy).astype(np.int64), np.floor(gx).astype(np.int64)

    def centers(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Map coordinates [N, 2] of the centres of the cells ``(rows, cols)``."""
        gx = (np.asarray(cols, dtype=np.float64) + 0.5) * self.resolution
        gy = (np.asarray(rows, dtype=np.float64) + 0.5) * self.resolution
        return np.stack([self.origin[0] + self._cos * gx - self._sin * gy,
                         self.origin[1] + self._sin * gx + self._cos * gy], axis=1)

    def _lookup(self, cells: np.ndarray, points: np.ndarray, outside: bool) -> np.ndarray:
        rows, cols = self.cells(points)
        inside = (rows >= 0) & (rows < self.height) & (cols >= 0) & (cols < self.width)
        result = np.full(rows.shape, outside, dtype=bool)
        result[inside] = cells[rows[inside], cols[inside]]
        return result

    # -- queries -------------------------------------------------------------------------------
    def occupied(self, point: Sequence[float]) -> bool:
        """True when ``point`` (x, y) lies in an occupied cell (outside the grid: False)."""
        return bool(self._lookup(self.occupied_cells, check_point("point", point, 2), False)[0])

    def free(self, point: Sequence[float]) -> bool:
        """True when ``point`` (x, y) lies in a known free cell (outside the grid: False)."""
        return bool(self._lookup(self.free_cells, check_point("point", point, 2), False)[0])

    def clearance_map(self) -> np.ndarray:
        """[height, width] metres from each cell centre to the nearest non-free cell (0 there)."""
        if self._clearance is None:
            # cells off the grid count as not free: pad with one ring of them
            padded = np.pad(self.free_cells, 1, constant_values=False)
            self._clearance = ndimage.distance_transform_edt(padded)[1:-1, 1:-1] * self.resolution
        return self._clearance

    def clearance(self, point: Sequence[float]) -> float:
        """Metres from ``point`` (x, y) to the nearest non-free cell; 0 off the grid or not free."""
        rows, cols = self.cells(check_point("point", point, 2))
        r, c = int(rows[0]), int(cols[0])
        if not (0 <= r < self.height and 0 <= c < self.width):
            return 0.0
        return float(self.clearance_map()[r, c])

    def line_of_sight(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """True when the segment ``a`` -> ``b`` (x, y) crosses no occupied cell (ends included).

        Unknown cells and the outside of the grid do not block the view.
        """
        a = check_point("a", a, 2)
        b = check_point("b", b, 2)
        samples = max(2, int(math.ceil(np.hypot(*(b - a)) / (self.resolution / 4.0))) + 1)
        t = np.linspace(0.0, 1.0, samples)[:, None]
        return not self._lookup(self.occupied_cells, a + t * (b - a), False).any()

    def _blocking_cells(self, margin: float) -> np.ndarray:
        if margin not in self._blocking:
            distance = ndimage.distance_transform_edt(~self.occupied_cells) * self.resolution
            self._blocking[margin] = distance < margin if margin > 0 else self.occupied_cells
        return self._blocking[margin]

    def sees(self, origin: Sequence[float], points: np.ndarray, max_range: float,
             margin: float = 0.0) -> np.ndarray:
        """[N] bool: each of ``points`` [N, 2] is within ``max_range`` of ``origin`` (x, y) and in
        its line of sight (as :meth:`line_of_sight`, sampled every cell), passing ``margin`` metres
        clear of occupied cells (a sight line that grazes a corner is not counted on)."""
        o = check_point("origin", origin, 2)
        blocking = self._blocking_cells(check_number("margin", margin, low=0.0))
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        d = np.hypot(p[:, 0] - o[0], p[:, 1] - o[1])
        out = d <= check_number("max_range", max_range, low=0.0)
        index = np.flatnonzero(out)
        if index.size:
            n = max(2, int(math.ceil(d[index].max() / self.resolution)) + 1)
            t = np.linspace(0.0, 1.0, n)[None, :, None]
            samples = o + t * (p[index] - o)[:, None, :]
            blocked = self._lookup(blocking, samples.reshape(-1, 2), False).reshape(index.size, n)
            out[index[blocked.any(axis=1)]] = False
        return out

    def free_run(self, start: Sequence[float], heading: float, length: float,
                 step: Optional[float] = None) -> float:
        """How far (metres, up to ``length``) one can go from ``start`` along ``heading`` in
        non-occupied cells."""
        start = check_point("start", start, 2)
        heading = check_number("heading", heading)
        length = check_number("length", length, low=0.0)
        step = self.resolution / 2.0 if step is None else check_positive("step", step)
        n = int(math.ceil(length / step))
        if n == 0:
            return 0.0
        s = np.arange(1, n + 1) * (length / n)
        points = start + s[:, None] * np.array([math.cos(heading), math.sin(heading)])
        blocked = self._lookup(self.occupied_cells, points, False)
        if not blocked.any():
            return float(length)
        first = int(np.argmax(blocked))
        return float(s[first - 1]) if first > 0 else 0.0
