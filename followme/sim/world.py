"""The simulated world of one scenario: static map, scripted people, the robot base and a clock.

:class:`World` turns a :class:`~followme.sim.scenario.Scenario` into
* static geometry: walls and boxes as :class:`~followme.sim.render.Prism` (for the camera) and a
  boolean occupancy grid (for ``map``, the planner and collisions);
* :class:`~followme.sim.people.Walker` people, person k (1-based, scenario order) with instance
  id k, dressed as :mod:`followme.sim.appearance` says at the current time, and the scene's light
  factor; their gestures wait for the conditions reported to :meth:`World.notify`
  (:mod:`followme.sim.conditions`);
* a :class:`~followme.sim.base.UnicycleBase` robot with :class:`~followme.sim.base.Odometry`.

:meth:`World.step` advances the clock by a fixed ``dt`` and drives the base; it never looks at a
wall clock, so a run is the same at any speed. The base cannot enter a wall (the move is refused
and counted as a collision); people are scripted and may walk into the robot, which is counted too.
"""
import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np
from scipy import ndimage

from followme.sim.appearance import dressed, light_at
from followme.sim.base import Odometry, UnicycleBase
from followme.sim.conditions import GestureTimeline
from followme.sim.people import BODY_RADIUS, Walker, body
from followme.sim.render import Prism


def rectangle(center, size, yaw):
    """The four corners (counter-clockwise) of a size[0] x size[1] rectangle rotated by yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = size[0] / 2.0, size[1] / 2.0
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return local @ np.array([[c, s], [-s, c]]) + np.asarray(center, np.float64)


def wall_polygon(wall):
    """The rectangle of a wall segment, its thickness centred on the segment."""
    (x0, y0), (x1, y1) = wall.start, wall.end
    length = math.hypot(x1 - x0, y1 - y0)
    return rectangle(((x0 + x1) / 2, (y0 + y1) / 2), (length + wall.thickness, wall.thickness),
                     math.atan2(y1 - y0, x1 - x0))


def rasterise(polygons, origin, resolution, shape):
    """Boolean grid (rows = y) of the cells whose centre is inside any convex polygon."""
    grid = np.zeros(shape, bool)
    for poly in polygons:
        c0 = max(0, int(math.floor((poly[:, 0].min() - origin[0]) / resolution)))
        c1 = min(shape[1], int(math.ceil((poly[:, 0].max() - origin[0]) / resolution)) + 1)
        r0 = max(0, int(math.floor((poly[:, 1].min() - origin[1]) / resolution)))
        r1 = min(shape[0], int(math.ceil((poly[:, 1].max() - origin[1]) / resolution)) + 1)
        if c0 >= c1 or r0 >= r1:
            continue
        ys, xs = np.mgrid[r0:r1, c0:c1]
        px = origin[0] + (xs + 0.5) * resolution
        py = origin[1] + (ys + 0.5) * resolution
        inside = np.ones(px.shape, bool)
        edges = np.roll(poly, -1, axis=0) - poly
        for (ex, ey), (ox, oy) in zip(edges, poly):
            inside &= ex * (py - oy) - ey * (px - ox) >= 0
        # A polygon thinner than a cell still occupies the cells it crosses.
        if not inside.any():
            centre = poly.mean(axis=0)
            col = int((centre[0] - origin[0]) / resolution) - c0
            row = int((centre[1] - origin[1]) / resolution) - r0
            if 0 <= row < inside.shape[0] and 0 <= col < inside.shape[1]:
                inside[row, col] = True
        grid[r0:r1, c0:c1] |= inside
    return grid


@dataclass(frozen=True)
class CameraMount:
    """The camera's pose on the base: position (m) in base_link and yaw (rad);
    the camera is level."""

    x: float = 0.1
    y: float = 0.0
    z: float = 1.2
    yaw: float = 0.0


class World:
    """One scenario in simulation: clock ``t``, people, the robot and its odometry."""

    def __init__(self, scenario, odom_noise=(0.0, 0.0), seed=0):
        self.scenario = scenario
        spec = scenario.map
        self.origin = np.asarray(spec.origin, np.float64)
        self.resolution = spec.resolution
        self.shape = (int(math.ceil(spec.size[1] / spec.resolution)),
                      int(math.ceil(spec.size[0] / spec.resolution)))
        self.static = [Prism(wall_polygon(w), 0.0, w.height, w.material) for w in spec.walls]
        self.static += [Prism(rectangle(b.center, b.size, b.yaw), 0.0, b.height, b.material)
                        for b in spec.boxes]
        self.occupied = rasterise([p.polygon for p in self.static], self.origin, self.resolution,
                                  self.shape)
        self.timelines = [GestureTimeline(p.gestures) for p in scenario.people]
        self.walkers = [Walker(p, timeline) for p, timeline in zip(scenario.people, self.timelines)]
        robot = scenario.robot
        self.robot_radius = robot.radius
        self.base = UnicycleBase(robot.pose, robot.v_max, robot.w_max)
        self.odometry = Odometry(odom_noise[0], odom_noise[1], seed)
        self._clearance = self._distance_to_walls()
        self.t = 0.0
        self.collisions = 0
        self.in_contact = False
        if not self.is_free(*robot.pose[:2]):
            raise ValueError(f"robot.pose: the robot (radius {robot.radius:.2f} m) starts inside "
                             "a wall or box")

    def _distance_to_walls(self):
        if not self.occupied.any():
            return np.full(self.shape, np.inf)
        return ndimage.distance_transform_edt(~self.occupied) * self.resolution

    def clearance(self, x, y):
        """Distance (m) from (x, y) to the nearest wall or box cell; 0 outside the map."""
        col = int(math.floor((x - self.origin[0]) / self.resolution))
        row = int(math.floor((y - self.origin[1]) / self.resolution))
        if not (0 <= row < self.shape[0] and 0 <= col < self.shape[1]):
            return 0.0
        return float(self._clearance[row, col])

    def is_free(self, x, y):
        """True when a robot centred at (x, y) touches no wall or box (and is inside the map)."""
        return self.clearance(x, y) > self.robot_radius

    def _allowed(self, x, y):
        # A move is refused when it ends in contact and goes deeper into it (turning in place and
        # backing out stay possible).
        return self.is_free(x, y) or self.clearance(x, y) >= self.clearance(*self.base.pose[:2])

    def notify(self, condition):
        """A condition of the closed loop happened now (conditional gestures wait for them)."""
        for timeline in self.timelines:
            timeline.notify(condition, self.t)

    def people(self):
        """The :class:`~followme.sim.people.PersonState` of every person now."""
        return [w.state(self.t) for w in self.walkers]

    def step(self, dt, v, w):
        """Advance by ``dt`` seconds, driving the base at (v, w); returns the people's states."""
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        moved = self.base.step(v, w, dt, self._allowed)
        self.odometry.update(self.base.v, self.base.w, dt)
        self.t += dt
        people = self.people()
        touching = not moved or not self.is_free(*self.base.pose[:2]) or any(
            math.hypot(p.x - self.base.pose[0], p.y - self.base.pose[1])
            < BODY_RADIUS + self.robot_radius
            for p in people)
        if touching and not self.in_contact:
            self.collisions += 1
        self.in_contact = touching
        return people

    def camera_pose(self, mount):
        """The camera's (x, y, z, yaw) in the map frame for a :class:`CameraMount`."""
        x, y, yaw = self.base.pose
        c, s = math.cos(yaw), math.sin(yaw)
        return (x + c * mount.x - s * mount.y, y + s * mount.x + c * mount.y, mount.z,
                yaw + mount.yaw)

    def primitives(self, people=None):
        """Everything the camera can see, and each person's raised hand (or None), by person."""
        people = self.people() if people is None else people
        parts, hands = list(self.static), []
        for k, (spec, state) in enumerate(zip(self.scenario.people, people), start=1):
            prims, hand = body(dressed(spec, self.t), state, k)
            parts += prims
            hands.append(hand)
        return parts, hands

    def light(self):
        """The per-channel colour factor of the scene's lighting now
        (see followme.sim.appearance)."""
        return light_at(self.scenario.lighting, self.t)

    def map_to_odom(self) -> Tuple[float, float, float]:
        """The map -> odom transform (x, y, yaw) that makes odom -> base_link land
        on the true pose."""
        x, y, yaw = self.base.pose
        ox, oy, oyaw = self.odometry.pose
        t_yaw = yaw - oyaw
        c, s = math.cos(t_yaw), math.sin(t_yaw)
        return (x - (c * ox - s * oy), y - (s * ox + c * oy), t_yaw)
