"""followme.sim.metrics on hand-made tracks: distance, false follow, goals, states, search turns,
recoveries, stopping while the target walks, localisation error."""
import math

import pytest

from followme.sim.metrics import ABORTED, ScenarioRecord


def truth(t, robot, target, other, collisions=0, yaw=0.0, v=0.0, w=0.0):
    return {"t": t, "robot": {"x": robot[0], "y": robot[1], "yaw": yaw, "v": v, "w": w},
            "target_id": 1, "people": [{"id": 1, "x": target[0], "y": target[1]},
                                       {"id": 2, "x": other[0], "y": other[1]}],
            "collisions": collisions}


@pytest.fixture
def record():
    """Target walks along x from 3 m; the robot 2 m behind it; a distractor stands at (5, 2)."""
    r = ScenarioRecord()
    for i in range(11):                                   # t = 0..10 s at 1 Hz
        r.add_truth(truth(float(i), (1.0 + 0.2 * i, 0.0), (3.0 + 0.2 * i, 0.0), (5.0, 2.0), v=0.2))
    return r


def test_distances_and_collisions(record):
    record.truth[-1]["collisions"] = 2
    record.truth[4]["robot"]["x"] = 3.0                   # 0.8 m from the target at t = 4
    m = record.metrics(d_safe=1.26)
    assert m["final_distance_m"] == pytest.approx(2.0)
    assert m["min_distance_m"] == pytest.approx(0.8)
    assert m["collisions"] == 2 and m["duration_s"] == pytest.approx(10.0)


def test_false_follow_counts_estimates_nearer_a_distractor_beyond_the_tolerance(record):
    for k in range(21):                                   # target_pose at 2 Hz, t = 0..10
        t = 0.5 * k
        on_distractor = 4.0 <= t < 6.0                    # 4 samples at (5, 1.9)
        record.add_pose(t, *((5.0, 1.9) if on_distractor else (3.0 + 0.2 * t + 0.3, 0.0)))
    record.add_goal(4.6, 4.0, 1.0)                        # sent while the estimate sat on it
    record.add_goal(7.0, 3.5, 0.0)
    m = record.metrics(d_safe=1.26, tolerance=0.75, max_gap=0.5)
    assert m["false_follow_s"] == pytest.approx(2.0)
    assert m["false_follow_max_s"] == pytest.approx(2.0)
    assert m["false_goals"] == 1


def test_near_the_target_is_never_false_and_gaps_are_capped(record):
    record.add_pose(0.0, 3.5, 0.5)   # nearer (5, 2)? no: within 0.75 m of the target
    record.add_pose(5.0, 5.0, 2.0)   # on the distractor, next sample 4 s later
    record.add_pose(9.0, 4.8, 0.0)
    m = record.metrics(d_safe=1.26, tolerance=0.75, max_gap=0.5)
    assert m["false_follow_s"] == pytest.approx(0.5)


def test_goals_inside_safety_and_aborts(record):
    record.add_goal(2.0, 3.0, 0.0)                        # target at (3.4, 0): 0.4 m, inside d_safe
    record.add_goal(2.0, 1.4, 0.0)                        # 2.0 m: outside
    record.add_result(3.0, ABORTED, "no path")
    record.add_result(4.0, 3, "reached")
    m = record.metrics(d_safe=1.26)
    assert m["goals_inside_safety"] == 1 and m["goals"] == 2 and m["aborted_goals"] == 1


def test_time_in_state_and_perception_rate(record):
    record.add_state(0.0, "Steady")
    record.add_state(2.0, "Follow")
    record.add_state(7.0, "Search")
    record.add_state(8.0, "Follow")
    for k in range(51):
        record.add_status(0.2 * k, True, True, True, 1.0, 1.5)
    m = record.metrics(d_safe=1.26)
    assert m["time_in_state_s"] == {"Steady": 2.0, "Follow": 7.0, "Search": 1.0}
    assert m["perception_hz"] == pytest.approx(5.1)
    assert (record.state_at(7.5) == "Search"
            and record.episodes("Follow", 10.0) == [(2.0, 7.0), (8.0, 10.0)])


def test_search_turns_report_the_last_bearing_and_the_rotation():
    r = ScenarioRecord()
    for i, yaw in enumerate([0.0, 0.0, 0.5, 1.0, 1.5, 1.5]):
        r.add_truth(truth(float(i), (0.0, 0.0), (2.0, 2.0), (9.0, 9.0), yaw=yaw))
    r.add_pose(0.5, 1.0, 1.0)                            # last estimate at 45 deg to the left
    r.add_state(0.0, "Follow")
    r.add_state(1.0, "Search")
    r.add_state(4.0, "Follow")
    ((start, end, bearing, turned),) = r.search_turns()
    assert (start, end) == (1.0, 4.0)
    assert bearing == pytest.approx(math.pi / 4) and turned == pytest.approx(1.5)


def test_timeline_round_trip_and_bad_input(record):
    record.add_pose(1.0, 3.0, 0.0)
    record.add_event(0.5, "calibrated")
    again = ScenarioRecord.from_timeline(record.timeline())
    assert again.metrics(1.26) == record.metrics(1.26)
    with pytest.raises(ValueError, match="no ground truth"):
        ScenarioRecord().metrics(1.26)
    with pytest.raises(ValueError, match="without 'robot'"):
        ScenarioRecord().add_truth({"t": 0.0})


def test_after_a_change_seen_fraction_counts_only_frames_with_the_target_visible(record):
    for i, sample in enumerate(record.truth):
        sample["people"][0]["visible"] = i not in (7, 8)  # out of view at t = 7, 8
    record.add_state(0.0, "Steady")
    record.add_state(2.0, "Follow")
    record.add_state(7.0, "Search")
    record.add_state(8.5, "Follow")
    for k in range(11):                                   # seen until t = 5, lost after
        record.add_status(float(k), k <= 5, True, True, 1.0, 1.5)
    m = record.metrics(d_safe=1.26, after=4.0)
    # from t = 4: samples 4, 5, 6, 9, 10 with the target visible; seen at 4 and 5
    assert m["seen_fraction_after"] == pytest.approx(0.4) and m["after_s"] == 4.0
    assert m["time_in_state_after_s"] == {"Follow": 4.5, "Search": 1.5}
    assert m["time_in_state_s"] == {"Steady": 2.0, "Follow": 6.5, "Search": 1.5}
    assert "seen_fraction_after" not in record.metrics(d_safe=1.26)
    assert record.metrics(d_safe=1.26, after=11.0)["seen_fraction_after"] is None


def test_gesture_intervals_come_from_the_ground_truth():
    r = ScenarioRecord()
    # t = 0..0.9 s; person 1 shows follow at 0.3..0.6
    for i in range(10):
        sample = truth(0.1 * i, (0.0, 0.0), (2.0, 0.0), (4.0, 0.0))
        sample["people"][0]["gesture"] = "follow" if 3 <= i < 7 else None
        sample["people"][1]["gesture"] = "wait" if i >= 8 else None
        r.add_truth(sample)
    assert r.gesture_intervals() == [(pytest.approx(0.3), pytest.approx(0.7), "follow", 1),
                                     (pytest.approx(0.8), pytest.approx(0.9), "wait", 2)]


def walking_target():
    """t = 0..10 s at 10 Hz; the target walks along x at 0.5 m/s from 3 m. The robot stands at the
    origin until 2 s, turns in place (w = 0.3) until 4 s, drives at 0.5 m/s 5 m behind the target
    until 8 s, then stands 1.0 m behind it (within follow_distance 1.5)."""
    r = ScenarioRecord()
    for i in range(101):
        t = i / 10
        target = (3.0 + 0.5 * t, 0.0)
        if t <= 2.0:
            robot, v, w = (0.0, 0.0), 0.0, 0.0
        elif t <= 4.0:
            robot, v, w = (0.0, 0.0), 0.0, 0.3
        elif t <= 8.0:
            robot, v, w = (0.5 * (t - 4.0), 0.0), 0.5, 0.0
        else:
            robot, v, w = (target[0] - 1.0, 0.0), 0.0, 0.0
        r.add_truth(truth(t, robot, target, (9.0, 9.0), v=v, w=w))
    return r


def test_stopped_while_target_moves_counts_standing_with_a_reason_to_move():
    r = walking_target()
    r.add_state(0.0, "Follow")
    m = r.metrics(d_safe=1.26, follow_distance=1.5)
    # reason to move over (0, 8] s (beyond 8 s the robot is within follow_distance); standing
    # over (0, 2]; turning in place is moving
    assert m["target_walking_follow_s"] == pytest.approx(8.0)
    assert m["stopped_while_target_moves"] == pytest.approx(0.25)
    # a follow_distance beyond the 1.0 m of the last 2 s: those count as a reason to move too
    assert r.metrics(d_safe=1.26, follow_distance=0.9)["stopped_while_target_moves"] == (
        pytest.approx(4.0 / 10.0))


def test_stopped_while_target_moves_only_in_follow():
    r = walking_target()
    r.add_state(0.0, "Follow")
    r.add_state(1.0, "Search")                            # Follow for the intervals ending < 1 s
    m = r.metrics(d_safe=1.26)
    assert m["target_walking_follow_s"] == pytest.approx(0.9)
    assert m["stopped_while_target_moves"] == pytest.approx(1.0)


@pytest.mark.parametrize("states", [[], [(0.0, "Wait")], [(0.0, "Steady"), (5.0, "Search")]])
def test_stopped_while_target_moves_is_none_without_follow_time(states):
    r = walking_target()
    for t, state in states:
        r.add_state(t, state)
    m = r.metrics(d_safe=1.26)
    assert m["stopped_while_target_moves"] is None and m["target_walking_follow_s"] == 0.0


def test_a_target_slower_than_walking_gives_no_reason_to_move():
    r = ScenarioRecord()
    for i in range(51):                                   # 0.15 m/s: below 0.2 m/s
        r.add_truth(truth(i / 10, (0.0, 0.0), (3.0 + 0.15 * i / 10, 0.0), (9.0, 9.0)))
    r.add_state(0.0, "Follow")
    assert r.metrics(d_safe=1.26)["stopped_while_target_moves"] is None
    assert r.stopped_while_target_moves(1.5, target_walking=0.1) == (pytest.approx(1.0),
                                                                      pytest.approx(5.0))


def test_localisation_error_against_the_nearest_truth_sample(record):
    # truth robot at (1 + 0.2 t, 0) for t = 0..10 s
    record.add_estimate(1.0, 1.2 + 0.3, 0.4)              # 0.5 m off
    record.add_estimate(2.04, 1.4, 0.0)                   # nearest sample t = 2: exact
    record.add_estimate(3.0, 1.6, -0.1)                   # 0.1 m off
    record.add_estimate_failure(4.0)
    record.add_estimate_failure(4.1)
    m = record.metrics(d_safe=1.26)
    assert m["localisation_error_mean_m"] == pytest.approx(0.2)
    assert m["localisation_error_max_m"] == pytest.approx(0.5)
    assert m["localisation_lookups_failed"] == 2


def test_no_estimate_no_localisation_error_and_recoveries_counted(record):
    record.add_estimate_failure(0.0)
    record.add_recovery(3.0, "conservative_reset")
    record.add_recovery(3.5, "rotate_recovery")
    m = record.metrics(d_safe=1.26)
    assert m["localisation_error_mean_m"] is None and m["localisation_error_max_m"] is None
    assert m["localisation_lookups_failed"] == 1 and m["recoveries"] == 2
    fresh = ScenarioRecord()
    fresh.add_truth(record.truth[0])
    assert fresh.metrics(d_safe=1.26)["recoveries"] == 0


def test_timeline_keeps_recoveries_and_estimates_and_reads_older_timelines(record):
    record.add_recovery(3.0, "rotate_recovery")
    record.add_estimate(1.0, 1.5, 0.4)
    record.add_estimate_failure(2.0)
    again = ScenarioRecord.from_timeline(record.timeline())
    assert again.metrics(1.26) == record.metrics(1.26)
    assert again.metrics(1.26)["localisation_error_max_m"] == pytest.approx(0.5)
    old = {k: v for k, v in record.timeline().items()
           if k not in ("recoveries", "estimates", "estimate_failures")}
    m = ScenarioRecord.from_timeline(old).metrics(1.26)
    assert m["recoveries"] == 0 and m["localisation_error_mean_m"] is None
