"""What a node does with bad input and failed steps: count it, say why on rosout and on
/diagnostics.

:class:`InputRejections` -- every message a node refuses (a NaN pose, a future stamp, an unknown
gesture, an image of the wrong encoding) is counted per input, the reason is logged at WARN once
per ``warn_period`` per input (not once per message: a bad stream must not flood rosout), and
:meth:`InputRejections.report` adds the counts and the last reason to a diagnostic status, which
is WARN while a rejection is recent.

:class:`StepFaults` -- an exception in a node's periodic step (the follower's control tick) is
recorded with its traceback, logged at ERROR (throttled the same way) and reported as ERROR on
/diagnostics for ``hold`` seconds, so that a fault that happened between two diagnostics
messages is still seen.

Times are wall-clock (``time.monotonic``): throttling and holds must not stop when the ROS clock
jumps back.
"""
import threading
import time
import traceback
from collections import Counter
from typing import Optional, Tuple

import rospy
from diagnostic_msgs.msg import DiagnosticStatus

#: how long (s) a rejection keeps the status at WARN, a fault at ERROR
HOLD = 10.0
#: the longest piece of a message's content quoted in a reason (a 1 MB string is not logged whole)
QUOTE = 60


def quote(value) -> str:
    """``repr(value)`` cut to :data:`QUOTE` characters, for reasons that quote the bad input."""
    text = repr(value)
    return text if len(text) <= QUOTE else text[:QUOTE - 3] + "..."


class InputRejections:
    """Counts and reasons of the messages a node refused, per input (thread-safe)."""

    def __init__(self, node: str, warn_period: float = 5.0, hold: float = HOLD):
        self.node = node
        self.warn_period = float(warn_period)
        self.hold = float(hold)
        self.counts: Counter = Counter()
        self._lock = threading.Lock()
        self._last: Optional[Tuple[float, str, str]] = None      # (monotonic time, input, reason)
        # input -> monotonic time of its last log
        self._logged = {}

    def reject(self, source: str, reason: str) -> None:
        """Count one refused message of ``source`` (a topic name) and say why
        (throttled per source)."""
        now = time.monotonic()
        with self._lock:
            self.counts[source] += 1
            self._last = (now, source, reason)
            due = now - self._logged.get(source, -float("inf")) >= self.warn_period
            if due:
                self._logged[source] = now
            count = self.counts[source]
        if due:
            rospy.logwarn(f"{self.node}: {source} rejected ({count} so far): {reason}")

    def recent(self) -> Optional[str]:
        """``"<input> rejected: <reason>"`` when the last rejection is less than ``hold`` s old,
        else None."""
        with self._lock:
            last = self._last
        if last is None or time.monotonic() - last[0] > self.hold:
            return None
        return f"{last[1]} rejected: {last[2]}"

    def report(self, stat) -> None:
        """Add "rejected inputs" (counts per input) and "last rejected input" to a
        DiagnosticStatusWrapper."""
        with self._lock:
            counts, last = dict(self.counts), self._last
        stat.add("rejected inputs",
                 ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())) or "none")
        stat.add("last rejected input", "none" if last is None else
                 f"{last[1]}: {last[2]} ({time.monotonic() - last[0]:.1f} s ago)")


class StepFaults:
    """Exceptions of a node's periodic step: counted, logged (throttled) with the traceback,
    held as ERROR."""

    def __init__(self, node: str, step: str, log_period: float = 5.0, hold: float = HOLD):
        self.node = node
        self.step = step
        self.log_period = float(log_period)
        self.hold = float(hold)
        self.count = 0
        self._last: Optional[Tuple[float, str]] = None
        self._logged = -float("inf")

    def record(self, exc: BaseException, consequence: str) -> None:
        """Count ``exc`` (raised by the step) and log it at ERROR with what was done about it."""
        now = time.monotonic()
        self.count += 1
        self._last = (now, f"{type(exc).__name__}: {exc}")
        if now - self._logged >= self.log_period:
            self._logged = now
            rospy.logerr(
                f"{self.node}: {self.step} failed ({self.count} so far): {type(exc).__name__}: "
                f"{exc}; {consequence}\n"
                f"{''.join(traceback.format_exception(type(exc), exc, exc.__traceback__))}")

    def recent(self) -> Optional[str]:
        """The last fault (``"Type: message"``) while it is less than ``hold`` s old, else None."""
        last = self._last
        if last is None or time.monotonic() - last[0] > self.hold:
            return None
        return last[1]

    def report(self, stat) -> None:
        """Add "<step> faults" and "last fault" to a DiagnosticStatusWrapper."""
        last = self._last
        stat.add(f"{self.step} faults", str(self.count))
        stat.add("last fault", "none" if last is None else
                 f"{last[1]} ({time.monotonic() - last[0]:.1f} s ago)")


def summarise(stat, problems, faults: Optional[StepFaults] = None,
              rejections: Optional[InputRejections] = None, ok_message: str = "OK") -> None:
    """Set ``stat``'s level and message: ERROR on a recent fault, WARN on ``problems`` (a list of
    strings) or a recent rejection, OK (``ok_message``) otherwise."""
    fault = faults.recent() if faults is not None else None
    rejected = rejections.recent() if rejections is not None else None
    warnings = list(problems) + ([rejected] if rejected else [])
    if fault:
        stat.summary(DiagnosticStatus.ERROR,
                     "; ".join([f"{faults.step} failed: {fault}"] + warnings))
    elif warnings:
        stat.summary(DiagnosticStatus.WARN, "; ".join(warnings))
    else:
        stat.summary(DiagnosticStatus.OK, ok_message)
