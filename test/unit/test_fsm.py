"""followme.core.follower.fsm: every edge of the transition table, driven with a fake clock."""
import logging
import math

import pytest

from followme.core.follower import fsm, interface
from followme.core.follower.interface import CancelGoal, Observation, Rotate, SendGoal, Stop
from followme.core.follower.machine import StateMachine

CONFIG = interface.FollowerConfig(d_safe=1.26, follow_distance=1.5, goal_min_displacement=0.3,
                            goal_min_period=2.0, search_step_angle=math.pi / 2,
                            search_step_period=1.0)
ROBOT = (0.0, 0.0, 0.0)
FAR = (4.0, 0.0)            # 4 m ahead: stand-off goal at (2.5, 0)
NEAR = (1.0, 0.0)           # inside the 1.26 m circle


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def tick(self, dt=0.1):
        self.now += dt
        return self.now


def seen(target=FAR, gesture=None, robot=ROBOT):
    return Observation(target=target, target_valid=True, robot_pose=robot, gesture=gesture)


def unseen(gesture=None, robot=ROBOT, last=FAR):
    return Observation(target=last, target_valid=False, robot_pose=robot, gesture=gesture)


@pytest.fixture
def clock():
    return FakeClock()


@pytest.fixture
def machine():
    return fsm.FollowerStateMachine(CONFIG)


def following(machine, clock):
    """A machine brought to Follow with a far target (one goal sent)."""
    actions = machine.step(seen(gesture="follow"), clock.tick())
    assert machine.current == "Follow"
    assert actions == [SendGoal(2.5, 0.0, 0.0)]
    return machine


def test_starts_steady_and_ignores_target_and_wait_there(machine, clock):
    assert machine.current == "Steady"
    assert machine.step(seen(), clock.tick()) == []
    assert machine.step(seen(gesture="wait"), clock.tick()) == []
    assert machine.current == "Steady"


def test_steady_to_follow_on_follow_gesture_sends_standoff_goal(machine, clock, caplog):
    with caplog.at_level(logging.INFO, logger="followme.core.follower.fsm"):
        following(machine, clock)
    assert "Steady -> Follow on follow: follow gesture" in caplog.text


def test_follow_throttles_goals(machine, clock):
    following(machine, clock)
    assert machine.step(seen((4.1, 0.0)), clock.tick()) == []         # moved 0.1 m
    actions = machine.step(seen((4.0, 1.0)), clock.tick())            # moved 1 m
    assert len(actions) == 1 and isinstance(actions[0], SendGoal)
    clock.tick(1.0)
    assert machine.step(seen((4.0, 1.0)), clock.tick()) == []
    clock.tick(1.0)                                                    # 2 s since the last goal
    assert len(machine.step(seen((4.0, 1.0)), clock.tick())) == 1


def test_follow_with_a_map_moves_a_standoff_point_in_an_obstacle_to_a_free_one_that_sees_the_target(
        machine, clock):
    # lost_found's room: the cabinet x 3.6..4.8, y 1.1..1.9
    from test_search_planner import cabinet_room

    grid = cabinet_room()
    machine.set_map(grid)
    # the target seen past the cabinet's bottom corner
    robot, target = (5.0, 0.8, 3.0), (2.0, 1.4)
    actions = machine.step(seen(target, gesture="follow", robot=robot), clock.tick())
    assert machine.current == "Follow" and len(actions) == 1 and isinstance(actions[0], SendGoal)
    goal = (actions[0].x, actions[0].y)
    assert grid.clearance(goal) >= CONFIG.search_clearance and grid.line_of_sight(goal, target)
    assert math.dist(goal, target) > CONFIG.d_safe
    # a free stand-off point is sent as it is
    machine.set_map(None)
    plain = fsm.FollowerStateMachine(CONFIG)
    plain.set_map(grid)
    assert plain.step(seen(gesture="follow"), clock.tick()) == [SendGoal(2.5, 0.0, 0.0)]


def test_follow_stops_inside_the_safety_circle_and_stays_in_follow(machine, clock):
    following(machine, clock)
    assert machine.step(seen(NEAR), clock.tick()) == [CancelGoal(), Stop()]
    assert machine.current == "Follow"
    assert machine.step(seen(NEAR), clock.tick()) == []              # once, not every step
    # leaving the circle re-sends a goal at once, whatever the throttle says
    assert machine.step(seen(FAR), clock.tick()) == [SendGoal(2.5, 0.0, 0.0)]


def test_follow_to_wait_on_wait_gesture_and_back(machine, clock, caplog):
    following(machine, clock)
    with caplog.at_level(logging.INFO, logger="followme.core.follower.fsm"):
        assert machine.step(seen(gesture="wait"), clock.tick()) == [CancelGoal(), Stop()]
        assert machine.current == "Wait"
        assert machine.step(seen(), clock.tick()) == []
        assert machine.step(unseen(), clock.tick(10.0)) == []          # waits however long
        assert machine.current == "Wait"
        assert machine.step(seen(gesture="follow"), clock.tick()) == [SendGoal(2.5, 0.0, 0.0)]
    assert machine.current == "Follow"
    assert "Follow -> Wait on wait: wait gesture" in caplog.text
    assert "Wait -> Follow on follow: follow gesture" in caplog.text


def test_follow_to_search_on_expiry_cancels_and_rotates_toward_last_side(machine, clock):
    following(machine, clock)
    machine.step(seen((3.0, 3.0)), clock.tick())                      # last seen on the left
    actions = machine.step(unseen(last=(3.0, 3.0)), clock.tick())
    assert machine.current == "Search"
    # first it faces the last seen bearing (45 deg), then sweeps on in search_step_angle steps
    assert actions == [CancelGoal(), Stop(), Rotate(math.pi / 4, math.pi / 4)]


def test_search_rotates_right_when_last_seen_on_the_right(machine, clock):
    following(machine, clock)
    machine.step(seen((3.0, -1.0)), clock.tick())
    actions = machine.step(unseen(), clock.tick())
    bearing = math.atan2(-1.0, 3.0)
    assert actions[-1] == Rotate(pytest.approx(bearing), pytest.approx(bearing))


def test_search_to_steady_after_one_full_turn_at_most(machine, clock, caplog):
    following(machine, clock)
    rotations = [a for a in machine.step(unseen(), clock.tick()) if isinstance(a, Rotate)]
    with caplog.at_level(logging.INFO, logger="followme.core.follower.fsm"):
        for _ in range(100):                                           # 10 s at 10 Hz
            actions = machine.step(unseen(), clock.tick())
            rotations += [a for a in actions if isinstance(a, Rotate)]
            if machine.current != "Search":
                break
    assert machine.current == "Steady"
    assert actions == [CancelGoal(), Stop()]
    assert sum(r.angle for r in rotations) == pytest.approx(2 * math.pi)
    assert [r.yaw for r in rotations] == pytest.approx([math.pi / 2, -math.pi, -math.pi / 2, 0.0])
    assert "Search -> Steady on give_up" in caplog.text


def test_search_steps_wait_for_the_step_period(machine, clock):
    following(machine, clock)
    machine.step(unseen(), clock.tick())
    assert machine.step(unseen(), clock.tick(0.5)) == []
    assert machine.step(unseen(), clock.tick(0.5)) == [Rotate(math.pi / 2, -math.pi)]


def test_search_to_follow_on_alpha(machine, clock, caplog):
    following(machine, clock)
    machine.step(unseen(), clock.tick())
    with caplog.at_level(logging.INFO, logger="followme.core.follower.fsm"):
        actions = machine.step(seen(), clock.tick())
    assert machine.current == "Follow"
    assert actions == [CancelGoal(), Stop(), SendGoal(2.5, 0.0, 0.0)]
    assert "Search -> Follow on found: target re-identified" in caplog.text


def test_search_to_wait_on_wait_gesture_and_follow_gesture_changes_nothing(machine, clock):
    following(machine, clock)
    machine.step(unseen(), clock.tick())
    assert machine.step(unseen(gesture="follow"), clock.tick()) == []
    assert machine.current == "Search"
    assert machine.step(unseen(gesture="wait"), clock.tick()) == [CancelGoal(), Stop()]
    assert machine.current == "Wait"


def test_follow_gesture_in_follow_changes_nothing(machine, clock):
    following(machine, clock)
    assert machine.step(seen(gesture="follow"), clock.tick()) == []
    assert machine.current == "Follow"


def test_follow_without_robot_pose_sends_nothing(machine, clock):
    assert machine.step(seen(gesture="follow", robot=None), clock.tick()) == []
    assert machine.current == "Follow"
    assert machine.step(seen(), clock.tick()) == [SendGoal(2.5, 0.0, 0.0)]


def test_follow_gesture_without_target_goes_on_to_search(machine, clock):
    assert machine.step(unseen(gesture="follow", last=None), clock.tick()) == []
    actions = machine.step(unseen(last=None), clock.tick())
    assert machine.current == "Search"
    assert actions[-1] == Rotate(math.pi / 2, math.pi / 2)          # bearing unknown: left


def test_every_declared_outcome_has_a_transition():
    machine = fsm.FollowerStateMachine(CONFIG)
    edges = {(name, outcome)
             for name, state in machine.states.items() for outcome in state.outcomes}
    assert edges == set(fsm.TRANSITIONS)


def test_container_rejects_a_dangling_outcome():
    with pytest.raises(ValueError, match="outcome 'follow' of state 'Steady'"):
        StateMachine({"Steady": fsm.Stopped()}, {}, "Steady", interface.UserData(CONFIG))
    with pytest.raises(ValueError, match="initial"):
        StateMachine({"Steady": fsm.Stopped()}, {}, "Nowhere", interface.UserData(CONFIG))


def test_bad_config_and_observation_are_rejected_by_name():
    with pytest.raises(ValueError, match="follow_distance"):
        interface.FollowerConfig(d_safe=1.26, follow_distance=1.0)
    with pytest.raises(ValueError, match="search_step_period"):
        interface.FollowerConfig(d_safe=1.26, follow_distance=1.5, search_step_period=0)
    with pytest.raises(ValueError, match="gesture"):
        Observation(gesture="dance")
    with pytest.raises(ValueError, match="robot_pose"):
        Observation(robot_pose=(1.0, 2.0))
    with pytest.raises(ValueError, match="config"):
        fsm.FollowerStateMachine({"d_safe": 1.26})
