"""The per-track Kalman filter of every norfair tracker here: constant velocity, real time steps.

norfair's own filters assume one step per frame; a robot's camera and laser drop frames and run
at different rates, so each tracker shares one :class:`FrameClock` (set to the time since the
previous update before each ``Tracker.update``) and every track's :class:`TimedKalmanFilter`
predicts with that dt and white-acceleration process noise (Q of the continuous model). Used by
the camera :class:`~followme.core.tracking.tracker.PeopleTracker` (box corners + floor position)
and the laser tracker of followme.core.laser (floor position).
"""
import numpy as np
from filterpy.kalman import KalmanFilter
from norfair.filter import FilterFactory


class FrameClock:
    """The time step (s) of the update being processed, shared by every track's filter."""

    def __init__(self):
        self.dt = 0.0


class TimedKalmanFilter(KalmanFilter):
    """filterpy's KalmanFilter over n measured coordinates and their velocities, predicting with
    the shared clock's dt: ``q`` (n,) process noise densities, ``r`` (n,) measurement stds,
    ``x0`` (n,) first measurement, ``v_std`` (n,) initial velocity stds."""

    def __init__(self, clock: FrameClock, q: np.ndarray, r: np.ndarray, x0: np.ndarray,
                 v_std: np.ndarray):
        n = x0.size
        super().__init__(dim_x=2 * n, dim_z=n)
        self._clock = clock
        self._q = q
        self.H = np.hstack([np.eye(n), np.zeros((n, n))])
        self.R = np.diag(r ** 2)
        self.x = np.concatenate([x0, np.zeros(n)]).reshape(-1, 1)
        self.P = np.diag(np.concatenate([r ** 2, v_std ** 2]))

    def predict(self, u=None, B=None, F=None, Q=None):
        n, dt = self._q.size, self._clock.dt
        F = np.eye(2 * n)
        F[:n, n:] = dt * np.eye(n)
        Q = np.zeros((2 * n, 2 * n))
        idx = np.arange(n)
        Q[idx, idx] = self._q * dt ** 3 / 3.0
        Q[idx, idx + n] = Q[idx + n, idx] = self._q * dt ** 2 / 2.0
        Q[idx + n, idx + n] = self._q * dt
        super().predict(F=F, Q=Q)


class TimedFilterFactory(FilterFactory):
    """norfair filter factory of :class:`TimedKalmanFilter`
    with per-coordinate ``r``, ``q``, ``v_std``."""

    def __init__(self, clock: FrameClock, r, q, v_std):
        self.clock = clock
        self.r, self.q, self.v_std = (np.asarray(a, dtype=float).reshape(-1) for a in (r, q, v_std))

    def create_filter(self, initial_detection: np.ndarray) -> KalmanFilter:
        return TimedKalmanFilter(self.clock, self.q, self.r,
                                 initial_detection.reshape(-1).astype(float), self.v_std)
