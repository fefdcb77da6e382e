"""followme.core.target.filter: the constant-velocity TargetFilter with expiration, and the goal."""
import logging
import math

import numpy as np
import pytest

from followme.core.target.filter import TargetFilter, goal_from_position


def walker(t):
    """A person walking a straight line at (0.5, -0.3) m/s, chest height 1.2 m."""
    return np.array([1.0 + 0.5 * t, 2.0 - 0.3 * t, 1.2])


def test_first_steps_match_the_kalman_equations_by_hand():
    f = TargetFilter(process_noise=0.5, measurement_noise=0.1, dims=2, initial_velocity_std=1.0)
    f.update([0.0, 0.0], stamp=0.0)
    np.testing.assert_array_equal(f.velocity, [0.0, 0.0])
    f.update([0.1, 0.0], stamp=0.1)
    # per axis, P0 = diag(r^2, sv^2) = diag(0.01, 1), dt = 0.1, q = 0.5:
    # P- = F P0 F' + q [[dt^3/3, dt^2/2], [dt^2/2, dt]]
    #    = [[0.02 + 0.5e-3/3, 0.1 + 0.0025], [., 1.05]]
    p00, p10 = 0.02 + 0.0005 / 3, 0.1025
    k = np.array([p00, p10]) / (p00 + 0.01)     # gain = P-[:, 0] / (P-00 + r^2)
    assert k == pytest.approx([0.668508, 3.397790], abs=1e-6)
    np.testing.assert_allclose(f.predict(0.1), [k[0] * 0.1, 0.0], atol=1e-12)
    np.testing.assert_allclose(f.velocity, [k[1] * 0.1, 0.0], atol=1e-12)


def test_converges_on_a_straight_line_walker_with_irregular_stamps():
    f = TargetFilter(process_noise=0.5, measurement_noise=0.05, dims=3)
    rng = np.random.default_rng(1)
    t = 0.0
    for _ in range(100):
        # dt comes from the stamps; a fixed dt would bias the velocity
        t += rng.uniform(0.03, 0.25)
        f.update(walker(t), stamp=t)
    np.testing.assert_allclose(f.velocity, [0.5, -0.3, 0.0], atol=1e-3)
    np.testing.assert_allclose(f.predict(t), walker(t), atol=1e-3)
    np.testing.assert_allclose(f.predict(t + 1.0), walker(t + 1.0), atol=2e-3)


def test_noisy_walker_velocity_estimate():
    f = TargetFilter(process_noise=0.1, measurement_noise=0.05, dims=2)
    rng = np.random.default_rng(2)
    errors = []
    for i in range(1, 151):
        t = i * 0.1
        f.update(walker(t)[:2] + rng.normal(0, 0.05, 2), stamp=t)
        errors.append(np.linalg.norm(f.predict(t) - walker(t)[:2]))
    np.testing.assert_allclose(f.velocity, [0.5, -0.3], atol=0.1)
    # filtered position error is below the raw measurement error (about 0.063 m for 2D std 0.05)
    assert np.mean(errors[50:]) < 0.05


def test_expires_exactly_after_t_exp_and_restarts_on_the_next_update():
    f = TargetFilter(t_exp=3.0)
    assert f.predict(0.0) is None and not f.is_valid(0.0) and f.velocity is None
    f.update(walker(10.0), stamp=10.0)
    f.update(walker(10.5), stamp=10.5)
    assert f.is_valid(13.5) and f.predict(13.5) is not None
    assert not f.is_valid(13.5001) and f.predict(13.5001) is None
    f.update([5.0, 5.0, 1.0], stamp=20.0)          # a new track, not a jump of the old one
    np.testing.assert_array_equal(f.predict(20.0), [5.0, 5.0, 1.0])
    np.testing.assert_array_equal(f.velocity, [0.0, 0.0, 0.0])


def test_out_of_order_stamp_is_ignored_with_a_warning(caplog):
    f = TargetFilter()
    f.update(walker(5.0), stamp=5.0)
    f.update(walker(5.1), stamp=5.1)
    before, velocity = f.predict(5.1), f.velocity
    with caplog.at_level(logging.WARNING, logger="followme.core.target.filter"):
        f.update([9.0, 9.0, 9.0], stamp=5.05)
    assert "older" in caplog.text
    assert f.last_update == 5.1
    np.testing.assert_array_equal(f.predict(5.1), before)
    np.testing.assert_array_equal(f.velocity, velocity)


def test_one_future_stamp_does_not_freeze_the_filter(caplog):
    """Issue 18 #3: one measurement stamped an hour ahead made every later one "older than the last
    update", and the frozen position stayed valid for an hour."""
    f = TargetFilter(t_exp=3.0)
    f.update(walker(10.0), stamp=10.0)
    f.update([50.0, 50.0, 1.0], stamp=10.0 + 3600.0)          # a future-stamped frame
    with caplog.at_level(logging.WARNING, logger="followme.core.target.filter"):
        f.update(walker(10.2), stamp=10.2)                      # the real timeline goes on
    assert "stamps went back" in caplog.text
    assert f.last_update == 10.2
    np.testing.assert_allclose(f.predict(10.2), walker(10.2))
    # the future-timeline position is not valid on the real timeline either
    assert f.predict(10.2 + 3600.0) is None


def test_a_stamp_far_before_the_last_update_is_not_valid():
    f = TargetFilter(t_exp=3.0)
    f.update(walker(100.0), stamp=100.0)
    # late, within t_exp: last position
    np.testing.assert_array_equal(f.predict(98.0), f.predict(100.0))
    assert f.is_valid(97.0) and not f.is_valid(96.9)
    assert f.predict(96.9) is None                                     # stale-stamped: no position
    with pytest.raises(ValueError, match="stamp"):
        f.predict(float("nan"))


def test_reset_forgets_the_target():
    f = TargetFilter()
    f.update(walker(1.0), stamp=1.0)
    f.reset()
    assert f.last_update is None and f.velocity is None and f.predict(1.0) is None
    f.update([0.0, 0.0, 0.0], stamp=0.5)            # after reset an older stamp is a fresh start
    np.testing.assert_array_equal(f.predict(0.5), [0.0, 0.0, 0.0])


@pytest.mark.parametrize("kwargs, name", [
    (dict(t_exp=0), "t_exp"), (dict(process_noise=-1), "process_noise"),
    (dict(measurement_noise=0), "measurement_noise"), (dict(dims=4), "dims"),
])
def test_bad_parameters_raise_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        TargetFilter(**kwargs)


def test_bad_measurement_raises():
    f = TargetFilter(dims=2)
    with pytest.raises(ValueError, match="position"):
        f.update([1.0, 2.0, 3.0], stamp=0.0)
    with pytest.raises(ValueError, match="position"):
        f.update([1.0, np.nan], stamp=0.0)
    with pytest.raises(ValueError, match="stamp"):
        f.update([1.0, 2.0], stamp=float("nan"))


def test_goal_is_the_xy_projection_with_heading_toward_the_target():
    assert goal_from_position([3.0, 4.0, 1.2]) == pytest.approx((3.0, 4.0, math.atan2(4.0, 3.0)))
    assert goal_from_position([3.0, 4.0, 1.2], robot_xy=(3.0, 0.0)) == pytest.approx(
        (3.0, 4.0, math.pi / 2))
    assert goal_from_position([3.0, 4.0], robot_xy=(4.0, 5.0))[2] == pytest.approx(-3 * math.pi / 4)
    with pytest.raises(ValueError, match="position_map"):
        goal_from_position([1.0])
    with pytest.raises(ValueError, match="robot_xy"):
        goal_from_position([1.0, 2.0], robot_xy=(0.0, 0.0, 0.0))
