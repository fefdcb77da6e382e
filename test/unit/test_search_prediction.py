"""followme.core.follower.prediction: the target's motion kept while lost, on a map, std growing."""
import math

import numpy as np
import pytest

from followme.core.follower.occupancy import OccupancyGrid
from followme.core.follower.prediction import TargetPredictor, walk

RES = 0.05


def l_corridor(closed=False):
    """Corridor A along x (x 0..6, y 0..1.6), corridor B up from its end (x 4.4..6, y 0..6).

    ``closed``: no corridor B, a dead end at x = 6.
    """
    occupied = np.ones((int(7 / RES), int(7 / RES)), dtype=bool)

    def carve(x0, x1, y0, y1):
        occupied[int(round(y0 / RES)):int(round(y1 / RES)),
                 int(round(x0 / RES)):int(round(x1 / RES))] = False

    carve(0.0, 6.0, 0.0, 1.6)
    if not closed:
        carve(4.4, 6.0, 0.0, 6.0)
    # a 0.5 m wall below and left of it
    return OccupancyGrid.from_array(np.pad(occupied, ((10, 0), (10, 0)), constant_values=True),
                                    RES, (-0.5, -0.5, 0.0))


def walking(predictor, start, velocity, t0=0.0, seconds=2.0, rate=10.0):
    """Feed a target walking from ``start`` at ``velocity`` for ``seconds``;
    returns the last time."""
    n = int(seconds * rate)
    for i in range(n + 1):
        t = t0 + i / rate
        predictor.update((start[0] + velocity[0] * (t - t0), start[1] + velocity[1] * (t - t0)), t)
    return t0 + n / rate


def test_nothing_before_the_first_update_and_after_keep():
    predictor = TargetPredictor(keep=10.0)
    assert predictor.predict(0.0) is None
    predictor.update((1.0, 2.0), 0.0)
    assert predictor.predict(10.0) is not None
    assert predictor.predict(10.1) is None


def test_velocity_is_estimated_and_extrapolated_up_to_the_horizon():
    predictor = TargetPredictor(horizon=3.0)
    last = walking(predictor, (0.0, 0.0), (0.8, 0.0))
    p = predictor.predict(last + 2.0)
    assert p.velocity[0] == pytest.approx(0.8, abs=0.05) and abs(p.velocity[1]) < 0.05
    assert p.position[0] == pytest.approx(1.6 + 1.6, abs=0.15)
    assert p.age == pytest.approx(2.0)
    # past the horizon the mean stops ...
    far, farther = predictor.predict(last + 5.0), predictor.predict(last + 9.0)
    assert far.position == pytest.approx(farther.position)
    assert far.position[0] == pytest.approx(1.6 + 0.8 * 3.0, abs=0.2)
    # ... and the uncertainty keeps growing
    stds = [predictor.predict(last + dt).std for dt in (0.0, 1.0, 3.0, 5.0, 9.0)]
    assert stds == sorted(stds) and stds[-1] > 5 * stds[0]


def test_a_standing_target_is_predicted_where_it_stands():
    predictor = TargetPredictor()
    last = walking(predictor, (2.0, 1.0), (0.0, 0.0))
    p = predictor.predict(last + 4.0)
    assert p.position == pytest.approx((2.0, 1.0), abs=0.02)
    assert p.path == (p.position,)


def test_old_and_repeated_stamps_are_ignored():
    predictor = TargetPredictor()
    predictor.update((0.0, 0.0), 1.0)
    predictor.update((5.0, 5.0), 1.0)
    predictor.update((5.0, 5.0), 0.5)
    assert predictor.predict(1.0).position == pytest.approx((0.0, 0.0))


def test_the_prediction_turns_the_corridor_corner_instead_of_crossing_the_wall():
    grid = l_corridor()
    predictor = TargetPredictor(horizon=6.0)
    last = walking(predictor, (1.0, 0.8), (1.0, 0.0))             # at (3.0, 0.8) heading +x
    straight = predictor.predict(last + 5.0)   # no map: (8, 0.8), through the wall
    assert straight.position[0] == pytest.approx(8.0, abs=0.3)
    p = predictor.predict(last + 5.0, grid)
    x, y = p.position
    assert 4.4 <= x <= 6.0 and y > 2.0, p.path                    # up corridor B
    assert not p.blocked
    for a, b in zip(p.path, p.path[1:]):
        assert grid.line_of_sight(a, b)
    walked = sum(math.dist(a, b) for a, b in zip(p.path, p.path[1:]))
    assert walked == pytest.approx(5.0 * math.hypot(*p.velocity), rel=0.05)


def test_a_dead_end_stops_the_prediction_at_the_wall():
    grid = l_corridor(closed=True)
    predictor = TargetPredictor(horizon=6.0)
    last = walking(predictor, (1.0, 0.8), (1.0, 0.0))
    p = predictor.predict(last + 5.0, grid)
    assert p.blocked
    assert 5.5 < p.position[0] < 6.0 and p.position[1] == pytest.approx(0.8, abs=0.9)
    assert not grid.occupied(p.position)


def test_walk_without_a_wall_is_a_straight_line():
    grid = l_corridor()
    points, blocked = walk(grid, (0.5, 0.8), 0.0, 2.0)
    assert not blocked and len(points) == 2
    assert points[-1] == pytest.approx((2.5, 0.8))


def test_bad_input_is_rejected_by_name():
    with pytest.raises(ValueError, match="keep"):
        TargetPredictor(keep=0.0)
    with pytest.raises(ValueError, match="position"):
        TargetPredictor().update((1.0,), 0.0)
    with pytest.raises(ValueError, match="now"):
        TargetPredictor().predict(float("nan"))
