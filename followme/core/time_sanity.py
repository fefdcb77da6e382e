"""Time sanity: the one rule every node applies to message stamps and to its own clock.

A stamp says when something was measured; a node compares it with its clock ``now`` (ROS time,
seconds) to judge freshness. Two things break that comparison, and each node would otherwise
break in its own way (a pose stamped an hour ahead stays "fresh" for an hour, a filter that saw
one future stamp ignores every later measurement as older):

* **a stamp too far in the future** -- clock skew between the machine that stamped it and this
  one, or a bad driver. A stamp more than ``future_tolerance`` seconds ahead of ``now`` is
  rejected (:class:`StampError`); within the tolerance it is accepted as it is.
* **the clock jumping back** -- simulated time restarted, a bag replayed in a loop with
  ``use_sim_time``, an NTP step. Every time-based memory (filters, throttles, timeouts) is then
  meaningless: :meth:`ClockWatch.update` reports the jump and the caller resets, as
  tf2_ros's TransformListener clears its buffer on "jump back in time".

Under simulated time a node's clock is its own /clock subscription, which lags under load; a
stamp ahead of it is then no skew, so :class:`ClockCatchUp` lets the node's clock catch up
(wall-bounded) before the stamp is judged.

A stream of stamps (:class:`StampGuard`) adds two rules of its own: a stamp older than
``max_age`` seconds before ``now`` is stale, and a stamp older than the last one accepted is out
of order; both are rejected. After a clock jump the guard forgets its last stamp, so the new
timeline is accepted.

Pure Python; the nodes pass ``now`` (``rospy.get_time()``), so everything here is tested without
a roscore. Imports followme.core.checks only.
"""
import math
import numbers
import time
from typing import Optional

from followme.core.checks import check_number

#: The default tolerance (s) for a stamp ahead of the receiving node's clock: machines synced by
#: NTP / chrony are within milliseconds; more than this is skew to fix, not noise to accept.
FUTURE_TOLERANCE_DEFAULT = 0.5


class StampError(ValueError):
    """A stamp that cannot be used: not a time, in the future beyond the tolerance,
    stale or out of order."""


def check_stamp(stamp: float, now: float, future_tolerance: float = FUTURE_TOLERANCE_DEFAULT,
                max_age: Optional[float] = None, what: str = "stamp") -> float:
    """``stamp`` (s) as a float if it is usable at ``now``, else a :class:`StampError` saying why.

    Usable: finite and > 0 (0 is ROS's "no stamp"), at most ``future_tolerance`` seconds after
    ``now`` and, with ``max_age``, at most ``max_age`` seconds before it.
    """
    now = check_number("now", now)
    future_tolerance = check_number("future_tolerance", future_tolerance, low=0.0)
    if (not isinstance(stamp, numbers.Real) or isinstance(stamp, bool)
            or not math.isfinite(stamp) or stamp <= 0):
        raise StampError(f"{what} {stamp!r} is not a time (must be a finite number of seconds > 0)")
    stamp = float(stamp)
    ahead = stamp - now
    if ahead > future_tolerance:
        raise StampError(f"{what} is {ahead:.3f} s in the future "
                         f"(tolerance {future_tolerance:g} s): "
                         "clock skew between the machines? sync them (chrony / NTP)")
    if max_age is not None and -ahead > max_age:
        raise StampError(f"{what} is {-ahead:.3f} s old (at most {max_age:g} s): "
                         "stale, or the sender's clock is behind this machine's")
    return stamp


class ClockWatch:
    """Detects a jump back of a clock: :meth:`update` with each new ``now``.

    Like tf2_ros's TransformListener, any step back counts (a clock that runs backwards cannot be
    trusted for durations); a clock that stops is fine.
    """

    def __init__(self):
        self.last_now: Optional[float] = None
        self.jumps = 0

    def update(self, now: float) -> Optional[float]:
        """Record ``now``; the size of the jump (s, > 0) when it is before the previous ``now``,
        else None."""
        now = check_number("now", now)
        previous, self.last_now = self.last_now, now
        if previous is not None and now < previous:
            self.jumps += 1
            return previous - now
        return None


class StampGuard:
    """The time-sanity rule for one stream of stamped messages (see the module docstring).

    ``future_tolerance``: seconds a stamp may be ahead of ``now``; ``max_age``: seconds it may be
    behind (None: no limit); ``ordered``: reject a stamp older than the last accepted one;
    ``what``: how messages name the stream ("target_pose stamp").
    """

    def __init__(self, future_tolerance: float = FUTURE_TOLERANCE_DEFAULT,
                 max_age: Optional[float] = None, ordered: bool = True, what: str = "stamp"):
        self.future_tolerance = check_number("future_tolerance", future_tolerance, low=0.0)
        self.max_age = None if max_age is None else check_number("max_age", max_age, positive=True)
        self.ordered = bool(ordered)
        self.what = str(what)
        self.clock = ClockWatch()
        self.last_stamp: Optional[float] = None

    def check(self, stamp: float, now: float) -> Optional[float]:
        """Accept ``stamp`` at ``now`` or raise :class:`StampError`.

        Returns the size of a jump back of the clock (s) when ``now`` went back since the previous
        call -- the caller then resets whatever depends on time; the stamp is judged on the new
        timeline -- and None otherwise. A rejected stamp still records ``now``.
        """
        jump = self.clock.update(now)
        if jump is not None:
            self.last_stamp = None
        stamp = check_stamp(stamp, now, self.future_tolerance, self.max_age, self.what)
        if self.ordered and self.last_stamp is not None and stamp < self.last_stamp:
            raise StampError(f"{self.what} is {self.last_stamp - stamp:.3f} s older than the "
                             "previous one: out of order, ignored")
        self.last_stamp = stamp
        return jump

    def reset(self) -> None:
        """Forget the last stamp (the next one starts a new stream)."""
        self.last_stamp = None


#: Wall seconds a node under simulated time waits for its clock to reach a stamp
#: (:class:`ClockCatchUp`).
CATCH_UP_TIMEOUT_S = 0.5


class ClockCatchUp:
    """Under simulated time, the clock ``now`` to judge a stamp by, once the node's clock caught up.

    With /use_sim_time a node's clock is the last /clock message its own subscription delivered.
    Under load that thread can lag the publisher by a few hundred milliseconds, so a message stamped
    by the clock's source arrives "in the future" of the receiving node. That is not skew between
    machines (there is one clock), so before a stamp is judged :meth:`now_for` waits up to
    ``timeout`` wall seconds for ``get_time()`` to come within ``tolerance`` of it. A clock that did
    not catch up is not waited for again until a stamp is within tolerance without waiting (a bag
    with truly skewed stamps costs one wait, not one per message). On wall time it never waits.

    ``get_time``: the node's clock (``rospy.get_time``); ``on_wait(ahead, waited, caught_up)``: told
    of each wait (s the stamp was ahead, wall s waited); ``sleep`` / ``monotonic``: wall time
    (injected for tests).
    """

    def __init__(self, get_time, sim_time: bool, tolerance: float = FUTURE_TOLERANCE_DEFAULT,
                 timeout: float = CATCH_UP_TIMEOUT_S, on_wait=None, sleep=None, monotonic=None,
                 poll: float = 0.002):
        self.get_time, self.sim_time, self.on_wait = get_time, bool(sim_time), on_wait
        self.tolerance = check_number("tolerance", tolerance, low=0.0)
        self.timeout = check_number("timeout", timeout, low=0.0)
        self.sleep, self.monotonic = sleep or time.sleep, monotonic or time.monotonic
        self.poll = poll
        self.behind = False           # the last wait timed out: do not wait again until one passes
        self.waits = 0                # stamps waited for (each caught up or timed out)

    def now_for(self, stamp: float) -> float:
        """The node's clock (s) for judging ``stamp``, after waiting for it under simulated time."""
        now = self.get_time()
        if (not isinstance(stamp, numbers.Real) or not math.isfinite(stamp)
                or stamp - now <= self.tolerance):
            self.behind = False
            return now
        if not self.sim_time or self.behind:
            return now
        self.waits += 1
        ahead, start = stamp - now, self.monotonic()
        while stamp - now > self.tolerance and self.monotonic() < start + self.timeout:
            self.sleep(self.poll)
            now = self.get_time()
        self.behind = stamp - now > self.tolerance
        if self.on_wait is not None:
            self.on_wait(ahead, self.monotonic() - start, not self.behind)
        return now


def transform_deadline(stamp: float, now: float, timeout: float) -> float:
    """The ROS time (s) until which a lookup at ``stamp`` waits for its transform: ``timeout`` past
    the later of ``now`` and ``stamp``.

    tf2's own wait runs ``timeout`` from ``now``. Under simulated time a node whose /clock lags the
    data (the image overtook /clock and /tf on the way) would then give up the moment its clock
    reaches the time the simulator holds, on a transform that is on its way: whether the frame is
    localised would depend on which message thread ran first. Counted from the stamp, the wait ends
    only when the transform came or the clock really moved on. On wall time a stamp lies in the
    past, and this is tf2's ``now + timeout``.
    """
    return (max(check_number("now", now), check_number("stamp", stamp))
            + check_number("timeout", timeout, low=0.0))
