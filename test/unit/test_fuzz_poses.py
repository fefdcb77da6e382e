"""Fuzzing poses and stamps: target filter, goal, follower geometry and state machine, time sanity.

Property: a valid result (finite numbers wherever a position, goal or stamp comes out) or a
ValueError-family error; never another exception, never a NaN goal (a target at 1.7e308 m gave
the stand-off goal (nan, nan) before issue 18).
"""
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from followme.core.follower import fsm, interface, navigation
from followme.core.target.filter import TargetFilter, goal_from_position
from followme.core.time_sanity import StampError, StampGuard, check_stamp


def fuzz(examples):
    return settings(max_examples=examples, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])


ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
#: coordinates as they come: anything, mostly plausible
COORDINATE = st.one_of(st.floats(-50, 50), ANY_FLOAT,
                       st.sampled_from([1.7e308, -1.7e308, 1e-320, 0.0]))
#: stamps as they come: a plausible clock with offsets (skew, restarts), and anything
STAMP = st.one_of(st.floats(1e9, 1e9 + 100), st.floats(0, 200), ANY_FLOAT)


def finite(values):
    return all(math.isfinite(float(v)) for v in values)


@fuzz(200)
@given(measurements=st.lists(st.tuples(st.lists(COORDINATE, min_size=2, max_size=4), STAMP),
                             min_size=1, max_size=10),
       queries=st.lists(STAMP, max_size=5))
def test_target_filter(measurements, queries):
    f = TargetFilter(dims=3)
    for position, stamp in measurements + [(m[0], q) for m, q in zip(measurements, queries)]:
        try:
            f.update(position, stamp)
        except ValueError:
            pass
    for stamp in queries:
        try:
            predicted = f.predict(stamp)
        except ValueError:
            continue
        if predicted is not None:
            assert predicted.shape == (3,)
            # only an overflowing velocity can make a prediction non-finite; it then is not valid
            assert finite(predicted) or not np.all(np.isfinite(f.velocity))


@fuzz(300)
@given(position=st.lists(COORDINATE, max_size=4),
       robot=st.one_of(st.none(), st.lists(COORDINATE, max_size=3)))
def test_goal_from_position(position, robot):
    try:
        goal = goal_from_position(position, robot_xy=robot)
    except ValueError:
        return
    assert len(goal) == 3 and finite(goal[2:]) and finite(goal[:2])


@fuzz(400)
@given(robot=st.tuples(COORDINATE, COORDINATE, COORDINATE),
       target=st.tuples(COORDINATE, COORDINATE),
       distance=st.one_of(st.floats(0.1, 10), ANY_FLOAT))
def test_navigation_geometry(robot, target, distance):
    for function, args in ((navigation.standoff_goal, (robot, target, distance)),
                           (navigation.relative_bearing, (robot, target)),
                           (navigation.inside_safety_circle, (robot, target, distance))):
        try:
            out = function(*args)
        except ValueError:
            continue
        if isinstance(out, tuple):
            assert finite(out), f"{function.__name__}{args} -> {out}"
        elif isinstance(out, float):
            assert math.isfinite(out)


GESTURE = st.one_of(st.none(), st.sampled_from(interface.GESTURES))


@fuzz(80)
@given(steps=st.lists(
    st.tuples(st.one_of(st.none(), st.tuples(COORDINATE, COORDINATE)), st.booleans(),
              st.one_of(st.none(), st.tuples(COORDINATE, COORDINATE, COORDINATE)), GESTURE,
              st.floats(0, 5)),
    min_size=1, max_size=25))
def test_state_machine_never_sends_a_non_finite_goal(steps):
    config = interface.FollowerConfig(d_safe=1.26, follow_distance=1.5)
    machine = fsm.FollowerStateMachine(config)
    now = 100.0
    for target, valid, robot, gesture, dt in steps:
        now += dt
        try:
            observation = interface.Observation(target=target, target_valid=valid, robot_pose=robot,
                                                gesture=gesture)
            actions = machine.step(observation, now)
        except ValueError:
            continue
        assert machine.current in ("Steady", "Follow", "Search", "Wait")
        for action in actions:
            if isinstance(action, interface.SendGoal):
                assert finite((action.x, action.y, action.yaw)), action
            elif isinstance(action, interface.Rotate):
                assert (math.isfinite(action.angle)
                        and (action.yaw is None or math.isfinite(action.yaw)))


@fuzz(400)
@given(stamp=st.one_of(STAMP, st.integers(-5, 10), st.none(), st.text(max_size=3), st.booleans()),
       now=st.floats(0, 2e9), tolerance=st.floats(0, 10),
       max_age=st.one_of(st.none(), st.floats(0.01, 100)))
def test_check_stamp(stamp, now, tolerance, max_age):
    try:
        accepted = check_stamp(stamp, now, tolerance, max_age)
    except StampError:
        return
    assert isinstance(accepted, float) and math.isfinite(accepted) and accepted > 0
    assert accepted - now <= tolerance and (max_age is None or now - accepted <= max_age)


@fuzz(150)
@given(stream=st.lists(st.tuples(STAMP, st.floats(0, 2e9)), min_size=1, max_size=30))
def test_stamp_guard_accepts_only_in_order_fresh_stamps_of_the_current_timeline(stream):
    guard = StampGuard(future_tolerance=0.5, max_age=2.0)
    last = None
    previous_now = None
    for stamp, now in stream:
        jumped = previous_now is not None and now < previous_now
        previous_now = now
        if jumped:
            last = None
        try:
            jump = guard.check(stamp, now)
        except StampError:
            continue
        assert (jump is not None) == jumped
        assert stamp - now <= 0.5 and now - stamp <= 2.0
        assert last is None or stamp >= last
        last = stamp
