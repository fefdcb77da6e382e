"""followme.core.time_sanity: future stamps rejected, stale and out-of-order stamps, clock jumps back."""
import math

import numpy as np
import pytest

from followme.core.time_sanity import FUTURE_TOLERANCE_DEFAULT, ClockWatch, StampError, StampGuard, check_stamp

NOW = 1_700_000_000.0


def test_a_stamp_within_the_tolerance_is_accepted_as_it_is():
    assert check_stamp(NOW, NOW) == NOW
    assert check_stamp(NOW + FUTURE_TOLERANCE_DEFAULT, NOW) == NOW + FUTURE_TOLERANCE_DEFAULT
    assert check_stamp(NOW - 100.0, NOW) == NOW - 100.0          # no max_age: any past stamp
    assert check_stamp(np.float32(5.0), 5.0) == 5.0
    assert type(check_stamp(np.float64(NOW), NOW)) is float


def test_a_stamp_in_the_future_beyond_the_tolerance_is_rejected_with_the_reason():
    with pytest.raises(StampError, match=r"target_pose stamp is 3600\.000 s in the future \(tolerance 0\.5 s\)"):
        check_stamp(NOW + 3600.0, NOW, 0.5, what="target_pose stamp")
    with pytest.raises(StampError, match="in the future"):
        check_stamp(NOW + 0.2, NOW, future_tolerance=0.1)
    assert issubclass(StampError, ValueError)


def test_a_stale_stamp_is_rejected_with_max_age():
    assert check_stamp(NOW - 1.0, NOW, max_age=1.0) == NOW - 1.0
    with pytest.raises(StampError, match=r"frame stamp is 3600\.000 s old \(at most 2 s\)"):
        check_stamp(NOW - 3600.0, NOW, max_age=2.0, what="frame stamp")


@pytest.mark.parametrize("stamp", [0, 0.0, -1.0, math.nan, math.inf, -math.inf, None, "1.0", True, [1.0]])
def test_what_is_not_a_time_is_rejected(stamp):
    with pytest.raises(StampError, match="is not a time"):
        check_stamp(stamp, NOW)


@pytest.mark.parametrize("now", [math.nan, math.inf, None, "now"])
def test_a_bad_clock_is_an_argument_error(now):
    with pytest.raises(ValueError, match="now must be a finite number"):
        check_stamp(NOW, now)


def test_the_clock_watch_reports_any_jump_back_like_tf2():
    watch = ClockWatch()
    assert watch.update(10.0) is None
    assert watch.update(10.0) is None            # a stopped clock is fine
    assert watch.update(11.0) is None
    assert watch.update(10.999) == pytest.approx(0.001)
    assert watch.update(3.0) == pytest.approx(7.999)
    assert watch.update(4.0) is None
    assert watch.jumps == 2


def test_the_guard_rejects_out_of_order_stamps_and_accepts_the_stream_again():
    guard = StampGuard(what="target_pose stamp")
    assert guard.check(100.0, 100.1) is None
    assert guard.check(100.2, 100.3) is None
    with pytest.raises(StampError, match=r"0\.150 s older than the previous one: out of order"):
        guard.check(100.05, 100.4)
    assert guard.check(100.2, 100.4) is None     # the same stamp again is not out of order
    assert guard.check(100.5, 100.6) is None
    unordered = StampGuard(ordered=False)
    assert unordered.check(100.2, 100.3) is None and unordered.check(100.0, 100.3) is None


def test_the_guard_rejects_a_future_stamp_and_keeps_its_last_good_one():
    guard = StampGuard(future_tolerance=0.5, max_age=2.0)
    guard.check(100.0, 100.0)
    with pytest.raises(StampError, match="in the future"):
        guard.check(100.0 + 3600.0, 100.1)
    # the future stamp did not become "the last one": the next good stamp is in order
    assert guard.check(100.2, 100.2) is None
    with pytest.raises(StampError, match="old"):
        guard.check(97.0, 100.3)


def test_after_a_clock_jump_back_the_guard_reports_it_and_accepts_the_new_timeline():
    guard = StampGuard(future_tolerance=0.5, max_age=2.0)
    guard.check(1000.0, 1000.0)
    guard.check(1001.0, 1001.0)
    # simulated time restarted at 5 s: the jump is reported, and a stamp of the new timeline
    # (older than every stamp before) is accepted
    assert guard.check(5.0, 5.0) == pytest.approx(996.0)
    assert guard.check(5.1, 5.1) is None
    with pytest.raises(StampError, match="in the future"):
        guard.check(1001.5, 5.2)                 # an old-timeline stamp is now in the future


def test_a_rejected_stamp_still_records_the_clock():
    guard = StampGuard()
    guard.check(50.0, 50.0)
    with pytest.raises(StampError):
        guard.check(math.nan, 10.0)              # the clock jumped back here...
    assert guard.check(10.0, 10.0) is None       # ...and is not reported twice


@pytest.mark.parametrize("kwargs", [dict(future_tolerance=-1.0), dict(future_tolerance=math.nan),
                                    dict(max_age=0.0), dict(max_age=math.inf)])
def test_guard_arguments_are_checked(kwargs):
    with pytest.raises(ValueError):
        StampGuard(**kwargs)
