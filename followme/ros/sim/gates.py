"""ClockGates: the simulator's clock stops at fixed points of a scenario until the director
announces something.

A test-harness feature (sim_node only). The director's announcements come from calls whose wall
duration depends on how busy the machine is; a gate makes them happen at the same simulated time
in every run:

* the start gate (``~hold_until`` at ``~hold_at``): the clock stops at ``hold_at`` (0.46 s in
  scenario.launch, between two frames, just after the director's calibrate call at 0.45 s) until
  the director says ``calibrating`` (its call reached perception), so the calibration's first frame
  is the next one (0.5 s) in every run;
* the second gate (``~hold_again_until`` after ``~hold_again_frames``): once that many frames were
  published after the start gate (scenario.launch: the calibration's samples), the clock stops
  between frames until one of
  these announcements (``calibrated``, ``calibration_failed``): perception computes the profile and
  the director announces it while no simulated time passes, so what is scripted ``after:
  calibrated`` (the follow gesture) starts at the same simulated time in every run. It waits at
  most ``~hold_again_wait`` wall seconds between two frames and lets the next frame through when
  the announcement has not come (a calibration that needs more frames), until it comes.

The start gate waits at most ``~hold_timeout`` wall seconds (then the world goes on, with a
warning); each gate is passed once. A gate holds only between frames (never while a frame's
answers are due).
"""
import threading
import time

import rospy


class Gate:
    """One gate: the announcements that open it, whether it was passed."""

    def __init__(self, name, conditions):
        self.name = name
        self.conditions = tuple(c for c in conditions if c)
        self.opened = threading.Event()
        self.passed = not self.conditions

    def hold(self, t, timeout, until_open=False):
        """Block until an announcement opened the gate, at most ``timeout`` wall s; the gate is
        passed then (``until_open``: only once it opened)."""
        what = " or ".join(self.conditions)
        rospy.loginfo("sim_node: t %.2f s: %s: holding the clock until %s (at most %g s)",
                      t, self.name, what, timeout)
        deadline = time.monotonic() + timeout
        while not rospy.is_shutdown() and not self.opened.wait(0.01):
            if time.monotonic() > deadline:
                rospy.logwarn("sim_node: no %s within %g s at the %s: the world goes on%s",
                              what, timeout, self.name, " for a frame" if until_open else "")
                break
        self.passed = self.opened.is_set() or not until_open


class ClockGates:
    """The start gate and the second gate of sim_node (see the module docstring)."""

    def __init__(self, params):
        self.start = Gate("start gate", (params["hold_until"],))
        self.again = Gate("second gate", params["hold_again_until"])
        self.at = params["hold_at"]
        self.again_frames = params["hold_again_frames"]
        self.timeout = params["hold_timeout"]
        self.again_wait = params["hold_again_wait"]
        self.frames_after_start = 0

    def notify(self, condition):
        """A director announcement (its condition name) arrived."""
        for gate in (self.start, self.again):
            if condition in gate.conditions:
                gate.opened.set()

    def frame(self):
        """A frame was published."""
        if self.start.passed:
            self.frames_after_start += 1

    def between_frames(self, t):
        """No frame's answers are due at simulated time ``t``: hold at a gate that is due."""
        if not self.start.passed and t >= self.at - 1e-9:
            self.start.hold(t, self.timeout)
        elif (self.start.passed and not self.again.passed
              and self.frames_after_start >= self.again_frames):
            self.again.hold(t, self.again_wait, until_open=True)
