"""ExternalNavigation: the simulator's side of a real move_base and AMCL (launch/navigation.launch).

With ``~navigation: external`` the simulator is the robot base only: it executes ``cmd_vel``,
publishes odometry, tf odom -> base_link, the scan and the map; AMCL publishes map -> odom from
the scan, and move_base serves the action. This object stands where
:class:`followme.ros.sim.move_base.MoveBaseStandIn` stands in sim_node:

* :meth:`step` returns None: the base executes the latest ``cmd_vel`` (sim_node's
  ``~cmd_vel_timeout``);
* :meth:`received`: the lock-step's count of the goal and cancel messages each node sent
  (:class:`followme.ros.sim.goal_counter.GoalMessageCounter` beside move_base's own subscriber);
* ``goal`` / ``taken_at``: the last goal sent to move_base, until its result or a cancel (the
  ground truth's ``goal``);
* :meth:`publish_initial_pose`: the scenario's start pose on ``initialpose``
  (geometry_msgs/PoseWithCovarianceStamped, map frame, latched): where AMCL starts.
"""
import math
import time

import rospy
from geometry_msgs.msg import PoseWithCovarianceStamped
from move_base_msgs.msg import MoveBaseActionResult

from followme.ros.conversions import quaternion_yaw, yaw_quaternion
from followme.ros.sim.goal_counter import GoalMessageCounter

INITIAL_STD_XY = 0.1      # m, the initial pose's standard deviation (the scenario's start is known)
INITIAL_STD_YAW = 0.1     # rad


class ExternalNavigation:
    """The real navigation stack seen from the simulator (see the module docstring)."""

    def __init__(self, map_frame, clock, action="move_base", initial_pose_topic="initialpose",
                 on_goal=None, on_idle=None):
        self.map_frame = map_frame
        self._clock = clock                    # () -> the world's t
        # called (no arguments) when a goal arrives / when the goal ended or was cancelled
        self._hooks = {"goal": on_goal, "idle": on_idle}
        self.goal = None                       # (x, y, yaw) of the goal move_base pursues
        self.taken_at = None                   # world t at which it arrived
        self._goal_id = None
        self._counter = GoalMessageCounter(action, on_goal=self._on_goal,
                                           on_cancel=self._on_cancel)
        rospy.Subscriber(action + "/result", MoveBaseActionResult, self._on_result)
        self._pose_pub = rospy.Publisher(initial_pose_topic, PoseWithCovarianceStamped,
                                         queue_size=1, latch=True)

    def _on_goal(self, msg):
        p = msg.goal.target_pose.pose
        self.goal = (p.position.x, p.position.y, quaternion_yaw(p.orientation))
        self._goal_id = msg.goal_id.id
        self.taken_at = round(self._clock(), 6)
        self._call("goal")

    def _on_cancel(self, msg):
        if not msg.id or msg.id == self._goal_id:
            self.goal = self._goal_id = None
            self._call("idle")

    def _on_result(self, msg):
        if msg.status.goal_id.id == self._goal_id:
            self.goal = self._goal_id = None
            self._call("idle")

    def _call(self, hook):
        if self._hooks[hook] is not None:
            self._hooks[hook]()

    def received(self, caller):
        """Goal and cancel messages from node ``caller`` that reached the navigation's topics."""
        return self._counter.received(caller)

    def step(self, t, pose, people, stamp, intake=True):
        """Nothing to do in the world's step: move_base drives through ``cmd_vel``."""
        return None

    def publish_initial_pose(self, pose, stamp, wait=30.0):
        """The start ``pose`` (x, y, yaw) for AMCL; waits up to ``wait`` wall s for a subscriber
        (AMCL), so it starts from the scenario's pose before the first scan."""
        msg = PoseWithCovarianceStamped()
        msg.header.stamp, msg.header.frame_id = stamp, self.map_frame
        msg.pose.pose.position.x, msg.pose.pose.position.y = pose[0], pose[1]
        msg.pose.pose.orientation = yaw_quaternion(pose[2])
        msg.pose.covariance[0] = msg.pose.covariance[7] = INITIAL_STD_XY ** 2
        msg.pose.covariance[35] = INITIAL_STD_YAW ** 2
        start = time.monotonic()
        while self._pose_pub.get_num_connections() == 0 and time.monotonic() - start < wait:
            if rospy.is_shutdown():
                return False
            time.sleep(0.05)
        connected = self._pose_pub.get_num_connections() > 0
        self._pose_pub.publish(msg)
        if connected:
            rospy.loginfo("sim_node: initial pose (%.2f, %.2f, %.0f deg) sent to AMCL", pose[0],
                          pose[1], math.degrees(pose[2]))
        else:
            rospy.logwarn("sim_node: nobody subscribes %s after %.0f s (is AMCL running?); the "
                          "initial pose is latched there for it", self._pose_pub.resolved_name,
                          wait)
        return connected

