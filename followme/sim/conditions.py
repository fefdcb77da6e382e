"""Scripted gestures that wait for what the closed loop does, not only for the clock (ROS-free).

A scenario gesture (:class:`followme.sim.scenario.GestureEvent`) starts at a time ``t``, or
``delay`` seconds after a *condition* ``after`` -- with both, at whichever is later -- so that a
script cannot race the pipeline ("show follow 1 s after the calibration succeeded", however long
the calibration took). Conditions are what the scenario's graph announces while it runs:

``calibrating``           the scenario director sent its calibrate call (``sim/events``)
``calibrated``            the director's calibrate call succeeded
``calibration_failed``    the director's calibrate call failed
``kill_perception``       the director killed perception (a fault injection)
``perception_restarted``  after a kill, the respawned perception published its first status
``state:<S>``             the follower entered state S (Steady, Follow, Search, Wait; ``state``)

A gesture waits for the first occurrence of its condition at or after the moment the previous
gesture of the same person started (t = 0 for the first one): "wait, after state:Follow" right
after a "follow" gesture means the Follow that gesture caused, not an earlier one. The gestures of
one person are shown in list order and never overlap: each starts no earlier than the previous one
ended. A gesture whose condition never occurs is never shown (and :meth:`GestureTimeline.unresolved`
says which); nor is any gesture after it.
"""
import bisect
import math
from typing import List, Optional, Tuple

#: conditions announced by the scenario director on sim/events (the first word of the message)
DIRECTOR_EVENTS = ("calibrating", "calibrated", "calibration_failed", "kill_perception",
                   "perception_restarted")
#: the follower's states as it publishes them on ``state`` (test_sim_conditions checks them against
#: followme.core.follower.fsm; not imported from there, so the simulator does not depend on it)
FOLLOWER_STATES = ("Follow", "Search", "Steady", "Wait")
STATE_PREFIX = "state:"


def check_condition(value, where="after"):
    """``value`` when it names a known condition (see the module docstring), else ValueError."""
    known = list(DIRECTOR_EVENTS) + [STATE_PREFIX + s for s in FOLLOWER_STATES]
    if not isinstance(value, str) or value not in known:
        raise ValueError(f"{where}: must be one of {known}, got {value!r}")
    return value


def state_condition(state):
    """The condition name of the follower entering ``state`` (``"state:Follow"``)."""
    return STATE_PREFIX + str(state)


def event_condition(announcement):
    """The condition name of a director announcement: its first word
    (``"calibrated lambda=..."``)."""
    words = str(announcement).split()
    return words[0].rstrip(":") if words else ""


class GestureTimeline:
    """When one person's scripted gestures are shown, as conditions are reported
    to :meth:`notify`."""

    def __init__(self, gestures):
        self.gestures = tuple(gestures)
        self.occurrences = {}              # condition -> sorted times
        self._starts = self._resolve()

    def notify(self, condition, t):
        """``condition`` happened at simulated time ``t``."""
        times = self.occurrences.setdefault(str(condition), [])
        bisect.insort(times, float(t))
        self._starts = self._resolve()

    def _resolve(self) -> List[float]:
        starts, since, free_from = [], 0.0, -math.inf
        for g in self.gestures:
            start = g.t
            if g.after is not None:
                times = self.occurrences.get(g.after, [])
                i = bisect.bisect_left(times, since)
                if i == len(times):
                    break                  # its condition has not happened (yet)
                start = max(g.t, times[i] + g.delay)
            start = max(start, free_from)
            starts.append(start)
            since, free_from = start, start + g.duration
        return starts

    def gesture_at(self, t) -> Optional[str]:
        """The gesture shown at time ``t`` (None: none)."""
        for g, start in zip(self.gestures, self._starts):
            if start <= t < start + g.duration:
                return g.gesture
        return None

    def schedule(self) -> List[Tuple[float, float, str]]:
        """``[(start, end, gesture)]`` of the gestures whose start is known."""
        return [(s, s + g.duration, g.gesture) for g, s in zip(self.gestures, self._starts)]

    def unresolved(self) -> List[Tuple[int, str]]:
        """``[(index, condition)]`` of the gestures still waiting for a condition (and those
        after them)."""
        return [(i, g.after or f"t={g.t:g}") for i, g in enumerate(self.gestures)
                if i >= len(self._starts)]
