"""followme.sim.repeatability: two runs agree, or what differs beyond the tolerances."""
from followme.sim.metrics import ScenarioRecord
from followme.sim.repeatability import compare, differences, state_changes

METRICS = {"final_distance_m": 1.74, "min_distance_m": 1.70, "false_follow_s": 0.0, "collisions": 0,
           "false_goals": 0, "goals_inside_safety": 0}


def record(states):
    r = ScenarioRecord()
    for t, state in states:
        r.add_state(t, state)
    return r


def test_state_changes_collapse_repeats():
    assert (state_changes(record([(0.0, "Steady"), (0.5, "Steady"), (8.1, "Follow")]))
            == [(0.0, "Steady"), (8.1, "Follow")])


def test_runs_within_the_tolerances_are_repeatable():
    a = record([(0.0, "Steady"), (8.12, "Follow")])
    b = record([(0.0, "Steady"), (8.36, "Follow")])
    other = dict(METRICS, final_distance_m=1.80)
    assert compare(METRICS, a, other, b) == []
    diffs = differences(METRICS, a, other, b)
    assert diffs["final_distance_m"] == 0.06 and diffs["state_change_s"] == 0.24


def test_what_differs_is_named():
    a = record([(0.0, "Steady"), (8.1, "Follow")])
    late = record([(0.0, "Steady"), (9.0, "Follow")])
    stuck = record([(0.0, "Steady")])
    assert compare(METRICS, a, METRICS, late) == ["state_change_s differs by 0.9 (tolerance 0.5)"]
    assert compare(METRICS, a, METRICS, stuck)[0].startswith(
        "state sequences differ: ['Steady', 'Follow'] vs")
    problems = compare(METRICS, a, dict(METRICS, final_distance_m=8.94, collisions=1), a)
    assert problems == ["final_distance_m differs by 7.2 (tolerance 0.1)", "collisions: 0 vs 1"]
