"""followme.sim.conditions and a scenario's conditional gestures: resolution, order, validation."""
import copy

import pytest

from followme.sim.conditions import (
    FOLLOWER_STATES,
    GestureTimeline,
    check_condition,
    event_condition,
    state_condition,
)
from followme.sim.scenario import GestureEvent, parse_scenario
from followme.sim.world import World

BASE = {"map": {"size": [6.0, 4.0], "origin": [-1.0, -2.0]}, "robot": {"pose": [0.0, 0.0, 0.0]},
        "people": [{"name": "target", "target": True, "path": [[2.0, 0.0]],
                    "clothing": {"shirt": {"color": [200, 30, 30]},
                                 "pants": {"color": [30, 30, 90]}}}]}


def scenario(gestures):
    data = copy.deepcopy(BASE)
    data["people"][0]["gestures"] = gestures
    return parse_scenario(data)


def shown(timeline, times):
    return [timeline.gesture_at(t) for t in times]


def test_follower_states_are_the_state_machines():
    from followme.core.follower import fsm
    states = {s for (state, _outcome), target in fsm.TRANSITIONS.items() for s in (state, target)}
    assert set(FOLLOWER_STATES) == states


def test_condition_names():
    assert event_condition("calibrated lambda=1.2 samples=60") == "calibrated"
    assert event_condition("calibration_failed: no person") == "calibration_failed"
    assert state_condition("Follow") == "state:Follow" == check_condition("state:Follow")
    with pytest.raises(ValueError, match="must be one of"):
        check_condition("state:Dancing")


def test_a_timed_gesture_needs_no_condition():
    timeline = GestureTimeline([GestureEvent(2.0, "follow", 1.5)])
    assert shown(timeline, (1.9, 2.0, 3.4, 3.5)) == [None, "follow", "follow", None]


def test_after_a_condition_with_a_delay_and_an_earliest_time():
    timeline = GestureTimeline([GestureEvent(7.0, "follow", 2.0, after="calibrated", delay=1.0)])
    assert timeline.gesture_at(8.0) is None and timeline.unresolved() == [(0, "calibrated")]
    timeline.notify("calibrated", 5.0)                   # early calibration: not before t = 7
    assert shown(timeline, (6.9, 7.0, 8.9, 9.0)) == [None, "follow", "follow", None]
    late = GestureTimeline([GestureEvent(7.0, "follow", 2.0, after="calibrated", delay=1.0)])
    late.notify("calibrated", 9.6)                       # a slow calibration: the gesture waits
    assert shown(late, (10.5, 10.6, 12.5, 12.6)) == [None, "follow", "follow", None]
    assert late.schedule() == [(10.6, 12.6, "follow")] and late.unresolved() == []


def test_a_condition_counts_from_the_previous_gesture_and_gestures_never_overlap():
    timeline = GestureTimeline([GestureEvent(0.0, "follow", 2.0, after="calibrated"),
                                GestureEvent(0.0, "wait", 1.0, after="state:Follow", delay=0.2),
                                GestureEvent(3.0, "follow", 1.0)])
    timeline.notify("state:Follow", 1.0)   # before the first gesture: not the one meant
    timeline.notify("calibrated", 4.0)
    assert timeline.schedule() == [(4.0, 6.0, "follow")]
    assert timeline.unresolved() == [(1, "state:Follow"), (2, "t=3")]
    timeline.notify("state:Follow", 4.5)                 # caused by the follow gesture
    assert timeline.schedule() == [(4.0, 6.0, "follow"), (6.0, 7.0, "wait"), (7.0, 8.0, "follow")]


def test_world_notify_reaches_the_walkers():
    world = World(scenario([{"after": "calibrated", "delay": 0.5, "gesture": "follow",
                             "duration": 1.0}]))
    for _ in range(10):
        world.step(0.1, 0.0, 0.0)
    world.notify("calibrated")
    assert world.t == pytest.approx(1.0)
    shown_at = [world.t for _ in range(20) if world.step(0.1, 0.0, 0.0)[0].gesture == "follow"]
    assert (shown_at[0] == pytest.approx(1.5, abs=0.11)
            and shown_at[-1] == pytest.approx(2.5, abs=0.11))


@pytest.mark.parametrize("gestures, where", [
    ([{"gesture": "follow"}], r"gestures\[0\]: needs a time t, a condition after, or both"),
    ([{"t": 1.0, "gesture": "follow", "delay": 1.0}], r"gestures\[0\]\.delay: only with after"),
    ([{"after": "calbirated", "gesture": "follow"}], r"gestures\[0\]\.after: must be one of"),
    ([{"after": "calibrated", "delay": -1.0, "gesture": "follow"}],
     r"gestures\[0\]\.delay: must be >= 0"),
    ([{"t": 2.0, "gesture": "follow", "duration": 2.0}, {"t": 3.0, "gesture": "wait"}],
     r"gestures\[1\]\.t: 3 s starts before the previous gesture ends \(4 s\)"),
])
def test_bad_gestures_name_the_field(gestures, where):
    with pytest.raises(ValueError, match=where):
        scenario(gestures)
