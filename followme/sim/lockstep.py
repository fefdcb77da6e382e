"""Lock-step bookkeeping: which consumers still owe an answer to the simulator's camera frame
(ROS-free).

A test-harness feature of the simulator, not part of the robot's graph. In lock-step the
simulator publishes a camera frame at simulated time T, steps the world once more (T + dt) and
then holds its clock until every *consumer* has answered that frame, so each simulated second
gets the same number of processed frames however busy the machine is. An answer is a message
with a std_msgs/Header whose stamp lies in the frame's window (T - period + dt, T + 1.5 dt] (the
half step: while it waits the simulator may nudge the clock by a millisecond at a time, see
followme.ros.sim.lockstep):
perception's ``target_status`` (stamped with the image stamp, or with the ROS time on a frame it
rejects) and the gesture node's ``~processed`` (stamped with the ROS time it processed the
landmarks, which the held clock keeps inside the window). A consumer *in step* -- its last answer
was in its frame's window, and no frame was re-sent or timed out since -- has each frame's first
answer taken whatever its stamp (up to T + dt): it answers one message per frame in order, and a
node whose clock thread lags a few steps behind under load stamps it a little early.

Every wait is bounded; :class:`LockStep` says when to stop waiting and keeps the counts that the
scenario reports. A consumer is in one of four states:

``starting``  no answer yet (the scenario's start): waited for up to ``restart_timeout`` from the
              first frame, while the simulator re-sends the frame (its first frames may be lost
              while the connection is made).
``live``      answers frames: each frame is waited for up to ``timeout``. A frame it does not
              answer in time is a *timeout*: the simulation goes on and the consumer turns ``off``.
              That time does not run while another consumer of the frame is starting or down: a
              consumer may answer only after another (follower_node after perception's
              ``target_status``), so a perception respawn is no follower timeout.
``down``      its publisher went away (the process ended: killed, crashed, respawning): waited for
              up to ``restart_timeout`` while the frame is re-sent, so a respawn costs no simulated
              time; it is *lost* (and ``off``) if it is not back by then.
``off``       not waited for (timed out or lost) until it answers again, which makes it ``live``.

Perception drops frames when it is busy (the latest frame wins); in lock-step it never is, since
the next frame comes only after it answered this one. A frame it drops anyway (after a timeout) is
not an answer: it counts as unanswered in the consumer's ``timeouts``, never as consumed.
"""
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

STARTING, LIVE, DOWN, OFF = "starting", "live", "down", "off"
EPS = 1e-6


@dataclass
class Consumer:
    """One consumer's state and counts (see the module docstring)."""

    name: str
    state: str = STARTING
    connected: bool = False
    since: Optional[float] = None     # wall time it became starting / down (its restart clock)
    answered: int = 0                 # frames answered within their window
    stale: int = 0                    # answers outside the current frame's window (late, duplicate)
    unwaited: int = 0                 # frames published while it was off
    timeouts: int = 0                 # frames a live consumer did not answer within timeout
    restarts: int = 0                 # times it went down and came back
    # times it was down or starting for longer than restart_timeout
    lost: int = 0
    max_wait_s: float = 0.0           # longest wall wait for one of its answers
    # wall time it last became live (its timeout counts from then at most)
    live_at: float = 0.0
    # its last answer was in its window, nothing re-sent or timed out since
    in_step: bool = False

    def counts(self) -> Dict[str, object]:
        return {"state": self.state, "answered": self.answered, "stale": self.stale,
                "unwaited": self.unwaited,
                "timeouts": self.timeouts, "restarts": self.restarts, "lost": self.lost,
                "max_wait_s": round(self.max_wait_s, 3)}


@dataclass
class LockStep:
    """The handshake state of one simulator run; times in seconds (stamps simulated,
    ``now`` wall)."""

    names: Tuple[str, ...]
    period: float                     # camera period (simulated s)
    # world step dt (simulated s): the clock waits one step past a frame
    step: float
    timeout: float = 5.0              # wall s a live consumer has for one frame
    restart_timeout: float = 60.0     # wall s for a first answer (start) or a return (down)
    consumers: Dict[str, Consumer] = field(default_factory=dict)
    stamp: Optional[float] = None     # the frame being waited for
    published_at: float = 0.0         # its wall time
    pending: set = field(default_factory=set)
    frames: int = 0
    wait_s: float = 0.0               # wall s spent waiting, all frames
    nudges: int = 0                   # clock nudges while waiting (followme.ros.sim.lockstep)
    blocked_at: float = 0.0           # wall time a pending consumer was last starting or down

    def __post_init__(self):
        if not self.period > self.step > 0:
            raise ValueError(f"period ({self.period!r}) must be > step ({self.step!r}) > 0")
        if not self.timeout > 0 or self.restart_timeout < 0:
            raise ValueError(f"timeout must be > 0 and restart_timeout >= 0, got {self.timeout!r}, "
                             f"{self.restart_timeout!r}")
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"consumer names must be unique, got {list(self.names)}")
        self.consumers = {name: Consumer(name) for name in self.names}

    def in_window(self, stamp: float) -> bool:
        """Whether ``stamp`` answers the current frame."""
        if self.stamp is None:
            return False
        return (self.stamp - self.period + self.step + EPS < stamp
                <= self.stamp + 1.5 * self.step + EPS)

    def frame(self, stamp: float, now: float) -> None:
        """A frame stamped ``stamp`` is about to be published (call before publishing it)."""
        self.stamp, self.published_at = float(stamp), now
        self.frames += 1
        self.pending = set()
        for c in self.consumers.values():
            if c.state == OFF:
                c.unwaited += 1
            else:
                self.pending.add(c.name)
                if c.state == STARTING and c.since is None:
                    c.since = now

    def answer(self, name: str, stamp: float, now: float) -> Optional[str]:
        """``name`` answered with ``stamp``; returns a line to log when its state changed.

        An answer in the frame's window makes the consumer live; one outside it (late, a
        duplicate, or a node whose clock has not started) only revives an ``off`` consumer, so a
        starting or respawning one keeps getting the frame re-sent until it really answers it.
        """
        c = self.consumers[name]
        window = self.in_window(stamp)
        in_step = (c.in_step and self.stamp is not None
                   and stamp <= self.stamp + 1.5 * self.step + EPS)
        if name in self.pending and (window or in_step):
            self.pending.discard(name)
            c.in_step = True
            c.answered += 1
            c.max_wait_s = max(c.max_wait_s, now - self.published_at)
        else:
            c.stale += 1
            c.in_step = False
            if c.state != OFF:
                return None
        previous, c.state, c.since, c.live_at = c.state, LIVE, None, now
        if previous in (STARTING, DOWN):
            self.blocked_at = now         # the others' time for this frame runs from its return
        if previous == DOWN:
            c.restarts += 1
            return f"{name} is back: lock-step again"
        if previous == OFF:
            return f"{name} answers again: lock-step again"
        if previous == STARTING:
            return f"{name} answered its first frame"
        return None

    def connection(self, name: str, connected: bool, now: float) -> Optional[str]:
        """Whether ``name``'s publisher is connected now;
        returns a line to log when it went away."""
        c = self.consumers[name]
        was, c.connected = c.connected, connected
        if was and not connected:
            c.in_step = False                   # a new process starts out of step
        if was and not connected and c.state == LIVE:
            c.state, c.since = DOWN, now
            return (f"{name} went away: the clock waits up to {self.restart_timeout:g} s for it "
                    "to come back (a respawn costs no simulated time)")
        return None

    def check(self, now: float) -> Tuple[bool, List[str]]:
        """(whether nobody is pending any more, lines to log) after applying
        the timeouts at ``now``."""
        lines = []
        # the live ones' timeouts wait for the starting / down ones
        if self.needs_resend():
            self.blocked_at = now
        for name in sorted(self.pending):
            c = self.consumers[name]
            if (c.state == LIVE
                    and now - max(self.published_at, c.live_at, self.blocked_at) > self.timeout):
                c.timeouts += 1
                c.in_step = False
                c.state = OFF
                self.pending.discard(name)
                lines.append(f"{name} did not answer the frame at t = {self.stamp:.2f} s within "
                             f"{self.timeout:g} s: the simulation goes on without waiting for it "
                             "until it answers again")
            elif c.state in (STARTING, DOWN) and now - c.since > self.restart_timeout:
                c.lost += 1
                what = "its first frame" if c.state == STARTING else "since it went away"
                c.state, c.since = OFF, None
                self.pending.discard(name)
                lines.append(f"{name}: no answer {what} within {self.restart_timeout:g} s: "
                             "the simulation goes on without waiting for it until it answers")
        return not self.pending, lines

    def resent(self) -> None:
        """The frame was published again: duplicate answers may follow, match by window only."""
        for c in self.consumers.values():
            c.in_step = False

    def needs_resend(self) -> bool:
        """Whether a pending consumer may have missed the frame (starting or down): re-send it."""
        return any(self.consumers[name].state in (STARTING, DOWN) for name in self.pending)

    def respawning(self) -> bool:
        """Whether a pending consumer went away (a new process, with no tf or clock history yet)."""
        return any(self.consumers[name].state == DOWN for name in self.pending)

    def healthy(self) -> bool:
        """No timeout, no lost consumer, and every consumer live."""
        return all(c.state == LIVE and not c.timeouts and not c.lost
                   for c in self.consumers.values())

    def summary(self) -> Dict[str, object]:
        """JSON-ready counts: frames, wall s waited, per consumer (see :class:`Consumer`)."""
        return {"mode": "lockstep", "frames": self.frames, "wait_s": round(self.wait_s, 2),
                "nudges": self.nudges,
                "consumers": {name: c.counts() for name, c in self.consumers.items()}}
