"""Goal execution for the move_base stand-in: plan, replan, pure pursuit, tolerances.

:class:`Navigator` is ROS-free and driven by the simulator's fixed step. ``start`` plans from the
robot to the goal (people as obstacles) and fails with the planner's reason; ``step`` returns the
(v, w) command and the goal's state. It replans every ``replan_period`` so walking people are
avoided; when no path exists it stops and, if none appears within ``blocked_timeout``, aborts.
Control: a pure-pursuit point ``lookahead`` ahead on the path; a heading error above 60 deg turns in
place first; the speed ramps down over the last ``slow_radius``. Inside ``xy_tolerance`` the base
turns to the goal yaw and the goal succeeds within ``yaw_tolerance``.
"""
import math

import numpy as np

from followme.core.checks import wrap_angle

ACTIVE, SUCCEEDED, ABORTED = "active", "succeeded", "aborted"


class Navigator:
    """Drives a unicycle base to one goal at a time along a :class:`GridPlanner` path."""

    def __init__(self, planner, v_max, w_max, xy_tolerance=0.15, yaw_tolerance=0.2, lookahead=0.4,
                 replan_period=0.5, blocked_timeout=2.0, slow_radius=0.5):
        for name, value in (("v_max", v_max), ("w_max", w_max), ("xy_tolerance", xy_tolerance),
                            ("yaw_tolerance", yaw_tolerance), ("lookahead", lookahead),
                            ("replan_period", replan_period), ("blocked_timeout", blocked_timeout),
                            ("slow_radius", slow_radius)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be > 0, got {value!r}")
        self.planner = planner
        self.v_max, self.w_max = float(v_max), float(w_max)
        self.xy_tolerance, self.yaw_tolerance = float(xy_tolerance), float(yaw_tolerance)
        self.lookahead, self.replan_period = float(lookahead), float(replan_period)
        self.blocked_timeout, self.slow_radius = float(blocked_timeout), float(slow_radius)
        self.goal = self.path = None
        self.arrived = False

    def start(self, goal, t, pose, people=()):
        """Begin goal (x, y, yaw) at time t; returns '' or the reason it cannot be reached."""
        if len(goal) != 3 or not all(math.isfinite(g) for g in goal):
            raise ValueError(f"goal must be finite (x, y, yaw), got {goal!r}")
        self.goal = tuple(float(g) for g in goal)
        self.arrived = False
        self.blocked_since = None
        result = self.planner.plan(pose[:2], self.goal[:2], people)
        self.path, self.planned_at = result.path, t
        if result.path is None:
            self.goal = None
        return result.reason

    def cancel(self):
        """Forget the current goal."""
        self.goal = self.path = None

    def step(self, t, pose, people=()):
        """(v, w, state, message) for this step; state is ACTIVE, SUCCEEDED or ABORTED."""
        if self.goal is None:
            return 0.0, 0.0, ABORTED, "no goal"
        gx, gy, gyaw = self.goal
        distance = math.hypot(gx - pose[0], gy - pose[1])
        if distance <= self.xy_tolerance or (self.arrived and distance <= 2 * self.xy_tolerance):
            self.arrived = True
            error = wrap_angle(gyaw - pose[2])
            if abs(error) <= self.yaw_tolerance:
                self.goal = self.path = None
                return 0.0, 0.0, SUCCEEDED, f"goal reached ({distance:.2f} m, {error:.2f} rad off)"
            return (0.0, float(np.clip(2.0 * error, -self.w_max, self.w_max)), ACTIVE,
                    "turning to the goal yaw")
        self.arrived = False
        if t - self.planned_at >= self.replan_period or self.path is None:
            result = self.planner.plan(pose[:2], self.goal[:2], people)
            self.planned_at = t
            self.path = result.path
            if result.path is None:
                self.blocked_since = t if self.blocked_since is None else self.blocked_since
                if t - self.blocked_since >= self.blocked_timeout:
                    self.goal = None
                    return 0.0, 0.0, ABORTED, result.reason
            else:
                self.blocked_since = None
        if self.path is None:
            return 0.0, 0.0, ACTIVE, "waiting for a free path"
        target = self._lookahead_point(pose)
        alpha = wrap_angle(math.atan2(target[1] - pose[1], target[0] - pose[0]) - pose[2])
        w = float(np.clip(2.5 * alpha, -self.w_max, self.w_max))
        if abs(alpha) > math.pi / 3:
            return 0.0, w, ACTIVE, "turning toward the path"
        v = self.v_max * min(1.0, max(distance / self.slow_radius, 0.2)) * math.cos(alpha)
        return v, w, ACTIVE, f"following the path ({distance:.2f} m to go)"

    def _lookahead_point(self, pose):
        path = self.path
        gaps = np.linalg.norm(path - np.asarray(pose[:2]), axis=1)
        nearest = int(np.argmin(gaps))
        ahead = np.nonzero(gaps[nearest:] >= self.lookahead)[0]
        return path[nearest + ahead[0]] if ahead.size else path[-1]
