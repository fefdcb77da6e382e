"""followme.sim.metrics' loss_to_reconfirm_s (issue 15) on hand-made tracks: loss = the last seen
target_status before a Search, re-confirmation = Follow again."""
import pytest

from followme.sim.metrics import ScenarioRecord


def record_with(states, seen_times, t_end=20.0):
    r = ScenarioRecord()
    for i in range(int(t_end) + 1):
        r.add_truth({"t": float(i), "robot": {"x": 0.0, "y": 0.0, "yaw": 0.0, "v": 0.0, "w": 0.0},
                     "target_id": 1, "people": [{"id": 1, "x": 2.0, "y": 0.0}], "collisions": 0})
    for k in range(int(t_end * 10) + 1):                  # target_status at 10 Hz
        t = 0.1 * k
        r.add_status(t, any(a <= t <= b for a, b in seen_times), True, True, 1.0, 1.5)
    for t, state in states:
        r.add_state(t, state)
    return r


def test_the_time_from_the_last_sighting_to_follow_again():
    r = record_with([(0.0, "Steady"), (1.0, "Follow"), (6.0, "Search"), (9.5, "Follow")],
                    [(0.0, 4.0), (9.4, 20.0)])
    assert r.metrics(d_safe=1.26)["loss_to_reconfirm_s"] == [pytest.approx(5.5)]


def test_a_search_that_gives_up_or_runs_to_the_end_is_none():
    r = record_with([(0.0, "Steady"), (1.0, "Follow"), (6.0, "Search"), (12.0, "Steady"),
                     (13.0, "Follow"), (15.0, "Search")], [(0.0, 5.0), (12.5, 14.0)])
    assert r.loss_to_reconfirm() == [None, None]


def test_one_value_per_search_in_order_and_none_without_a_sighting_before():
    r = record_with([(0.0, "Steady"), (1.0, "Follow"), (2.0, "Search"), (3.0, "Follow"),
                     (8.0, "Search"), (10.0, "Follow")], [(2.5, 7.0)])
    assert r.loss_to_reconfirm() == [None, pytest.approx(3.0)]


def test_no_search_no_values():
    assert record_with([(0.0, "Steady"), (1.0, "Follow")], [(0.0, 20.0)]).loss_to_reconfirm() == []
