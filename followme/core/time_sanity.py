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

A stream of stamps (:class:`StampGuard`) adds two rules of its own: a stamp older than
``max_age`` seconds before ``now`` is stale, and a stamp older than the last one accepted is out
of order; both are rejected. After a clock jump the guard forgets its last stamp, so the new
timeline is accepted.

Pure Python; the nodes pass ``now`` (``rospy.get_time()``), so everything here is tested without
a roscore. Imports followme.core.checks only.
"""
import math
import numbers
from typing import Optional

from followme.core.checks import check_number

#: The default tolerance (s) for a stamp ahead of the receiving node's clock: machines synced by
#: NTP / chrony are within milliseconds; more than this is skew to fix, not noise to accept.
FUTURE_TOLERANCE_DEFAULT = 0.5


class StampError(ValueError):
    """A stamp that cannot be used: not a time, in the future beyond the tolerance, stale or out of order."""


def check_stamp(stamp: float, now: float, future_tolerance: float = FUTURE_TOLERANCE_DEFAULT,
                max_age: Optional[float] = None, what: str = "stamp") -> float:
    """``stamp`` (s) as a float if it is usable at ``now``; :class:`StampError` saying why otherwise.

    Usable: finite and > 0 (0 is ROS's "no stamp"), at most ``future_tolerance`` seconds after
    ``now`` and, with ``max_age``, at most ``max_age`` seconds before it.
    """
    now = check_number("now", now)
    future_tolerance = check_number("future_tolerance", future_tolerance, low=0.0)
    if not isinstance(stamp, numbers.Real) or isinstance(stamp, bool) or not math.isfinite(stamp) or stamp <= 0:
        raise StampError(f"{what} {stamp!r} is not a time (must be a finite number of seconds > 0)")
    stamp = float(stamp)
    ahead = stamp - now
    if ahead > future_tolerance:
        raise StampError(f"{what} is {ahead:.3f} s in the future (tolerance {future_tolerance:g} s): "
                         "clock skew between the machines? sync them (chrony / NTP)")
    if max_age is not None and -ahead > max_age:
        raise StampError(f"{what} is {-ahead:.3f} s old (at most {max_age:g} s): stale, or the sender's "
                         "clock is behind this machine's")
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
        """Record ``now``; the size of the jump (s, > 0) when it is before the previous ``now``, else None."""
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

    def __init__(self, future_tolerance: float = FUTURE_TOLERANCE_DEFAULT, max_age: Optional[float] = None,
                 ordered: bool = True, what: str = "stamp"):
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
            raise StampError(f"{self.what} is {self.last_stamp - stamp:.3f} s older than the previous one: "
                             "out of order, ignored")
        self.last_stamp = stamp
        return jump

    def reset(self) -> None:
        """Forget the last stamp (the next one starts a new stream)."""
        self.last_stamp = None
