"""The simulated 2D laser scanner: one planar scan of the world by vectorised ray casting.

:class:`~followme.sim.laser_spec.LaserSpec` is the scanner (a scenario's optional ``robot.laser``):
mounted at ``x, y`` (m, base_link) and ``z`` (m, the scan plane's height), looking along ``yaw``;
``fov`` degrees centred on it, one beam every ``resolution`` degrees, returns from ``min_range``
to ``max_range`` m, ``rate`` scans per second of simulated time, Gaussian range noise of std
``noise`` m (seeded: ``seed``, so runs repeat).

:class:`LaserRenderer` casts every beam at once (numpy, no per-beam loop) against the edges of the
static prisms (walls, boxes) and the vertical cylinders of the people's bodies (elliptic, so any
body part works; at the default 0.3 m only the two legs, which swing with the walk phase, see
:func:`followme.sim.people.body`) that cross the scan plane. A beam that hits nothing within
``max_range`` returns ``inf`` (sensor_msgs/LaserScan's "no return"); a noisy range is clipped at
``min_range``. The robot's own body is not in the world, so it never shadows the scanner.
"""
import math
from typing import Sequence, Tuple

import numpy as np

from followme.sim.laser_spec import LaserSpec
from followme.sim.render import Cylinder, Prism


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class LaserRenderer:
    """Scans of a :class:`LaserSpec` (see the module doc); the static geometry is prepared once."""

    def __init__(self, spec: LaserSpec, static: Sequence[Prism]):
        self.spec = spec
        self.rng = np.random.default_rng(spec.seed)
        angles = spec.angle_min + spec.angle_increment * np.arange(spec.beams)
        self.local_directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        starts, edges = [], []
        for prism in static:
            if prism.z0 <= spec.z <= prism.z1:
                polygon = np.asarray(prism.polygon, np.float64)
                starts.append(polygon)
                edges.append(np.roll(polygon, -1, axis=0) - polygon)
        self.seg_start = np.concatenate(starts) if starts else np.zeros((0, 2))
        self.seg_edge = np.concatenate(edges) if edges else np.zeros((0, 2))

    def pose(self, base_pose: Tuple[float, float, float]) -> Tuple[float, float, float]:
        """The scanner's (x, y, yaw) in the map for the base's (x, y, yaw)."""
        x, y, yaw = base_pose
        c, s = math.cos(yaw), math.sin(yaw)
        return (x + c * self.spec.x - s * self.spec.y, y + s * self.spec.x + c * self.spec.y,
                yaw + self.spec.yaw)

    def ranges(self, base_pose, primitives=()) -> np.ndarray:
        """(beams,) float32 ranges (m; inf = no return) seen from the base at ``base_pose`` among
        the static geometry and ``primitives`` (the people's; only vertical cylinders crossing the
        scan plane are hit)."""
        return self.cast(base_pose, primitives)[0]

    def cast(self, base_pose, primitives=()):
        """(ranges, instance): :meth:`ranges` and, per beam, the ``instance`` of the cylinder it hit
        (0: a wall, a box or nothing; before noise and the range limit)."""
        ox, oy, yaw = self.pose(base_pose)
        origin = np.array([ox, oy])
        c, s = math.cos(yaw), math.sin(yaw)
        directions = self.local_directions @ np.array([[c, s], [-s, c]])
        best = np.full(len(directions), np.inf)
        instance = np.zeros(len(directions), dtype=np.int64)
        if len(self.seg_start):
            denominator = _cross(directions[:, None, :], self.seg_edge[None, :, :])       # (n, m)
            offset = self.seg_start - origin                                            # (m, 2)
            with np.errstate(divide="ignore", invalid="ignore"):
                t = _cross(offset[None, :, :], self.seg_edge[None, :, :]) / denominator
                u = _cross(offset[None, :, :], directions[:, None, :]) / denominator
            hit = (np.abs(denominator) > 1e-12) & (t > 0.0) & (u >= 0.0) & (u <= 1.0)
            best = np.minimum(best, np.where(hit, t, np.inf).min(axis=1))
        legs = [p for p in primitives if isinstance(p, Cylinder) and p.z0 <= self.spec.z <= p.z1]
        if legs:
            centers = np.array([p.center for p in legs], np.float64)                   # (k, 2)
            cos_k = np.cos([p.yaw for p in legs])
            sin_k = np.sin([p.yaw for p in legs])
            inv_a = 1.0 / np.array([p.a for p in legs])
            inv_b = 1.0 / np.array([p.b for p in legs])
            rel = origin - centers                                                      # (k, 2)
            # into each ellipse's frame, scaled to the unit circle
            # (the ray parameter t is unchanged)
            o_u = (rel[:, 0] * cos_k + rel[:, 1] * sin_k) * inv_a
            o_v = (-rel[:, 0] * sin_k + rel[:, 1] * cos_k) * inv_b
            # d_u, d_v: (n, k)
            d_u = (directions[:, None, 0] * cos_k + directions[:, None, 1] * sin_k) * inv_a
            d_v = (-directions[:, None, 0] * sin_k + directions[:, None, 1] * cos_k) * inv_b
            a = d_u ** 2 + d_v ** 2
            b = 2.0 * (o_u * d_u + o_v * d_v)
            cc = o_u ** 2 + o_v ** 2 - 1.0
            disc = b ** 2 - 4.0 * a * cc
            with np.errstate(invalid="ignore"):
                t = (-b - np.sqrt(disc)) / (2.0 * a)
            t = np.where((disc >= 0.0) & (t > 0.0), t, np.inf)
            nearest = t.argmin(axis=1)
            t_leg = t[np.arange(len(t)), nearest]
            ids = np.array([p.instance for p in legs], dtype=np.int64)
            instance = np.where(t_leg < best, ids[nearest], 0)
            best = np.minimum(best, t_leg)
        spec = self.spec
        if spec.noise > 0.0:
            best = best + self.rng.normal(0.0, spec.noise, best.shape)
        best = np.where(best > spec.max_range, np.inf, np.maximum(best, spec.min_range))
        return best.astype(np.float32), instance
