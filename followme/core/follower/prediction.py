"""Target motion prediction for the search: where the target was going on the map, with uncertainty.

:class:`TargetPredictor` keeps a 2D constant-velocity
:class:`followme.core.target.filter.TargetFilter` fed with the target positions the follower
receives (perception's filtered ``target_pose``, whose velocity it does not publish) and keeps its
state while the target is held or lost, for up to ``keep`` seconds. :meth:`TargetPredictor.predict`
extrapolates it to a time: the mean moves at the filtered velocity for at most ``horizon`` seconds
(a person does not walk on forever; after that the prediction stays put), and the position
covariance grows as the filter's own model says (``F P F' + Q``) for the whole elapsed time, so the
uncertainty keeps growing after the mean stops.

With an :class:`followme.core.follower.occupancy.OccupancyGrid` the predicted path does not go
through walls: it is walked in half-cell steps; where the next step would enter an occupied cell
the walker turns by the smallest of +-45, +-90 degrees that is free (at equal turns, toward the
longer free run: a person at a corridor's end turns into the open side), never more than 90
degrees away from the original heading (a person does not walk back the way they came), and stops
when no turn is free. The distance walked is the same as on the straight path (speed * time).
"""
import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

from followme.core.checks import check_number, check_point, check_positive, wrap_angle
from followme.core.follower.occupancy import OccupancyGrid
from followme.core.target.filter import TargetFilter

TURNS = (math.pi / 4, math.pi / 2)
STANDING_SPEED = 0.1        # m/s: below this the target is taken as standing (no heading)
LOOK_AHEAD_CELLS = 4        # cells of free run wanted straight ahead before the walker turns


@dataclass(frozen=True)
class MotionPrediction:
    """The predicted target at ``time``: ``position`` (x, y), position ``std`` (m, isotropic: the
    root of the covariance's largest eigenvalue), ``velocity`` (vx, vy) at the last update,
    ``path`` (the walked points, from the last update's position), ``blocked`` (the walk met a
    wall it could not turn away from), ``age`` (seconds since the last update)."""

    time: float
    position: Tuple[float, float]
    std: float
    velocity: Tuple[float, float]
    path: Tuple[Tuple[float, float], ...]
    blocked: bool
    age: float

    @property
    def speed(self) -> float:
        return math.hypot(*self.velocity)


class TargetPredictor:
    """Constant-velocity prediction of the target, kept ``keep`` seconds after the last update.

    ``horizon``: seconds the mean keeps moving after the last update; ``process_noise`` (m^2/s^3)
    and ``measurement_noise`` (m) as in :class:`TargetFilter`. The measurements are already
    filtered positions, hence the small measurement noise; the process noise is a tenth of
    perception's (0.5, tuned for 15 Hz tracking): over a search's seconds a walking person's
    velocity changes little, and 0.05 gives about 1.5 m std 5 s after the last sighting.
    """

    def __init__(self, keep: float = 60.0, horizon: float = 6.0, process_noise: float = 0.05,
                 measurement_noise: float = 0.05, initial_velocity_std: float = 1.0) -> None:
        self.keep = check_positive("keep", keep)
        self.horizon = check_number("horizon", horizon, low=0.0)
        self._filter = TargetFilter(t_exp=self.keep, process_noise=process_noise,
                                    measurement_noise=measurement_noise, dims=2,
                                    initial_velocity_std=initial_velocity_std)

    @property
    def last_update(self) -> Optional[float]:
        return self._filter.last_update

    def update(self, position: Sequence[float], stamp: float) -> None:
        """Add a target position (x, y) seen at ``stamp``
        (a stamp not newer than the last is ignored)."""
        position = check_point("position", position, 2)
        stamp = check_number("stamp", stamp)
        if self._filter.last_update is not None and stamp <= self._filter.last_update:
            return
        self._filter.update(position, stamp)

    def reset(self) -> None:
        self._filter.reset()

    def predict(self, now: float,
                grid: Optional[OccupancyGrid] = None) -> Optional[MotionPrediction]:
        """The prediction at ``now``, constrained by ``grid`` when given;
        None when nothing is kept."""
        now = check_number("now", now)
        if not self._filter.is_valid(now):
            return None
        x, P = self._filter.state
        age = max(0.0, now - self._filter.last_update)
        F, Q = self._filter.transition(age)
        cov = (F @ P @ F.T + Q)[:2, :2]
        std = float(math.sqrt(max(np.linalg.eigvalsh(cov).max(), 0.0)))
        start, velocity = x[:2], x[2:]
        speed = float(np.hypot(*velocity))
        moving = min(age, self.horizon)
        if speed < STANDING_SPEED or moving == 0.0:
            path, blocked = [start], False
        elif grid is None:
            path, blocked = [start, start + velocity * moving], False
        else:
            path, blocked = walk(grid, start, math.atan2(velocity[1], velocity[0]), speed * moving)
        end = path[-1]
        return MotionPrediction(now, (float(end[0]), float(end[1])), std,
                                (float(velocity[0]), float(velocity[1])),
                                tuple((float(p[0]), float(p[1])) for p in path), blocked, age)


def walk(grid: OccupancyGrid, start: Sequence[float], heading: float, length: float):
    """Walk ``length`` metres from ``start`` along ``heading`` on ``grid`` without entering an
    occupied cell (turns as in the module docstring). Returns ``(points, blocked)``: the start,
    each turning point and the end; ``blocked`` when the walk stopped short at a wall."""
    step = grid.resolution / 2.0
    original = heading
    position = np.asarray(start, dtype=np.float64)
    points = [position.copy()]
    walked, blocked = 0.0, False
    ahead = LOOK_AHEAD_CELLS * grid.resolution
    while walked < length - 1e-9:
        run = grid.free_run(position, heading, min(ahead, length - walked), step)
        if run >= min(ahead, length - walked) - 1e-9:
            advance = min(step, length - walked)
            position = position + advance * np.array([math.cos(heading), math.sin(heading)])
            walked += advance
            continue
        turned = _turn(grid, position, heading, ahead, step, original)
        if turned is None:
            # go as close to the wall as the free run allows, then stop
            if run > 0:
                position = position + run * np.array([math.cos(heading), math.sin(heading)])
            blocked = True
            break
        points.append(position.copy())
        heading = turned
    if not points or not np.allclose(points[-1], position):
        points.append(position)
    return points, blocked


def _turn(grid: OccupancyGrid, position: np.ndarray, heading: float, ahead: float, step: float,
          original: float) -> Optional[float]:
    for turn in TURNS:
        signs = [sign for sign in (1.0, -1.0)
                 if abs(wrap_angle(heading + sign * turn - original)) <= math.pi / 2 + 1e-9]
        runs = {sign: grid.free_run(position, heading + sign * turn, ahead, step) for sign in signs}
        open_sides = [sign for sign, run in runs.items() if run >= ahead - 1e-9]
        if open_sides:
            best = max(open_sides,
                       key=lambda sign: grid.free_run(position, heading + sign * turn, 4 * ahead,
                                                      step))
            return heading + best * turn
    return None
