"""followme.ros.sim.gates: the start and second gates hold the simulator's clock until announced."""
import threading
import time

import pytest

from followme.ros.sim.gates import ClockGates

pytestmark = pytest.mark.ros   # imports ROS packages

PARAMS = {"hold_until": "calibrating", "hold_at": 0.5,
          "hold_again_until": ["calibrated", "calibration_failed"], "hold_again_frames": 3,
          "hold_timeout": 30.0, "hold_again_wait": 30.0}


def held(gates, t, announce):
    """Whether ``gates.between_frames(t)`` returned only after another thread sent ``announce``."""
    announced = []

    def later():
        announced.append(True)
        gates.notify(announce)

    threading.Timer(0.2, later).start()
    gates.between_frames(t)
    return bool(announced)


def test_the_start_gate_holds_at_its_time_and_the_second_after_its_frames_until_announced():
    gates = ClockGates(PARAMS)
    gates.between_frames(0.4)                               # before hold_at: nothing to wait for
    # frames before the start gate do not count
    gates.frame()
    assert gates.frames_after_start == 0
    assert held(gates, 0.52, "calibrating")
    assert gates.start.passed and not gates.again.passed
    for _ in range(2):
        gates.frame()
    gates.between_frames(0.8)                               # two frames of three: goes on
    gates.frame()
    assert held(gates, 0.82, "calibration_failed")       # either announcement opens it
    assert gates.again.passed
    gates.between_frames(5.0)                               # each gate holds once


def test_an_announcement_before_the_gate_lets_it_pass_and_without_conditions_there_is_no_gate():
    gates = ClockGates(PARAMS)
    gates.notify("calibrating")
    gates.between_frames(0.6)
    assert gates.start.passed
    none = ClockGates(dict(PARAMS, hold_until="", hold_again_until=[]))
    assert none.start.passed and none.again.passed
    none.between_frames(10.0)


def test_a_gate_whose_announcement_never_comes_lets_the_world_go_on_the_second_a_frame_at_a_time():
    gates = ClockGates(dict(PARAMS, hold_timeout=0.3, hold_again_wait=0.1, hold_again_frames=0))
    start = time.monotonic()
    gates.between_frames(0.6)
    assert gates.start.passed and time.monotonic() - start >= 0.3
    # not announced: one frame goes through ...
    gates.between_frames(0.62)
    assert not gates.again.passed
    gates.again_wait = 30.0
    # ... and the gate holds again until it is
    assert held(gates, 0.72, "calibrated") and gates.again.passed
