"""followme.core.follower.navigation: d_safe (Eq. 2), stand-off goal, goal throttle, search plan."""
import math

import numpy as np
import pytest

from followme.core.follower import navigation


def test_safety_distance_is_paper_eq_2():
    assert navigation.safety_distance(0.3, 3.0) == pytest.approx(1.26)
    assert navigation.safety_distance(0.5, 2.0) == pytest.approx(1.4)
    assert navigation.safety_distance(0.3, 3.0, factor=1.0) == pytest.approx(0.9)


@pytest.mark.parametrize("kwargs, name", [
    ({"v_max": 0.0, "t_exp": 3.0}, "v_max"),
    ({"v_max": 0.3, "t_exp": -1.0}, "t_exp"),
    ({"v_max": 0.3, "t_exp": float("nan")}, "t_exp"),
    ({"v_max": 0.3, "t_exp": 3.0, "factor": 0}, "factor"),
])
def test_safety_distance_rejects_bad_args_by_name(kwargs, name):
    with pytest.raises(ValueError, match=name):
        navigation.safety_distance(**kwargs)


def test_standoff_goal_is_before_the_target_on_the_line_and_faces_it():
    robot = (1.0, 1.0, 0.3)
    x, y, yaw = navigation.standoff_goal(robot, (5.0, 4.0), 1.5)
    # robot -> target is (4, 3), length 5: the goal is 1.5 m short of the target
    assert (x, y) == pytest.approx((3.8, 3.1))
    assert math.hypot(5.0 - x, 4.0 - y) == pytest.approx(1.5)
    assert yaw == pytest.approx(math.atan2(3.0, 4.0))


def test_standoff_goal_never_sends_the_robot_backwards():
    x, y, yaw = navigation.standoff_goal((0.0, 0.0, 0.0), (0.0, -1.0), 1.5)
    assert (x, y) == (0.0, 0.0)
    assert yaw == pytest.approx(-math.pi / 2)


def test_standoff_goal_rejects_bad_args():
    with pytest.raises(ValueError, match="follow_distance"):
        navigation.standoff_goal((0, 0, 0), (3, 0), 0.0)
    with pytest.raises(ValueError, match="robot_pose"):
        navigation.standoff_goal((0, 0), (3, 0), 1.0)
    with pytest.raises(ValueError, match="coincides"):
        navigation.standoff_goal((2, 2, 0), (2, 2), 1.0)


def test_inside_safety_circle():
    assert navigation.inside_safety_circle((0, 0, 0), (1.0, 0.5), 1.26)
    assert not navigation.inside_safety_circle((0, 0, 0), (1.0, 1.0), 1.26)
    with pytest.raises(ValueError, match="d_safe"):
        navigation.inside_safety_circle((0, 0, 0), (1, 1), -1.0)


def test_relative_bearing_is_wrapped():
    assert navigation.relative_bearing((0, 0, 0), (1, 1)) == pytest.approx(math.pi / 4)
    assert navigation.relative_bearing((0, 0, math.pi / 2), (1, 0)) == pytest.approx(-math.pi / 2)
    assert navigation.relative_bearing((0, 0, 3.0), (-1, -0.5)) == pytest.approx(
        math.atan2(-0.5, -1) + 2 * math.pi - 3.0)
    assert navigation.relative_bearing((0, 0, -3.0), (-1, 0.5)) == pytest.approx(
        math.atan2(0.5, -1) + 3.0 - 2 * math.pi)


def test_goal_throttle_resends_on_displacement_or_period_only():
    throttle = navigation.GoalThrottle(min_displacement=0.3, min_period=2.0)
    assert throttle.due((1.0, 1.0), now=0.0)
    throttle.sent((1.0, 1.0), now=0.0)
    assert not throttle.due((1.2, 1.0), now=0.5)      # moved 0.2 m, 0.5 s later
    assert throttle.due((1.4, 1.0), now=0.5)          # moved 0.4 m
    assert not throttle.due((1.0, 1.0), now=1.99)
    assert throttle.due((1.0, 1.0), now=2.0)          # period passed
    throttle.sent((1.0, 1.0), now=2.0)
    throttle.reset()
    assert throttle.due((1.0, 1.0), now=2.1)


def test_goal_throttle_rejects_bad_args():
    with pytest.raises(ValueError, match="min_displacement"):
        navigation.GoalThrottle(0.0, 1.0)
    with pytest.raises(ValueError, match="min_period"):
        navigation.GoalThrottle(0.3, -2.0)


def test_search_plan_turns_toward_the_last_bearing_and_caps_at_one_turn():
    # first face the last bearing, then 45 deg steps the same way, one full turn in all
    left = navigation.search_rotation_plan(0.4, math.pi / 4)
    assert left == pytest.approx([0.4] + [math.pi / 4] * 7 + [math.pi / 4 - 0.4])
    assert sum(left) == pytest.approx(2 * math.pi)
    right = navigation.search_rotation_plan(-0.1, math.radians(50))
    assert all(step < 0 for step in right)
    assert sum(right) == pytest.approx(-2 * math.pi)          # 0.1 rad + 7 x 50 deg + the rest
    assert len(right) == 9 and right[0] == pytest.approx(-0.1)
    assert right[-1] == pytest.approx(-(math.radians(10) - 0.1))
    ahead = navigation.search_rotation_plan(0.0, math.pi / 4)  # straight ahead: no facing step
    assert ahead == pytest.approx([math.pi / 4] * 8)
    behind = navigation.search_rotation_plan(-3.0, math.pi / 2)
    assert behind[0] == pytest.approx(-3.0) and sum(behind) == pytest.approx(-2 * math.pi)
    assert navigation.search_rotation_plan(None, math.pi) == pytest.approx([math.pi, math.pi])
    rounded = navigation.search_rotation_plan(0.0, 1.5707963)     # pi/2 as written in a yaml
    assert len(rounded) == 4 and sum(rounded) <= 2 * math.pi


def test_search_plan_rejects_bad_args():
    with pytest.raises(ValueError, match="total"):
        navigation.search_rotation_plan(0.0, 0.5, total=7.0)
    with pytest.raises(ValueError, match="step_angle"):
        navigation.search_rotation_plan(0.0, 0.0)
    with pytest.raises(ValueError, match="step_angle"):
        navigation.search_rotation_plan(0.0, 1.0, total=0.5)
    with pytest.raises(ValueError, match="bearing"):
        navigation.search_rotation_plan(float("inf"), 0.5)


@pytest.mark.parametrize("point", [(1.0, float("nan")), (1.0,), ("1", "2"), None, (True, False)])
def test_points_must_be_finite_numbers_of_the_right_size(point):
    with pytest.raises(ValueError, match="target"):
        navigation.GoalThrottle(0.3, 2.0).due(point, now=0.0)
    with pytest.raises(ValueError, match="target"):
        navigation.inside_safety_circle((0, 0, 0), point, 1.0)


def test_numpy_inputs_give_plain_float_goals():
    goal = navigation.standoff_goal(np.array([0.0, 0.0, 0.0]), np.array([4.0, 0.0]),
                                    np.float32(1.0))
    assert goal == pytest.approx((3.0, 0.0, 0.0))
    assert all(type(v) is float for v in goal)
