"""TargetFilter: a constant-velocity Kalman filter of the target's position that expires; the goal.

The filter runs in the fixed map frame; the ROS node transforms each camera-frame centroid to the
map (tf2, at the frame's stamp) before :meth:`TargetFilter.update`. :func:`goal_from_position`
turns the filtered position into the navigation goal (x, y, theta), as the paper does.
"""
import logging
import math
from typing import Optional, Sequence, Tuple

import numpy as np
from filterpy.common import Q_continuous_white_noise
from filterpy.kalman import KalmanFilter

log = logging.getLogger(__name__)

#: Seconds without a re-identified measurement before the target expires (the paper's t_exp). The
#: one default of perception_node's ~t_exp (the filter) and follower_node's (the safety distance).
T_EXP_DEFAULT = 3.0


class TargetFilter:
    """Constant-velocity Kalman filter (filterpy) of the target in the map frame, with expiration.

    State [position, velocity] in ``dims`` = 2 (x, y) or 3 (x, y, z) dimensions. The process noise
    is a continuous white acceleration of spectral density ``process_noise`` (m^2/s^3), integrated
    over each step's dt (taken from the stamps, never fixed); the measurement noise is an isotropic
    position std ``measurement_noise`` (m). The first update (or the first after expiry or
    :meth:`reset`) starts the filter at the measurement with zero velocity of std
    ``initial_velocity_std`` (m/s). Without an update for more than ``t_exp`` seconds the filter
    expires: :meth:`predict` returns None until the next update restarts it.

    Why the map frame and not the camera frame (the paper's choice): when the robot moves, a
    camera-frame position changes with the robot's own translation and rotation, which is not
    person motion. A constant-velocity model only holds in an inertial frame: a standing person
    seen from a turning robot sweeps a circle in the camera frame, and the filter would fit a
    velocity to the robot's turn. In the map frame the person's motion is what the model
    describes, the robot's odometry/localisation is removed by tf before the update, and during an
    occlusion the prediction stays where the person is in the world while the robot turns or
    drives, instead of being carried along with the camera.
    """

    def __init__(self, t_exp: float = T_EXP_DEFAULT, process_noise: float = 0.5,
                 measurement_noise: float = 0.1, dims: int = 3, initial_velocity_std: float = 1.0):
        if not (np.isfinite(t_exp) and t_exp > 0):
            raise ValueError(f"t_exp must be a positive number of seconds, got {t_exp!r}")
        if not (np.isfinite(process_noise) and process_noise >= 0):
            raise ValueError(f"process_noise must be >= 0 (m^2/s^3), got {process_noise!r}")
        if not (np.isfinite(measurement_noise) and measurement_noise > 0):
            raise ValueError(f"measurement_noise must be a positive std in metres, "
                             f"got {measurement_noise!r}")
        if dims not in (2, 3):
            raise ValueError(f"dims must be 2 or 3, got {dims!r}")
        if not (np.isfinite(initial_velocity_std) and initial_velocity_std > 0):
            raise ValueError(f"initial_velocity_std must be positive (m/s), "
                             f"got {initial_velocity_std!r}")
        self.t_exp = float(t_exp)
        self.process_noise = float(process_noise)
        self.measurement_noise = float(measurement_noise)
        self.dims = int(dims)
        self.initial_velocity_std = float(initial_velocity_std)
        self._kf = KalmanFilter(dim_x=2 * self.dims, dim_z=self.dims)
        self._kf.H = np.hstack([np.eye(self.dims), np.zeros((self.dims, self.dims))])
        self._kf.R = np.eye(self.dims) * self.measurement_noise ** 2
        self.last_update: Optional[float] = None

    def reset(self) -> None:
        """Forget the target: no output until the next update."""
        self.last_update = None

    def is_valid(self, stamp: float) -> bool:
        """True when the filter was updated no more than ``t_exp`` seconds before ``stamp`` (or
        after it: a ``stamp`` more than ``t_exp`` before the last update is of another timeline)."""
        return self.last_update is not None and abs(float(stamp) - self.last_update) <= self.t_exp

    @property
    def velocity(self) -> Optional[np.ndarray]:
        """The velocity estimate (m/s) at the last update, None before the first."""
        if self.last_update is None:
            return None
        return self._kf.x[self.dims:, 0].copy()

    @property
    def covariance(self) -> Optional[np.ndarray]:
        """The position covariance [dims, dims] at the last update, None before the first."""
        if self.last_update is None:
            return None
        return self._kf.P[:self.dims, :self.dims].copy()

    @property
    def state(self) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """``(x, P)``: the state [position, velocity] and its full covariance at the last
        update (copies), None before the first (for predictions beyond ``t_exp``, e.g. the
        follower's search)."""
        if self.last_update is None:
            return None
        return self._kf.x[:, 0].copy(), self._kf.P.copy()

    def transition(self, dt: float) -> Tuple[np.ndarray, np.ndarray]:
        """The model's ``(F, Q)`` over ``dt`` seconds (constant velocity, white acceleration)."""
        return self._transition(float(dt))

    def _check_position(self, position) -> np.ndarray:
        z = np.asarray(position, dtype=np.float64).reshape(-1)
        if z.shape != (self.dims,) or not np.all(np.isfinite(z)):
            raise ValueError(f"position must be {self.dims} finite numbers, got {position!r}")
        return z

    def _transition(self, dt: float) -> Tuple[np.ndarray, np.ndarray]:
        F = np.eye(2 * self.dims)
        F[:self.dims, self.dims:] = np.eye(self.dims) * dt
        Q = Q_continuous_white_noise(dim=2, dt=dt, spectral_density=self.process_noise,
                                     block_size=self.dims, order_by_dim=False)
        return F, Q

    def update(self, position: np.ndarray, stamp: float) -> None:
        """Predict to ``stamp`` (seconds), then correct with the measured ``position`` (map frame).

        A stamp older than the last update is ignored with a warning (late message); an update after
        expiry restarts the filter at ``position``, and so does one stamped more than ``t_exp``
        *before* the last update: the stamps went back (a clock reset, or the last update came from
        a future-stamped frame), and ignoring every later measurement would freeze the filter.
        """
        z = self._check_position(position)
        stamp = float(stamp)
        if not np.isfinite(stamp):
            raise ValueError(f"stamp must be finite, got {stamp!r}")
        if (self.last_update is not None
                and self.last_update - self.t_exp <= stamp < self.last_update):
            log.warning("TargetFilter: ignoring a measurement stamped %.3f, older than the last "
                        "update %.3f", stamp, self.last_update)
            return
        if not self.is_valid(stamp):
            if self.last_update is not None and stamp < self.last_update:
                log.warning("TargetFilter: a measurement stamped %.3f s before the last update "
                            "(more than t_exp): the stamps went back; restarting",
                            self.last_update - stamp)
            elif self.last_update is not None:
                log.info("TargetFilter: expired %.2f s after its last update; restarting",
                         stamp - self.last_update)
            self._kf.x = np.concatenate([z, np.zeros(self.dims)]).reshape(-1, 1)
            self._kf.P = np.diag([self.measurement_noise ** 2] * self.dims
                                 + [self.initial_velocity_std ** 2] * self.dims)
        else:
            F, Q = self._transition(stamp - self.last_update)
            self._kf.predict(F=F, Q=Q)
            self._kf.update(z)
        self.last_update = stamp

    def predict(self, stamp: float) -> Optional[np.ndarray]:
        """The position extrapolated to ``stamp`` (not stored); None if expired or never updated.

        A stamp before the last update gives the position at the last update (None when it is more
        than ``t_exp`` before it); a non-finite stamp is a ValueError.
        """
        if not np.isfinite(float(stamp)):
            raise ValueError(f"stamp must be finite, got {stamp!r}")
        if not self.is_valid(stamp):
            return None
        dt = max(0.0, float(stamp) - self.last_update)
        x = self._kf.x[:, 0]
        return x[:self.dims] + dt * x[self.dims:]


def goal_from_position(position_map: Sequence[float],
                       robot_xy: Optional[Sequence[float]] = None) -> Tuple[float, float, float]:
    """The goal (x, y, theta) for a target at ``position_map``: its projection on the map XY plane
    and the heading toward it, seen from ``robot_xy`` when given, else from the map origin.

    theta = atan2(y - y_robot, x - x_robot) in radians; 0 when the target is at the robot.
    """
    p = np.asarray(position_map, dtype=np.float64).reshape(-1)
    if p.shape not in ((2,), (3,)) or not np.all(np.isfinite(p)):
        raise ValueError(f"position_map must be 2 or 3 finite numbers, got {position_map!r}")
    origin = np.zeros(2)
    if robot_xy is not None:
        origin = np.asarray(robot_xy, dtype=np.float64).reshape(-1)
        if origin.shape != (2,) or not np.all(np.isfinite(origin)):
            raise ValueError(f"robot_xy must be 2 finite numbers, got {robot_xy!r}")
    x, y = float(p[0]), float(p[1])
    return x, y, math.atan2(y - origin[1], x - origin[0])
