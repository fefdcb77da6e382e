#!/usr/bin/env python3
"""A small move_base stand-in for rostests: a real actionlib MoveBaseAction server.

Every goal it receives is republished on ``~received`` (geometry_msgs/PoseStamped, the goal's
target_pose). A goal stays active (feedback at 10 Hz: the base "is" at the goal) until it is
preempted or cancelled, or until ``~goal_duration`` seconds pass (then it succeeds).

Services:
    ~abort_next (std_srvs/Trigger): the next goal is aborted at once.
    ~start (std_srvs/Trigger): starts the action server when ``~start_on_request`` is true.
Parameters:
    ~start_on_request (bool, false): stay absent (no action server) until ``~start`` is called.
    ~goal_duration (float, 60 s).
"""
import threading

import actionlib
import rospy
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseFeedback
from std_srvs.srv import Trigger, TriggerResponse


class FakeMoveBase:
    def __init__(self):
        self.goal_duration = float(rospy.get_param("~goal_duration", 60.0))
        self.received_pub = rospy.Publisher("~received", PoseStamped, queue_size=20)
        self.aborts = 0
        self.lock = threading.Lock()
        self.server = None
        rospy.Service("~abort_next", Trigger, self.on_abort_next)
        rospy.Service("~start", Trigger, self.on_start)
        if not rospy.get_param("~start_on_request", False):
            self.start()

    def start(self):
        if self.server is None:
            self.server = actionlib.SimpleActionServer("move_base", MoveBaseAction, self.execute,
                                                       auto_start=False)
            self.server.start()
            rospy.loginfo("fake_move_base: action server started")

    def on_start(self, _request):
        self.start()
        return TriggerResponse(success=True, message="started")

    def on_abort_next(self, _request):
        with self.lock:
            self.aborts += 1
        return TriggerResponse(success=True, message="next goal will be aborted")

    def execute(self, goal):
        self.received_pub.publish(goal.target_pose)
        with self.lock:
            abort, self.aborts = self.aborts > 0, max(0, self.aborts - 1)
        if abort:
            self.server.set_aborted(text="fake_move_base: told to abort")
            return
        deadline = rospy.get_time() + self.goal_duration
        # survives a jump back of simulated time (fuzz_nodes.test)
        rate = rospy.Rate(10, reset=True)
        while not rospy.is_shutdown() and rospy.get_time() < deadline:
            if self.server.is_preempt_requested():
                self.server.set_preempted()
                return
            self.server.publish_feedback(MoveBaseFeedback(base_position=goal.target_pose))
            rate.sleep()
        self.server.set_succeeded()


if __name__ == "__main__":
    rospy.init_node("fake_move_base")
    FakeMoveBase()
    rospy.spin()
