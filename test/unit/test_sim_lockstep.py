"""followme.sim.lockstep: the answer window, timeouts, a consumer that goes away and comes back."""
import pytest

from followme.sim.lockstep import DOWN, LIVE, OFF, STARTING, LockStep

PERIOD, STEP = 0.1, 0.02


def book(**kwargs):
    return LockStep(("perception", "gestures"), PERIOD, STEP, **kwargs)


def started(b, now=0.0, t=0.1):
    """Both consumers connected and live after answering the first frame."""
    for name in b.names:
        b.connection(name, True, now)
    b.frame(t, now)
    for name in b.names:
        b.answer(name, t, now)
    assert b.check(now) == (True, [])
    return b


def test_window_takes_the_frame_stamp_and_the_held_clock_but_not_the_previous_frame():
    b = started(book())
    b.frame(0.2, 1.0)
    # image stamp; a reject stamped now()
    assert b.in_window(0.2) and b.in_window(0.2 + STEP)
    # a node whose clock lags two steps
    assert b.in_window(0.2 - 0.04)
    assert not b.in_window(0.1) and not b.in_window(0.1 + STEP)     # answers to the previous frame
    assert not b.in_window(0.2 + 2 * STEP)


def test_frame_is_done_when_every_consumer_answered():
    b = started(book())
    b.frame(0.2, 1.0)
    assert b.check(1.01) == (False, [])
    b.answer("perception", 0.2, 1.05)
    assert b.pending == {"gestures"}
    b.answer("gestures", 0.2 + STEP, 1.06)
    assert b.check(1.06) == (True, [])
    counts = b.summary()["consumers"]
    assert (counts["perception"]["answered"] == 2
            and counts["perception"]["max_wait_s"] == pytest.approx(0.05))


def test_an_in_step_consumer_whose_clock_lags_is_matched_by_order():
    b = started(book())
    b.frame(0.2, 1.0)
    b.answer("perception", 0.2, 1.0)
    # its clock thread is 4.5 steps behind: outside the window
    b.answer("gestures", 0.11, 1.0)
    assert b.check(1.0) == (True, [])
    assert b.consumers["gestures"].answered == 2 and b.consumers["gestures"].stale == 0
    b.answer("gestures", 0.2 + STEP, 1.01)     # a second answer to one frame breaks the step
    assert b.consumers["gestures"].stale == 1 and not b.consumers["gestures"].in_step


def test_after_a_resend_or_a_timeout_only_the_window_counts():
    b = started(book())
    b.frame(0.2, 1.0)
    b.resent()                                  # duplicates of the frame may come
    b.answer("perception", 0.2, 1.1)
    b.answer("gestures", 0.11, 1.1)
    assert b.pending == {"gestures"} and b.consumers["gestures"].stale == 1
    b.answer("gestures", 0.2, 1.2)
    assert b.check(1.2) == (True, [])
    b.frame(0.3, 2.0)
    b.answer("gestures", 0.3, 2.0)
    b.check(7.5)                                # perception timed out
    # its answer to an older frame revives it, not in step
    b.answer("perception", 0.2, 7.6)
    b.frame(0.4, 7.7)
    b.answer("perception", 0.3, 7.8)            # late answer to the frame it timed out on: stale
    assert "perception" in b.pending and b.consumers["perception"].stale == 2


def test_a_live_consumer_that_does_not_answer_times_out_and_is_not_waited_for_until_it_answers():
    b = started(book(timeout=5.0))
    b.frame(0.2, 10.0)
    b.answer("gestures", 0.2, 10.0)
    assert b.check(14.9) == (False, [])
    done, lines = b.check(15.1)
    assert done and "perception did not answer the frame at t = 0.20 s within 5 s" in lines[0]
    assert b.consumers["perception"].state == OFF
    b.frame(0.3, 15.2)                                               # not waited for
    assert b.pending == {"gestures"} and b.consumers["perception"].unwaited == 1
    assert "answers again" in b.answer("perception", 0.2, 15.3)      # its late answer revives it
    b.answer("gestures", 0.3, 15.3)
    assert b.check(15.3)[0]
    b.frame(0.4, 15.4)
    assert b.pending == {"perception", "gestures"}
    assert b.summary()["consumers"]["perception"]["timeouts"] == 1 and not b.healthy()


def test_a_consumer_that_goes_away_is_waited_for_with_resends_until_it_is_back():
    b = started(book(restart_timeout=60.0))
    b.frame(0.2, 1.0)
    b.answer("gestures", 0.2, 1.0)
    assert "went away" in b.connection("perception", False, 1.1)
    assert b.consumers["perception"].state == DOWN and b.needs_resend()
    assert b.check(30.0) == (False, [])                           # far past the per-frame timeout
    b.connection("perception", True, 30.0)                        # respawned, not answering yet
    assert b.answer("perception", 0.0, 30.5) is None              # its clock has not started: stale
    assert b.consumers["perception"].state == DOWN and b.needs_resend()
    assert "is back" in b.answer("perception", 0.2 + STEP, 31.0)  # a reject stamped now(): answered
    assert b.check(31.0) == (True, [])
    assert b.consumers["perception"].restarts == 1 and b.healthy()


def test_a_live_consumer_does_not_time_out_while_another_one_of_the_frame_is_down():
    b = started(book(timeout=5.0, restart_timeout=60.0))     # gestures stands for the follower here
    # perception goes away before answering ...
    b.frame(0.2, 1.0)
    b.connection("perception", False, 1.1)
    # ... the follower waits for it, no timeout
    assert b.check(20.0) == (False, [])
    b.connection("perception", True, 25.0)
    # back: the follower's time runs from here
    b.answer("perception", 0.2, 26.0)
    assert b.check(30.9) == (False, [])
    done, lines = b.check(31.1)
    assert done and "gestures did not answer" in lines[0]
    assert b.consumers["gestures"].timeouts == 1


def test_a_consumer_that_does_not_come_back_is_lost():
    b = started(book(restart_timeout=10.0))
    b.frame(0.2, 1.0)
    b.answer("gestures", 0.2, 1.0)
    b.connection("perception", False, 1.0)
    done, lines = b.check(11.5)
    assert done and "no answer since it went away within 10 s" in lines[0]
    assert b.consumers["perception"].state == OFF and b.consumers["perception"].lost == 1


def test_start_waits_for_every_first_answer_with_resends():
    b = book(restart_timeout=20.0)
    b.frame(0.1, 0.0)
    assert b.pending == {"perception", "gestures"} and b.needs_resend()
    assert b.consumers["perception"].state == STARTING
    b.answer("perception", 0.1, 3.0)
    assert b.consumers["perception"].state == LIVE and b.needs_resend()
    done, lines = b.check(20.5)                                      # the gesture node never came
    assert done and "gestures: no answer its first frame within 20 s" in lines[0]


@pytest.mark.parametrize("kwargs, message", [
    ({"period": 0.02, "step": 0.02}, "period"),
    ({"timeout": 0.0}, "timeout"),
    ({"names": ("a", "a")}, "unique"),
])
def test_bad_arguments(kwargs, message):
    args = dict(names=("a",), period=PERIOD, step=STEP)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        LockStep(**args)
