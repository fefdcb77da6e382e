"""Sightings (followme.core.follower.sightings) and how the state machine uses them, edge by edge.

perception's target_pose goes on up to t_exp after the last re-identification (the filter's
extrapolation); only the poses of frames whose target_status says ``seen`` are sightings, and only
they feed the follower's last seen spot and the motion prediction. The map is the L corridor of
test_search_prediction (the moving search's LastSeen goal is the last seen spot, facing on).
"""
import dataclasses
import math

import pytest
from test_search_prediction import l_corridor

from followme.core.follower import fsm, interface
from followme.core.follower.interface import Observation, SendGoal
from followme.core.follower.sightings import SightingMatcher

CONFIG = interface.FollowerConfig(d_safe=1.0, follow_distance=1.5, search_step_angle=math.pi / 2,
                                  search_step_period=1.0, search_goal_timeout=10.0,
                                  search_max_time=30.0, search_look_time=1.0,
                                  search_goal_tolerance=0.3)
ROBOT = (1.0, 0.8, 0.0)


# -- the matcher ---------------------------------------------------------------------------------
def test_a_pose_then_its_seen_flag_is_a_sighting():
    m = SightingMatcher()
    assert m.add_pose(1.0, 2.0, 10.0) is None
    assert m.add_status(True, 10.0) == (1.0, 2.0, 10.0)
    assert m.latest == (1.0, 2.0, 10.0) and m.has_status


def test_a_seen_flag_then_its_pose_is_a_sighting():
    m = SightingMatcher()
    assert m.add_status(True, 10.0) is None
    assert m.add_pose(1.0, 2.0, 10.0) == (1.0, 2.0, 10.0)


def test_a_pose_of_a_frame_not_seen_is_no_sighting_either_way_round():
    m = SightingMatcher()
    m.add_pose(1.0, 2.0, 10.0)
    assert m.add_status(False, 10.0) is None
    assert m.add_status(False, 11.0) is None
    assert m.add_pose(3.0, 2.0, 11.0) is None
    assert m.latest is None and m.has_status


def test_a_pose_far_from_any_seen_status_is_no_sighting():
    m = SightingMatcher()
    m.add_status(True, 10.0)
    m.add_pose(1.0, 2.0, 10.5)
    assert m.add_status(True, 10.7) is None and m.latest is None


def test_a_pose_without_a_status_of_its_stamp_is_judged_by_seen_statuses_within_the_tolerance():
    # laser_node's fused_target_pose: the laser track, stamped with the scan, between camera frames
    m = SightingMatcher(tolerance=0.1)
    m.add_status(True, 10.0)
    assert m.add_pose(1.0, 2.0, 10.04) is None   # not judged before the statuses pass 10.14
    assert m.add_status(False, 10.1) is None
    assert m.add_pose(1.2, 2.0, 10.14) is None
    # 10.04 settled; 10.14 is 0.14 s from the seen frame
    assert m.add_status(False, 10.2) == (1.0, 2.0, 10.04)
    assert m.add_status(False, 10.3) is None
    assert m.latest == (1.0, 2.0, 10.04)


def test_a_pose_with_a_status_of_its_own_stamp_goes_by_that_status_only():
    # perception's extrapolation one frame after the last sighting: its own status says not seen
    m = SightingMatcher(tolerance=0.1)
    m.add_pose(1.0, 2.0, 10.0)
    m.add_status(True, 10.0)
    m.add_pose(1.1, 2.0, 10.067)
    m.add_status(False, 10.067)
    m.add_status(False, 10.5)
    assert m.latest == (1.0, 2.0, 10.0)


def test_a_sighting_never_goes_back_in_time():
    m = SightingMatcher()
    m.add_pose(1.0, 2.0, 11.0)
    m.add_pose(0.0, 0.0, 10.0)
    m.add_status(True, 11.0)
    assert m.add_status(True, 10.0) is None       # older than the latest sighting
    assert m.latest == (1.0, 2.0, 11.0)


def test_unmatched_stamps_are_kept_only_up_to_pending():
    m = SightingMatcher(pending=2)
    for stamp in (1.0, 2.0, 3.0):
        m.add_pose(float(stamp), 0.0, stamp)
    assert m.add_status(True, 1.0) is None        # dropped, oldest first
    assert m.add_status(True, 3.0) == (3.0, 0.0, 3.0)


def test_reset_forgets_everything_and_that_status_arrived():
    m = SightingMatcher()
    m.add_pose(1.0, 2.0, 10.0)
    m.add_status(True, 10.0)
    m.reset()
    assert m.latest is None and not m.has_status
    assert m.add_status(True, 10.0) is None       # the pose was forgotten too


@pytest.mark.parametrize("call", [lambda m: m.add_pose(math.nan, 0.0, 1.0),
                                  lambda m: m.add_pose(0.0, 0.0, math.inf),
                                  lambda m: m.add_status(True, math.nan),
                                  lambda m: SightingMatcher(pending=0)])
def test_bad_numbers_are_refused(call):
    with pytest.raises(ValueError):
        call(SightingMatcher())


def test_observation_checks_the_sighting():
    with pytest.raises(ValueError, match="sighting"):
        Observation(sightings=True, sighting=(1.0, math.nan, 2.0))
    with pytest.raises(ValueError, match="sightings"):
        Observation(sightings=1)


# -- the machine ---------------------------------------------------------------------------------
def walk_and_lose(machine, seen_until, sightings=True):
    """Follow the target walking (2, 0.8) -> (4, 0.8) at 1 m/s, target_pose every 0.1 s;
    sighted up to ``seen_until`` (x), after that only perception's extrapolation; then
    lost. The lost step's actions."""
    now, latest = 100.0, None
    for i in range(21):
        now += 0.1
        x = 2.0 + 0.1 * i
        if x <= seen_until + 1e-9:
            latest = (x, 0.8, now)
        machine.step(Observation(target=(x, 0.8), target_valid=True, robot_pose=ROBOT,
                                 target_stamp=now, gesture="follow" if i == 0 else None,
                                 sightings=sightings, sighting=latest), now)
    assert machine.current == "Follow"
    return machine.step(Observation(target=(4.0, 0.8), robot_pose=ROBOT, sightings=sightings,
                                    sighting=latest), now + 2.0)


def machine_with_map():
    machine = fsm.FollowerStateMachine(CONFIG)
    machine.set_map(l_corridor())
    return machine


def test_with_sightings_the_last_seen_spot_is_the_last_sighting_not_the_extrapolation():
    machine = machine_with_map()
    actions = walk_and_lose(machine, seen_until=3.0)
    assert machine.userdata.last_target == pytest.approx((3.0, 0.8))
    assert machine.userdata.last_seen_time == pytest.approx(100.0 + 1.1)
    goal = actions[-1]
    assert machine.substate == "LastSeen" and isinstance(goal, SendGoal)
    assert math.hypot(goal.x - 3.0, goal.y - 0.8) < 0.2


def test_with_sightings_the_prediction_is_fed_only_by_sightings():
    machine = machine_with_map()
    walk_and_lose(machine, seen_until=3.0)
    assert machine.userdata.predictor.predict(101.1).position == pytest.approx((3.0, 0.8), abs=0.05)


def test_without_sightings_every_alpha_position_is_seen():
    machine = machine_with_map()
    actions = walk_and_lose(machine, seen_until=3.0, sightings=False)
    assert machine.userdata.last_target == pytest.approx((4.0, 0.8))
    assert math.hypot(actions[-1].x - 4.0, actions[-1].y - 0.8) < 0.2


def test_with_sightings_but_none_yet_nothing_is_seen_and_the_search_sweeps():
    machine = machine_with_map()
    walk_and_lose(machine, seen_until=-1.0)
    assert (machine.userdata.last_target is None
            and machine.userdata.predictor.predict(103.0) is None)
    assert machine.substate == "Sweep"


def test_a_sighting_is_not_an_alpha_and_never_ends_a_search():
    machine = machine_with_map()
    walk_and_lose(machine, seen_until=3.0)
    machine.step(Observation(target=(3.0, 0.8), robot_pose=ROBOT, sightings=True,
                             sighting=(3.0, 0.8, 104.0)), 104.0)
    assert machine.current == "Search"
    assert machine.userdata.last_target == (3.0, 0.8) and machine.userdata.last_seen_time == 104.0


def test_a_repeated_or_older_sighting_changes_nothing():
    machine = machine_with_map()
    walk_and_lose(machine, seen_until=3.0)
    before = (machine.userdata.last_target, machine.userdata.last_seen_time)
    machine.step(Observation(robot_pose=ROBOT, sightings=True, sighting=(9.0, 9.0, 100.5)), 103.0)
    assert (machine.userdata.last_target, machine.userdata.last_seen_time) == before


# -- perception silent: the search never drives --------------------------------------------------
def test_lost_while_perception_is_silent_the_search_only_turns_in_place(caplog):
    machine = machine_with_map()
    now = 100.0
    for i in range(21):
        now += 0.1
        machine.step(Observation(target=(2.0 + 0.1 * i, 0.8), target_valid=True, robot_pose=ROBOT,
                                 gesture="follow" if i == 0 else None, sightings=True,
                                 sighting=(2.0 + 0.1 * i, 0.8, now)), now)
    with caplog.at_level("INFO", logger="followme.core.follower.fsm"):
        actions = machine.step(Observation(robot_pose=ROBOT, sightings=True,
                                           sighting=(4.0, 0.8, now), perceiving=False), now + 2.0)
    assert machine.substate == "Sweep"
    assert not any(isinstance(a, SendGoal) for a in actions)
    assert "Search/LastSeen -> Glance on skip: perception silent" in caplog.text
    assert "Search/Lookout -> Hidden on skip: perception silent" in caplog.text
    assert "Search/Hidden -> Sweep on skip: perception silent" in caplog.text


def test_perception_going_silent_during_a_search_goal_cancels_it_and_sweeps(caplog):
    machine = machine_with_map()
    walk_and_lose(machine, seen_until=3.0)
    assert machine.substate == "LastSeen"
    with caplog.at_level("INFO", logger="followme.core.follower.fsm"):
        actions = machine.step(Observation(robot_pose=ROBOT, sightings=True,
                                           sighting=(3.0, 0.8, 101.1), perceiving=False), 103.1)
    assert actions[0] == interface.CancelGoal() and machine.substate == "Sweep"
    assert not any(isinstance(a, SendGoal) for a in actions)
    assert "Search/LastSeen -> Glance on skip: perception silent" in caplog.text


def test_observation_checks_perceiving():
    with pytest.raises(ValueError, match="perceiving"):
        Observation(perceiving=None)


def test_the_in_place_sweep_turns_toward_the_last_estimate_not_the_last_sighting():
    # lost_found: the last sighting lies a little right of the robot's heading, perception's
    # extrapolation (the target walking on) to the left: the paper's search turns left, toward it
    machine = fsm.FollowerStateMachine(dataclasses.replace(CONFIG, moving_search=False))
    now, robot = 100.0, (0.0, 0.0, 0.0)
    for i in range(11):
        now += 0.1
        # sighted at (3, -0.3), then extrapolated
        seen = (3.0, -0.5 + 0.1 * i, now) if i <= 2 else None
        machine.step(Observation(target=(3.0, -0.5 + 0.1 * i), target_valid=True, robot_pose=robot,
                                 gesture="follow" if i == 0 else None, sightings=True,
                                 sighting=seen or (3.0, -0.3, 100.3)), now)
    actions = machine.step(Observation(robot_pose=robot, sightings=True,
                                       sighting=(3.0, -0.3, 100.3)), now + 2.0)
    assert (machine.userdata.last_target == (3.0, -0.3)
            and machine.userdata.last_estimate == (3.0, 0.5))
    rotation = [a for a in actions if isinstance(a, interface.Rotate)][0]
    assert rotation.angle > 0
