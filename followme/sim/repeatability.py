"""Repeatability of closed-loop runs: do two runs of one scenario agree within stated tolerances?

In lock-step (:mod:`followme.sim.lockstep`) every simulated second gets the same frames however
busy the machine is, and a frame's goals act at the same world step (the stand-in takes none in
the step before the hold), so what is left between two runs is the small jitter of the nodes
outside the handshake (when an announcement reaches the simulator, the stamps nodes take from
their own lagging clocks: a few world steps). Two runs are *repeatable* when:

* the follower visits the same states in the same order (consecutive repeats collapsed), each
  change within :data:`TOLERANCES` ``state_change_s`` of the other run's;
* ``final_distance_m`` and ``min_distance_m`` agree within 0.1 m, ``false_follow_s`` within 0.3 s;
* the counts that mark a failure agree exactly: collisions, goals on a distractor, goals inside
  the safety circle.
"""
from typing import Dict, List, Tuple

TOLERANCES = {"final_distance_m": 0.1, "min_distance_m": 0.1, "false_follow_s": 0.3,
              "state_change_s": 0.5}
EXACT = ("collisions", "false_goals", "goals_inside_safety")


def state_changes(record) -> List[Tuple[float, str]]:
    """``[(t, state)]`` of a :class:`~followme.sim.metrics.ScenarioRecord`, repeats collapsed."""
    out = []
    for t, state in record.states:
        if not out or out[-1][1] != state:
            out.append((t, state))
    return out


def differences(a_metrics, a_record, b_metrics, b_record) -> Dict[str, float]:
    """The measured differences: each numeric metric's |a - b| and the largest state-change gap (s;
    None when the state sequences differ)."""
    out = {k: round(abs(a_metrics[k] - b_metrics[k]), 3) for k in TOLERANCES if k in a_metrics}
    for k in EXACT:
        out[k] = abs(a_metrics[k] - b_metrics[k])
    a, b = state_changes(a_record), state_changes(b_record)
    same = [s for _t, s in a] == [s for _t, s in b]
    out["state_change_s"] = (round(max((abs(x[0] - y[0]) for x, y in zip(a, b)), default=0.0), 3)
                             if same else None)
    return out


def compare(a_metrics, a_record, b_metrics, b_record, tolerances=None) -> List[str]:
    """What differs beyond the tolerances between two runs (empty: repeatable)."""
    tolerances = dict(TOLERANCES, **(tolerances or {}))
    diffs = differences(a_metrics, a_record, b_metrics, b_record)
    problems = []
    if diffs["state_change_s"] is None:
        problems.append(f"state sequences differ: {[s for _t, s in state_changes(a_record)]} vs "
                        f"{[s for _t, s in state_changes(b_record)]}")
    for key, tolerance in tolerances.items():
        if diffs.get(key) is not None and diffs[key] > tolerance:
            problems.append(f"{key} differs by {diffs[key]:g} (tolerance {tolerance:g})")
    for key in EXACT:
        if diffs[key]:
            problems.append(f"{key}: {a_metrics[key]} vs {b_metrics[key]}")
    return problems
