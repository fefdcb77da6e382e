"""followme.core.time_sanity: future, stale and out-of-order stamps rejected; clock jumps back."""
import math

import numpy as np
import pytest

from followme.core.time_sanity import (
    FUTURE_TOLERANCE_DEFAULT,
    ClockCatchUp,
    ClockWatch,
    StampError,
    StampGuard,
    check_stamp,
    transform_deadline,
)

NOW = 1_700_000_000.0


def test_a_stamp_within_the_tolerance_is_accepted_as_it_is():
    assert check_stamp(NOW, NOW) == NOW
    assert check_stamp(NOW + FUTURE_TOLERANCE_DEFAULT, NOW) == NOW + FUTURE_TOLERANCE_DEFAULT
    assert check_stamp(NOW - 100.0, NOW) == NOW - 100.0          # no max_age: any past stamp
    assert check_stamp(np.float32(5.0), 5.0) == 5.0
    assert type(check_stamp(np.float64(NOW), NOW)) is float


def test_a_stamp_in_the_future_beyond_the_tolerance_is_rejected_with_the_reason():
    with pytest.raises(StampError, match=r"target_pose stamp is 3600\.000 s in the future "
                                         r"\(tolerance 0\.5 s\)"):
        check_stamp(NOW + 3600.0, NOW, 0.5, what="target_pose stamp")
    with pytest.raises(StampError, match="in the future"):
        check_stamp(NOW + 0.2, NOW, future_tolerance=0.1)
    assert issubclass(StampError, ValueError)


def test_a_stale_stamp_is_rejected_with_max_age():
    assert check_stamp(NOW - 1.0, NOW, max_age=1.0) == NOW - 1.0
    with pytest.raises(StampError, match=r"frame stamp is 3600\.000 s old \(at most 2 s\)"):
        check_stamp(NOW - 3600.0, NOW, max_age=2.0, what="frame stamp")


@pytest.mark.parametrize("stamp", [0, 0.0, -1.0, math.nan, math.inf, -math.inf, None, "1.0",
                                   True, [1.0]])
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


class FakeClocks:
    """A node's ROS clock that lags: it reaches ``catch_up_to`` after ``lag`` wall seconds."""

    def __init__(self, start, catch_up_to, lag):
        self.wall, self.start, self.target, self.lag = 0.0, start, catch_up_to, lag

    def get_time(self):
        return self.target if self.wall >= self.lag else self.start

    def sleep(self, seconds):
        self.wall += seconds

    def monotonic(self):
        return self.wall


def catch_up(clocks, sim_time=True, timeout=0.5, on_wait=None):
    return ClockCatchUp(clocks.get_time, sim_time, tolerance=0.5, timeout=timeout, on_wait=on_wait,
                        sleep=clocks.sleep, monotonic=clocks.monotonic)


def test_clock_catch_up_waits_for_a_lagging_sim_clock():
    # the node's /clock is 0.58 s behind the frame's stamp (seen in a loaded lock-step run): the
    # frame is judged once the clock caught up, 0.2 wall s later, not rejected as "in the future"
    clocks = FakeClocks(start=46.22, catch_up_to=46.81, lag=0.2)
    told = []
    guard = catch_up(clocks, on_wait=lambda *args: told.append(args))
    now = guard.now_for(46.80)
    assert now == 46.81 and check_stamp(46.80, now) == 46.80
    assert 0.2 <= clocks.wall < 0.21 and guard.waits == 1 and not guard.behind
    (ahead, waited, caught_up), = told
    assert ahead == pytest.approx(0.58) and waited == pytest.approx(clocks.wall) and caught_up


def test_clock_catch_up_gives_up_after_its_timeout_and_then_does_not_wait_again():
    clocks = FakeClocks(start=10.0, catch_up_to=10.0, lag=0.0)     # the clock never reaches 20 s
    guard = catch_up(clocks)
    now = guard.now_for(20.0)
    assert now == 10.0 and 0.5 <= clocks.wall < 0.51 and guard.behind
    with pytest.raises(StampError, match="in the future"):
        check_stamp(20.0, now)
    wall = clocks.wall
    # skewed stamps: one wait, not one each
    assert guard.now_for(20.1) == 10.0 and clocks.wall == wall
    # a stamp within tolerance: waits again
    assert guard.now_for(10.2) == 10.0 and not guard.behind
    assert guard.now_for(20.2) == 10.0 and clocks.wall > wall


def test_clock_catch_up_never_waits_on_wall_time_or_for_a_stamp_within_tolerance():
    clocks = FakeClocks(start=10.0, catch_up_to=11.0, lag=0.1)
    # real skew: rejected
    assert catch_up(clocks, sim_time=False).now_for(11.0) == 10.0 and clocks.wall == 0.0
    guard = catch_up(clocks)
    assert (guard.now_for(10.4) == 10.0 and guard.now_for(float("nan")) == 10.0
            and clocks.wall == 0.0)
    assert guard.waits == 0


def test_a_transform_wait_counts_from_the_stamp_when_the_clock_lags_it():
    # the image (20.6) overtook /clock (20.52): tf2 would give up at 20.62, the held lock-step time
    assert transform_deadline(20.6, 20.52, 0.1) == pytest.approx(20.7)
    # on wall time the stamp lies in the past: tf2's now + timeout
    assert transform_deadline(NOW - 0.05, NOW, 0.1) == pytest.approx(NOW + 0.1)
    assert transform_deadline(5.0, 5.0, 0.0) == 5.0


@pytest.mark.parametrize("args", [(math.nan, 1.0, 0.1), (1.0, math.inf, 0.1), (1.0, 1.0, -0.1),
                                  ("1", 1.0, 0.1)])
def test_a_transform_deadline_of_bad_numbers_is_an_argument_error(args):
    with pytest.raises(ValueError):
        transform_deadline(*args)
