"""The robot base: a unicycle with speed limits, and its (optionally noisy) wheel odometry.

:class:`UnicycleBase` holds the true pose in the map frame; :meth:`UnicycleBase.step` clips the
command to ``|v| <= v_max``, ``|w| <= w_max`` and integrates it exactly (along a circular arc) over
``dt``. A move the world refuses (``is_free`` false for the new position: a wall) leaves the pose
unchanged and reports a collision. :class:`Odometry` integrates the executed velocities with
multiplicative Gaussian noise into the ``odom`` frame, so ``map -> odom`` drifts as on a robot.
"""
import math

import numpy as np

from followme.core.checks import wrap_angle


def integrate(pose, v, w, dt):
    """The pose (x, y, yaw) after driving at (v, w) for ``dt`` seconds along an exact arc."""
    x, y, yaw = pose
    if abs(w) < 1e-9:
        return (x + v * dt * math.cos(yaw), y + v * dt * math.sin(yaw), yaw)
    new_yaw = yaw + w * dt
    radius = v / w
    return (x + radius * (math.sin(new_yaw) - math.sin(yaw)),
            y - radius * (math.cos(new_yaw) - math.cos(yaw)), wrap_angle(new_yaw))


class UnicycleBase:
    """A differential-drive base: pose (x, y, yaw) in the map frame, limits v_max, w_max."""

    def __init__(self, pose, v_max, w_max):
        for name, value in (("v_max", v_max), ("w_max", w_max)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be > 0, got {value!r}")
        if len(pose) != 3 or not all(math.isfinite(p) for p in pose):
            raise ValueError(f"pose must be finite (x, y, yaw), got {pose!r}")
        self.pose = tuple(float(p) for p in pose)
        self.v_max, self.w_max = float(v_max), float(w_max)
        self.v = self.w = 0.0

    def clip(self, v, w):
        """The command (v, w) within the limits."""
        return (float(np.clip(v, -self.v_max, self.v_max)),
                float(np.clip(w, -self.w_max, self.w_max)))

    def step(self, v, w, dt, is_free=lambda x, y: True):
        """Execute (v, w) for ``dt``; returns True, or False (pose kept, stopped) on a collision."""
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        v, w = self.clip(v, w)
        new = integrate(self.pose, v, w, dt)
        if not is_free(new[0], new[1]):
            self.v = self.w = 0.0
            return False
        self.pose, self.v, self.w = new, v, w
        return True


class Odometry:
    """Dead reckoning of the executed (v, w) with noise std ``noise_v`` * |v| and
    ``noise_w`` * |w|."""

    def __init__(self, noise_v=0.0, noise_w=0.0, seed=0):
        for name, value in (("noise_v", noise_v), ("noise_w", noise_w)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0, got {value!r}")
        self.noise_v, self.noise_w = float(noise_v), float(noise_w)
        self.rng = np.random.default_rng(seed)
        self.pose = (0.0, 0.0, 0.0)

    def update(self, v, w, dt):
        """Integrate one step of executed motion; returns the odom-frame pose."""
        if self.noise_v or self.noise_w:
            v *= 1.0 + self.noise_v * self.rng.standard_normal()
            w *= 1.0 + self.noise_w * self.rng.standard_normal()
        self.pose = integrate(self.pose, v, w, dt)
        return self.pose
