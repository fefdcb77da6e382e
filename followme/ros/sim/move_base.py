"""MoveBaseStandIn: a test double for move_base + AMCL, driven by the simulator's clock.

It serves ``move_base`` (move_base_msgs/MoveBaseAction) with move_base's semantics, so the
follower talks to it exactly as to the real navigation stack, but it is not move_base: the
localisation is perfect (the simulator's true pose plays AMCL), the costmap is the scenario's
map inflated by the robot radius plus a disc around every person (the target included: nobody
is driven through), and the local planner is :class:`followme.sim.navigator.Navigator`'s pure
pursuit.

* A goal must be in the map frame; any other frame is aborted with a message saying so.
* A new goal preempts the current one (the old goal ends PREEMPTED); a cancel stops the base and
  ends the goal PREEMPTED.
* No path (goal in a wall or a person, or enclosed), at once or for ``blocked_timeout`` while
  driving: ABORTED with the planner's reason.
* Feedback: the base pose in the map frame, once per ``feedback_every`` steps.
* Like move_base, it publishes ``<name>/current_goal`` (geometry_msgs/PoseStamped, latched: each
  accepted goal) and its global plan on ``<name>/NavfnROS/plan`` (nav_msgs/Path, navfn's topic:
  each new plan; an empty path when the goal ends), so rviz shows the same displays as on a robot.
* Fault injection (scenario tests): for each time of ``abort_at``, the first goal active at or
  after it is ABORTED ("injected fault").
* :meth:`received`: how many goal and cancel messages each node sent have been taken in (the
  lock-step waits for the follower's, followme.ros.sim.lockstep;
  followme.ros.sim.goal_counter).

There is no execute thread: :meth:`step` is called by the simulator once per world step, so
goal handling is deterministic in simulated time. In lock-step the step right after a camera
frame (before the clock holds for its answers) takes no new goal or cancel (``intake`` false):
a fast consumer's goals for that frame would otherwise act one step earlier than a slow one's,
and a loaded machine would run the scenario differently.
"""

import actionlib
import rospy
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseFeedback, MoveBaseResult
from nav_msgs.msg import Path

from followme.ros.conversions import quaternion_yaw, yaw_quaternion
from followme.ros.sim.goal_counter import GoalMessageCounter
from followme.sim.navigator import ABORTED, SUCCEEDED


class MoveBaseStandIn:
    """The ``move_base`` action server of the simulator (see the module docstring)."""

    def __init__(self, navigator, map_frame, name="move_base", feedback_every=5, abort_at=()):
        self.navigator = navigator
        self.map_frame = map_frame
        self.feedback_every = int(feedback_every)
        self.goal = None                  # (x, y, yaw) of the active goal
        # world t of the step that took the last goal (ground truth)
        self.taken_at = None
        self.steps = 0
        self.abort_at = sorted(abort_at)  # injected faults still to come
        self.server = actionlib.SimpleActionServer(name, MoveBaseAction, auto_start=False)
        self.goal_pub = rospy.Publisher(name + "/current_goal", PoseStamped, queue_size=1,
                                        latch=True)
        self.plan_pub = rospy.Publisher(name + "/NavfnROS/plan", Path, queue_size=1, latch=True)
        self._plan = None                 # the navigator's path last published
        self.server.start()
        self._counter = GoalMessageCounter(name)

    def received(self, caller):
        """Goal and cancel messages from node ``caller`` the server has taken in."""
        return self._counter.received(caller)

    def step(self, t, pose, people, stamp, intake=True):
        """One world step: take new goals / cancels (with ``intake``), drive; returns (v, w), or
        None when idle."""
        self.steps += 1
        if intake and self.server.is_new_goal_available():
            self._accept(t, pose, people)
        elif intake and self.server.is_active() and self.server.is_preempt_requested():
            self.navigator.cancel()
            self.goal = None
            self.server.set_preempted(MoveBaseResult(), "goal cancelled")
            return 0.0, 0.0
        self._publish_plan(stamp)
        if self.goal is None or not self.server.is_active():
            return None
        if self.abort_at and t >= self.abort_at[0]:
            self.abort_at.pop(0)
            self.navigator.cancel()
            self.goal = None
            self.server.set_aborted(MoveBaseResult(), "injected fault (abort_goals_at)")
            return 0.0, 0.0
        v, w, state, message = self.navigator.step(t, pose, people)
        if state == SUCCEEDED:
            self.goal = None
            self.server.set_succeeded(MoveBaseResult(), message)
        elif state == ABORTED:
            self.goal = None
            self.server.set_aborted(MoveBaseResult(), message)
        elif self.steps % self.feedback_every == 0:
            feedback = MoveBaseFeedback()
            feedback.base_position = PoseStamped()
            feedback.base_position.header.stamp = stamp
            feedback.base_position.header.frame_id = self.map_frame
            (feedback.base_position.pose.position.x,
             feedback.base_position.pose.position.y) = pose[:2]
            feedback.base_position.pose.orientation = yaw_quaternion(pose[2])
            self.server.publish_feedback(feedback)
        return v, w

    def _publish_plan(self, stamp):
        """The navigator's path when it changed (a new plan, a replan, or none: an empty Path)."""
        path = self.navigator.path if self.goal is not None else None
        if path is self._plan:
            return
        self._plan = path
        msg = Path()
        msg.header.stamp, msg.header.frame_id = stamp, self.map_frame
        for x, y in ([] if path is None else path):
            pose = PoseStamped()
            pose.header = msg.header
            pose.pose.position.x, pose.pose.position.y = float(x), float(y)
            pose.pose.orientation.w = 1.0
            msg.poses.append(pose)
        self.plan_pub.publish(msg)

    def _accept(self, t, pose, people):
        goal = self.server.accept_new_goal()
        self.taken_at = round(t, 6)
        self.goal = None
        self.navigator.cancel()
        frame = goal.target_pose.header.frame_id.lstrip("/")
        if frame != self.map_frame:
            self.server.set_aborted(MoveBaseResult(),
                                    f"goal frame {frame!r} is not the map frame "
                                    f"{self.map_frame!r}: the move_base stand-in takes goals in "
                                    f"{self.map_frame!r} only")
            return
        self.goal_pub.publish(goal.target_pose)
        p = goal.target_pose.pose
        xyyaw = (p.position.x, p.position.y, quaternion_yaw(p.orientation))
        reason = self.navigator.start(xyyaw, t, pose, people)
        if reason:
            self.server.set_aborted(MoveBaseResult(), reason)
        else:
            self.goal = xyyaw
