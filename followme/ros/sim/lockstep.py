"""LockStepHandshake: the simulator's clock waits for its consumers' answers (test harness only).

The ROS side of :class:`followme.sim.lockstep.LockStep`: one ``rospy.AnyMsg`` subscriber per
answer topic (any message type whose first field is a std_msgs/Header, or a Header itself; the
type is read from the connection), the connection state of each from the subscriber's connection
count, and a bounded wait that re-sends the frame while a consumer is starting or respawning.
A consumer that sleeps in simulated time while the clock is held would sleep for ever: tf2's
lookup at the image stamp polls with ``rospy.sleep`` when the image overtook its transform on the
way (perception localises first thing). So when an answer is ``NUDGE_AFTER_S`` late the clock is
nudged forward by ``NUDGE_S`` every ``NUDGE_PERIOD_S``, at most half a world step in all: the
sleeper wakes, finds the transform and answers; the world itself does not move.
A *goal sender* (``goal_senders``: follower_node's ``follower/processed``) puts in its answer's
Header.seq how many move_base goal and cancel messages it has sent; they travel on other
connections than the answer, so the answer counts only once the move_base stand-in has taken in
that many from its node (``received``): the goals of a frame's step act at the same world step in
every run.
What happens is logged on rosout (a consumer that times out, goes away, comes back) and counted
for the ground truth and /diagnostics. Not part of the robot's graph: only sim_node uses it.
"""
import functools
import threading
import time

import rospy
from roslib.message import get_message_class

from followme.sim.lockstep import LockStep

POLL_S = 0.005          # wall s between checks of timeouts and connections while waiting
NUDGE_AFTER_S = 1.0     # wall s without every answer before the first clock nudge
NUDGE_PERIOD_S = 0.25   # wall s between nudges
NUDGE_S = 0.001         # simulated s per nudge (tf2's can_transform polls every timeout / 100)


class LockStepHandshake:
    """Answers on ``topics`` (resolved in the caller's namespace) gate the simulator's clock."""

    def __init__(self, topics, period, step, timeout, restart_timeout, resend_period,
                 goal_senders=(), received=None):
        self.topics = [rospy.resolve_name(t) for t in topics]
        self.goal_senders = {rospy.resolve_name(t) for t in goal_senders}
        self.received = received          # caller id -> goal / cancel messages the stand-in took in
        # (topic, stamp, caller, messages) answers waiting for their goals
        self.deferred = []
        self.book = LockStep(tuple(self.topics), period, step, timeout, restart_timeout)
        self.resend_period = float(resend_period)
        self.cond = threading.Condition()
        self.classes = {}
        self.subscribers = {t: rospy.Subscriber(t, rospy.AnyMsg,
                                                functools.partial(self._on_answer, t),
                                                queue_size=50) for t in self.topics}

    def _header_of(self, topic, raw):
        cls = self.classes.get(topic)
        if cls is None:
            type_name = raw._connection_header.get("type", "")
            cls = get_message_class(type_name)
            if cls is None or not (type_name == "std_msgs/Header"
                                   or cls._slot_types[:1] == ["std_msgs/Header"]):
                rospy.logwarn_throttle(10.0, f"sim_node: lock-step answer topic {topic} carries "
                                       f"{type_name!r}, which has no std_msgs/Header first: "
                                       "ignored")
                return None
            self.classes[topic] = cls
        msg = cls().deserialize(raw._buff)
        return msg if cls._type == "std_msgs/Header" else getattr(msg, cls.__slots__[0])

    def _on_answer(self, topic, raw):
        header = self._header_of(topic, raw)
        if header is None:
            return
        with self.cond:
            if topic in self.goal_senders and self.received is not None and header.seq > 0:
                self.deferred.append((topic, header.stamp.to_sec(),
                                      raw._connection_header.get("callerid", ""), header.seq))
                self._take_deferred()
            else:
                self._take(topic, header.stamp.to_sec())
            self.cond.notify_all()

    def _take(self, topic, stamp):
        line = self.book.answer(topic, stamp, time.monotonic())
        if line:
            rospy.loginfo(f"sim_node: lock-step: {line}")

    def _take_deferred(self):
        """Book the deferred answers whose goal and cancel messages have all arrived
        (under cond)."""
        waiting = []
        for entry in self.deferred:
            topic, stamp, caller, messages = entry
            if self.received(caller) >= messages:
                self._take(topic, stamp)
            else:
                waiting.append(entry)
        self.deferred = waiting

    def frame(self, stamp):
        """Call before publishing the frame stamped ``stamp`` (a rospy.Time)."""
        with self.cond:
            self.book.frame(stamp.to_sec(), time.monotonic())

    def wait(self, resend, nudge):
        """Block until every consumer answered the frame or its bound passed; ``resend(respawning)``
        re-publishes the frame while a consumer is starting or (``respawning`` true) respawning;
        ``nudge(seconds)`` moves the clock that far past the step (at most half a step)."""
        start = last_resend = last_nudge = time.monotonic()
        nudged = 0.0
        with self.cond:
            while not rospy.is_shutdown():
                now = time.monotonic()
                if self.deferred:
                    self._take_deferred()
                lines = [self.book.connection(t, s.get_num_connections() > 0, now)
                         for t, s in self.subscribers.items()]
                done, more = self.book.check(now)
                for line in [x for x in lines if x] + more:
                    rospy.logwarn(f"sim_node: lock-step: {line}")
                if done:
                    break
                if (now - start >= NUDGE_AFTER_S and now - last_nudge >= NUDGE_PERIOD_S
                        and nudged + NUDGE_S <= 0.5 * self.book.step + 1e-9):
                    last_nudge, nudged = now, nudged + NUDGE_S
                    self.book.nudges += 1
                    nudge(nudged)
                if self.book.needs_resend() and now - last_resend >= self.resend_period:
                    last_resend = now
                    self.book.resent()
                    resend(self.book.respawning())
                self.cond.wait(POLL_S)
            self.book.wait_s += time.monotonic() - start

    def summary(self):
        with self.cond:
            return self.book.summary()

    def healthy(self):
        with self.cond:
            return self.book.healthy()
