"""CmdVelGate: the world steps at which the lock-step waits for the navigation's velocity command.

With a real move_base in the loop (``~navigation: external``) the base executes move_base's
``cmd_vel``. move_base's controller runs on the simulated clock at its controller frequency, and
sends one command per cycle once the clock passed the cycle's deadline; how soon it arrives in wall
time depends on how busy the machine is. So that a busy machine does not change the run, the
clock waits at the steps a command is due until it came (or a bound passed):

* a command that arrives while the world is at time t makes the next one due at t + period
  (move_base's deadlines are period apart; a multiple of the world's step);
* a new goal makes the next due cycle uncertain: move_base takes the goal in it and plans, and
  sends a command only when the plan is ready at once, so that cycle gets a short wait;
* a cycle without a command (planning, a recovery that holds the loop) is counted as missed;
  after ``max_misses`` in a row, nothing is due until the next command arrives;
* ``idle``: the goal ended, move_base's loop stopped; nothing is due.

ROS-free: the simulator calls it with the world's time (s) and does the waiting.
"""
import math
from typing import Optional

FULL = "full"
SHORT = "short"


class CmdVelGate:
    """When a velocity command is due (see the module docstring); counts what the waits got."""

    def __init__(self, period: float, dt: float, max_misses: int = 2):
        if not (math.isfinite(period) and period > 0 and math.isfinite(dt) and dt > 0):
            raise ValueError(f"period and dt must be > 0, got {period!r}, {dt!r}")
        steps = period / dt
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise ValueError(f"the command period {period!r} s must be a whole multiple of the "
                             f"world step {dt!r} s")
        self.period, self.dt, self.max_misses = float(period), float(dt), int(max_misses)
        self.due: Optional[float] = None      # world t at which the next command is due
        self.last: Optional[float] = None     # world t of the last command
        self.new_goal = False
        self.misses = 0
        self.counts = {"waits": 0, "answered": 0, "missed": 0}

    def command(self, t: float) -> None:
        """A command arrived while the world was at ``t``."""
        self.last, self.due, self.misses, self.new_goal = t, t + self.period, 0, False

    def goal(self) -> None:
        """A new goal arrived: the next due cycle takes it (and may send nothing)."""
        if self.due is not None:
            self.new_goal = True

    def idle(self) -> None:
        """The navigation has no goal: its control loop sends nothing more."""
        self.due, self.new_goal, self.misses = None, False, 0

    def wait_at(self, t: float) -> Optional[str]:
        """FULL or SHORT when the step at ``t`` waits for a command, None when it does not."""
        if self.due is None or t < self.due - self.dt / 2 or self.answered(t):
            return None
        self.counts["waits"] += 1
        return SHORT if self.new_goal else FULL

    def answered(self, t: float) -> bool:
        """True when a command arrived at ``t``."""
        return self.last is not None and abs(self.last - t) < self.dt / 2

    def done(self, t: float) -> None:
        """The wait at ``t`` ended: answered, or missed (the next cycle is due a period later)."""
        if self.answered(t):
            self.counts["answered"] += 1
            return
        self.counts["missed"] += 1
        self.new_goal = False
        self.misses += 1
        if self.misses > self.max_misses:
            self.due = None
            return
        while self.due < t + self.dt / 2:
            self.due += self.period
