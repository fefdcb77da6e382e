"""GoalMessageCounter: how many move_base goal and cancel messages each node sent have arrived.

The lock-step (followme.ros.sim.lockstep) books a goal sender's answer to a frame only once the
goals and cancels of that frame's step reached the navigation: a second subscriber on the action's
``goal`` and ``cancel`` topics counts them per caller id (rospy calls it in its receive thread,
after the action server's own subscriber of the same process, or beside move_base's own).
"""
import threading

import rospy
from actionlib_msgs.msg import GoalID
from move_base_msgs.msg import MoveBaseActionGoal


class GoalMessageCounter:
    """Counts ``<action>/goal`` and ``<action>/cancel`` messages per sending node."""

    def __init__(self, action="move_base", on_goal=None, on_cancel=None):
        self._received = {}               # caller id -> goal and cancel messages taken in
        self._lock = threading.Lock()
        self._on_goal, self._on_cancel = on_goal, on_cancel
        rospy.Subscriber(action + "/goal", MoveBaseActionGoal, self._goal)
        rospy.Subscriber(action + "/cancel", GoalID, self._cancel)

    def _count(self, msg):
        caller = getattr(msg, "_connection_header", {}).get("callerid", "")
        with self._lock:
            self._received[caller] = self._received.get(caller, 0) + 1

    def _goal(self, msg):
        if self._on_goal is not None:
            self._on_goal(msg)
        self._count(msg)

    def _cancel(self, msg):
        if self._on_cancel is not None:
            self._on_cancel(msg)
        self._count(msg)

    def received(self, caller):
        """Goal and cancel messages from node ``caller`` taken in so far."""
        with self._lock:
            return self._received.get(caller, 0)
