"""A move_base client that survives an absent server and retries failed goals with back-off.

Wraps ``actionlib.SimpleActionClient(ns, move_base_msgs/MoveBaseAction)``:

- the server may be absent: :meth:`MoveBaseClient.poll` keeps checking, and the wanted goal is
  sent as soon as it connects (a goal published to nobody would be lost silently);
- each new goal preempts the previous one (actionlib's single-goal policy of move_base);
- an ABORTED or REJECTED goal is reported and sent again after a back-off that doubles from
  ``backoff_initial`` up to ``backoff_max``; goals asked for during a back-off wait for it, and
  the newest is the one retried; a SUCCEEDED goal or a cancel resets the back-off;
- feedback (move_base's ``base_position``) and results are kept for diagnostics;
- a goal with a non-finite number is refused with a ValueError before anything is sent;
- the connection checks never wait on the ROS clock: actionlib's ``wait_for_server`` times out
  in ROS time, which stands still while a simulator holds its clock (or Gazebo is paused), so a
  check is one pass of its test (a timeout already past) and the start-up wait is in wall time.
"""
import math
import threading
import time

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal

from followme.ros.conversions import yaw_quaternion

_STATE_NAMES = {value: name for name, value in vars(GoalStatus).items()
                if name.isupper() and isinstance(value, int)}
_WAIT_STEP_S = 0.05


def make_goal(x, y, yaw, frame_id, stamp):
    """A MoveBaseGoal at ``(x, y)`` with heading ``yaw`` in ``frame_id``."""
    goal = MoveBaseGoal()
    pose = goal.target_pose
    pose.header.frame_id = frame_id
    pose.header.stamp = stamp
    pose.pose.position.x = x
    pose.pose.position.y = y
    pose.pose.orientation = yaw_quaternion(yaw)
    return goal


class MoveBaseClient:
    """Sends, cancels and retries move_base goals in ``frame_id``; call :meth:`poll` often."""

    def __init__(self, action_ns, frame_id, backoff_initial, backoff_max):
        if backoff_initial <= 0 or backoff_max < backoff_initial:
            raise ValueError(f"need 0 < backoff_initial <= backoff_max, got {backoff_initial!r}, "
                             f"{backoff_max!r}")
        self.action_ns = action_ns
        self.frame_id = frame_id
        self.backoff_initial = float(backoff_initial)
        self.backoff_max = float(backoff_max)
        self.connected = False
        self.failures = 0
        self.last_goal = None
        self.last_result = "none"
        self.last_feedback = None
        self._client = actionlib.SimpleActionClient(action_ns, MoveBaseAction)
        self._lock = threading.Lock()
        self._wanted = None          # (x, y, yaw) the server should be pursuing
        self._with_server = False    # _wanted has been sent and not failed since
        self._retry_at = None        # time (s) before which nothing is sent
        self._sent_id = 0            # numbers the sent goals; callbacks of older ones are ignored

    def wait_for_server(self, timeout):
        """Block at most ``timeout`` wall seconds for the server; returns whether it is
        connected."""
        deadline = time.monotonic() + timeout
        while True:
            self.connected = self._server_ready()
            if self.connected or time.monotonic() >= deadline or rospy.is_shutdown():
                return self.connected
            time.sleep(_WAIT_STEP_S)

    def _server_ready(self):
        """One pass of actionlib's connection test: ``wait_for_server`` with a timeout that is
        already past (it tests, then sees the time is up). False before a simulated clock's
        first tick (no time to be past yet)."""
        now = rospy.get_rostime()
        if now.is_zero():
            return False
        return self._client.wait_for_server(-rospy.Duration(min(1.0, now.to_sec())))

    def send(self, x, y, yaw, now):
        """Ask for a goal (preempting the current one); sent now unless absent or backing off.

        A goal with a non-finite number is a ValueError and never reaches move_base (an overflow
        in the caller's geometry must not become a goal at (nan, nan)).
        """
        goal = (float(x), float(y), float(yaw))
        if not all(math.isfinite(v) for v in goal):
            raise ValueError(f"refusing a move_base goal that is not finite: {goal}")
        with self._lock:
            self._wanted = goal
            self._with_server = False
        self.poll(now)

    def cancel(self):
        """Cancel the current goal and any pending retry."""
        with self._lock:
            had_goal = self._wanted is not None or self._with_server
            self._wanted = None
            self._with_server = False
            self._retry_at = None
            self.failures = 0
        if had_goal and self.connected:
            self._client.cancel_goal()

    @property
    def retry_at(self):
        """When a retry after a failure is due (seconds), or None."""
        return self._retry_at

    def poll(self, now):
        """Check the connection and send the wanted goal when it is due."""
        was_connected = self.connected
        self.connected = self._server_ready()
        if self.connected != was_connected:
            (rospy.loginfo if self.connected else rospy.logwarn)(
                "move_base action server '%s' %s", rospy.resolve_name(self.action_ns),
                "connected" if self.connected else "lost: goals are held until it is back")
            with self._lock:
                self._with_server = False
        if not self.connected:
            return
        with self._lock:
            if self._wanted is None or self._with_server:
                return
            if self._retry_at is not None and now < self._retry_at:
                return
            self._retry_at = None
            self._with_server = True
            x, y, yaw = self._wanted
            self.last_goal = self._wanted
            self._sent_id += 1
            sent_id = self._sent_id
        self._client.send_goal(make_goal(x, y, yaw, self.frame_id, rospy.Time.now()),
                               done_cb=lambda state, result: self._on_done(sent_id, state),
                               feedback_cb=self._on_feedback)
        rospy.logdebug("move_base goal (%.2f, %.2f, yaw %.2f) in %s", x, y, yaw, self.frame_id)

    def _on_feedback(self, feedback):
        position = feedback.base_position.pose.position
        self.last_feedback = (position.x, position.y)

    def _on_done(self, sent_id, state):
        name = _STATE_NAMES.get(state, str(state))
        with self._lock:
            if sent_id != self._sent_id:
                return
            self.last_result = name
            if not self._with_server:        # cancelled, or a newer goal waits to be sent
                return
            if state in (GoalStatus.ABORTED, GoalStatus.REJECTED):
                self.failures += 1
                backoff = min(self.backoff_max,
                              self.backoff_initial * 2.0 ** (self.failures - 1))
                self._retry_at = rospy.get_time() + backoff
                self._with_server = False
                rospy.logwarn("move_base %s the goal %s (%s; failure %d): retrying in %.1f s",
                              name, self._format(self._wanted), self._client.get_goal_status_text(),
                              self.failures, backoff)
            elif state == GoalStatus.SUCCEEDED:
                self.failures = 0
                self._wanted = None
                self._with_server = False
                rospy.loginfo("move_base reached the goal")

    @staticmethod
    def _format(goal):
        return "none" if goal is None else "({:.2f}, {:.2f}, yaw {:.2f})".format(*goal)
