#!/usr/bin/env python3
"""rostest node for sim_node: camera topics, tf, map, ground truth, move_base stand-in, lock-step.

sim.test runs the simulator in lock-step with this node as its one consumer: :class:`Answerer`
answers every colour frame on ``test/frame_answer`` (a Header with the image stamp), unless a test
pauses it to see the clock wait and, past ``lockstep_timeout`` (2 s), go on without it.
"""
import json
import math
import threading
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import OccupancyGrid
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest
from std_msgs.msg import Float32MultiArray, Header, String

NS = "/followme/"
WIDTH, HEIGHT = 320, 240
DT = 0.02                      # config/sim.yaml
ANSWER_TOPIC = NS + "test/frame_answer"
LOCKSTEP_TIMEOUT = 2.0         # sim.test


class Answerer:
    """Lock-step consumer of sim.test: answers each colour frame unless paused; keeps the clock."""

    def __init__(self):
        self.paused = threading.Event()
        # answer after a 1 ms sleep in simulated time (tf2's polling)
        self.sleep_once = threading.Event()
        # (client, goal): sent on the next frame before its answer
        self.goal_first = None
        self.goal_frame = None                  # the stamp of that frame
        self.last_frame = None
        self.clock, self.clock_wall = None, None
        self.pub = rospy.Publisher(ANSWER_TOPIC, Header, queue_size=10)
        rospy.Subscriber(NS + "camera/color/image_raw", Image, self.on_image, queue_size=5,
                         buff_size=2 ** 24)
        rospy.Subscriber("/clock", Clock, self.on_clock, queue_size=50)

    def on_image(self, msg):
        self.last_frame = msg.header.stamp
        # a follower as fast as can be: its goal leaves at once, its answer a little later (the
        # goal is in by then)
        if self.goal_first is not None:
            client, g = self.goal_first
            self.goal_first, self.goal_frame = None, msg.header.stamp
            client.send_goal(g)
            time.sleep(0.1)
        # until just past the held clock: only a nudge ends it
        if self.sleep_once.is_set():
            rospy.sleep(msg.header.stamp + rospy.Duration(DT + 0.0005) - rospy.Time.now())
            self.sleep_once.clear()
        if not self.paused.is_set():
            self.pub.publish(Header(stamp=msg.header.stamp))

    def on_clock(self, msg):
        self.clock, self.clock_wall = msg.clock, time.monotonic()

    def resume(self):
        self.paused.clear()
        self.pub.publish(Header(stamp=self.last_frame))


ANSWERER = None


def goal(x, y, yaw=0.0, frame="map"):
    g = MoveBaseGoal()
    g.target_pose.header.frame_id = frame
    g.target_pose.header.stamp = rospy.Time.now()
    g.target_pose.pose.position.x, g.target_pose.pose.position.y = x, y
    g.target_pose.pose.orientation.z, g.target_pose.pose.orientation.w = (math.sin(yaw / 2),
                                                                          math.cos(yaw / 2))
    return g


def truth():
    return json.loads(rospy.wait_for_message(NS + "sim/ground_truth", String, timeout=20).data)


class SimNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.client = actionlib.SimpleActionClient(NS + "move_base", MoveBaseAction)
        assert cls.client.wait_for_server(rospy.Duration(30)), "no move_base action server"
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)

    def test_a_camera_topics(self):
        color = rospy.wait_for_message(NS + "camera/color/image_raw", Image, timeout=20)
        depth = rospy.wait_for_message(NS + "camera/aligned_depth_to_color/image_raw", Image,
                                       timeout=20)
        mask = rospy.wait_for_message(NS + "camera/instance_mask", Image, timeout=20)
        info = rospy.wait_for_message(NS + "camera/color/camera_info", CameraInfo, timeout=20)
        for msg, encoding, step in ((color, "rgb8", 3 * WIDTH), (depth, "16UC1", 2 * WIDTH),
                                    (mask, "16UC1", 2 * WIDTH)):
            self.assertEqual((msg.width, msg.height, msg.encoding, msg.step),
                             (WIDTH, HEIGHT, encoding, step))
            self.assertEqual(len(msg.data), step * HEIGHT)
            self.assertEqual(msg.header.frame_id, "camera_color_optical_frame")
        self.assertEqual((info.width, info.height), (WIDTH, HEIGHT))
        self.assertAlmostEqual(info.K[0], 307.5)
        ids = np.frombuffer(mask.data, np.uint16).reshape(HEIGHT, WIDTH)
        mm = np.frombuffer(depth.data, np.uint16).reshape(HEIGHT, WIDTH)
        self.assertEqual(set(np.unique(ids)), {0, 1})          # the one person is id 1
        person_depth = np.median(mm[ids == 1]) / 1000.0
        self.assertTrue(1.5 < person_depth < 3.0, person_depth)

    def test_b_tf_and_map(self):
        t = self.tf_buffer.lookup_transform("map", "camera_color_optical_frame", rospy.Time(0),
                                            rospy.Duration(10))
        q = t.transform.rotation
        # Optical z (forward) along the robot's heading, x right, y down (REP-103).
        self.assertGreater(t.transform.translation.z, 1.0)
        self.assertAlmostEqual(abs(q.x * -0.5 + q.y * 0.5 + q.z * -0.5 + q.w * 0.5), 1.0, delta=0.2)
        grid = rospy.wait_for_message(NS + "map", OccupancyGrid, timeout=10)
        self.assertEqual((grid.info.width, grid.info.height), (120, 100))
        self.assertIn(100, grid.data)

    def test_c_landmarks_on_the_target(self):
        roi = rospy.wait_for_message(NS + "sim/target_roi", RegionOfInterest, timeout=20)
        hands = rospy.wait_for_message(NS + "hand_landmarks", Float32MultiArray, timeout=20)
        self.assertEqual([d.size for d in hands.layout.dim], [1, 21, 2])
        wrist = hands.data[0], hands.data[1]
        self.assertGreater(roi.width, 0)
        self.assertTrue(roi.x_offset <= wrist[0] <= roi.x_offset + roi.width, (wrist, roi))
        self.assertTrue(roi.y_offset <= wrist[1] <= roi.y_offset + roi.height, (wrist, roi))

    def send(self, g, timeout=30.0):
        self.client.send_goal(g)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(timeout)), "no result")
        return self.client.get_state()

    def test_d_goal_into_a_wall_aborts(self):
        self.assertEqual(self.send(goal(3.0, 0.0)), GoalStatus.ABORTED)
        self.assertIn("obstacle", self.client.get_goal_status_text())

    def test_e_goal_in_another_frame_aborts(self):
        self.assertEqual(self.send(goal(1.0, 0.0, frame="odom")), GoalStatus.ABORTED)
        self.assertIn("map frame", self.client.get_goal_status_text())

    def test_f_goal_two_metres_ahead_succeeds(self):
        start = truth()["robot"]
        x, y = start["x"] + 2.0 * math.cos(start["yaw"]), start["y"] + 2.0 * math.sin(start["yaw"])
        began = rospy.Time.now()
        self.assertEqual(self.send(goal(x, y, start["yaw"])), GoalStatus.SUCCEEDED)
        rospy.loginfo("2 m goal took %.1f s of simulated time", (rospy.Time.now() - began).to_sec())
        end = truth()["robot"]
        self.assertLess(math.hypot(end["x"] - x, end["y"] - y), 0.2)
        self.assertEqual(truth()["collisions"], 0)

    def test_g_new_goal_preempts_and_cancel_stops(self):
        first = actionlib.SimpleActionClient(NS + "move_base", MoveBaseAction)
        first.wait_for_server(rospy.Duration(5))
        first.send_goal(goal(0.0, -1.5))
        rospy.sleep(1.0)
        self.assertEqual(first.get_state(), GoalStatus.ACTIVE)
        self.assertEqual(self.send(goal(1.0, 0.3)), GoalStatus.SUCCEEDED)
        self.assertEqual(first.get_state(), GoalStatus.PREEMPTED)
        self.client.send_goal(goal(-0.8, -1.5))
        rospy.sleep(1.0)
        self.client.cancel_goal()
        self.assertTrue(self.client.wait_for_result(rospy.Duration(5)))
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)
        rospy.sleep(0.5)
        self.assertEqual(truth()["robot"]["v"], 0.0)

    def test_h_cmd_vel_turns_the_idle_base_in_place(self):
        publisher = rospy.Publisher(NS + "cmd_vel", Twist, queue_size=1)
        before = truth()["robot"]
        twist = Twist()
        twist.angular.z = 0.5
        end = rospy.Time.now() + rospy.Duration(2.0)
        while rospy.Time.now() < end:
            publisher.publish(twist)
            rospy.sleep(0.1)
        after = truth()["robot"]
        turned = math.atan2(math.sin(after["yaw"] - before["yaw"]),
                            math.cos(after["yaw"] - before["yaw"]))
        self.assertGreater(turned, 0.6)
        self.assertLess(math.hypot(after["x"] - before["x"], after["y"] - before["y"]), 0.01)
        rospy.sleep(1.0)                                      # cmd_vel times out: the base stops
        self.assertEqual(truth()["robot"]["w"], 0.0)

    def test_i_lockstep_holds_the_clock_until_the_frame_is_answered(self):
        ANSWERER.paused.set()
        time.sleep(1.5)                                       # wall time: the ROS clock is held
        held, frame = ANSWERER.clock, ANSWERER.last_frame
        # one step past the frame, plus at most half a step of nudges (1 ms each, from 1 s on)
        self.assertGreaterEqual((held - frame).to_sec(), DT - 1e-6)
        self.assertLessEqual((held - frame).to_sec(), 1.5 * DT + 1e-6)
        ANSWERER.resume()
        time.sleep(0.5)
        self.assertGreater(ANSWERER.clock, held + rospy.Duration(0.1))
        lockstep = truth()["lockstep"]
        counts = lockstep["consumers"][ANSWER_TOPIC]
        self.assertEqual((counts["state"], counts["timeouts"]), ("live", 0), counts)
        self.assertGreater(lockstep["nudges"], 0)

    def test_j_a_consumer_that_stops_answering_is_left_behind_and_reported(self):
        diagnostics = []
        rospy.Subscriber("/diagnostics", DiagnosticArray, lambda m: diagnostics.extend(
            s for s in m.status if s.name.endswith("lock-step")))
        ANSWERER.paused.set()
        time.sleep(LOCKSTEP_TIMEOUT + 1.5)
        self.assertLess(time.monotonic() - ANSWERER.clock_wall, 0.5,
                        "the simulation should go on after the timeout")
        counts = truth()["lockstep"]["consumers"][ANSWER_TOPIC]
        self.assertEqual((counts["state"], counts["timeouts"]), ("off", 1), counts)
        self.assertGreater(counts["unwaited"], 0, counts)
        time.sleep(1.5)
        self.assertTrue(diagnostics and diagnostics[-1].level == DiagnosticStatus.WARN,
                        diagnostics[-1:])
        self.assertIn("timeouts 1", diagnostics[-1].message)
        ANSWERER.resume()
        time.sleep(0.5)
        self.assertEqual(truth()["lockstep"]["consumers"][ANSWER_TOPIC]["state"], "live")

    def test_l_a_goal_sent_on_a_frame_acts_after_its_answers_however_fast_it_came(self):
        # the step between a frame (T) and the clock's hold takes no goal: a consumer's goal for
        # frame T acts at the step from T + dt, whether it reached the simulator before that
        # step or during the hold (before, a fast consumer's goal acted one step early: runs
        # differed by the machine's load)
        start = truth()["robot"]
        for _ in range(3):
            g = goal(start["x"] + 0.5 * math.cos(start["yaw"]),
                     start["y"] + 0.5 * math.sin(start["yaw"]), start["yaw"])
            ANSWERER.goal_frame, ANSWERER.goal_first = None, (self.client, g)
            deadline = time.monotonic() + 10.0
            while ANSWERER.goal_frame is None and time.monotonic() < deadline:
                time.sleep(0.01)
            self.assertIsNotNone(ANSWERER.goal_frame, "no camera frame")
            frame = ANSWERER.goal_frame.to_sec()
            deadline = time.monotonic() + 10.0
            while (time.monotonic() < deadline
                   and (truth().get("goal_taken_at") or 0.0) < frame - 1e-6):
                time.sleep(0.05)
            self.assertAlmostEqual(truth()["goal_taken_at"], round(frame + DT, 6), places=5)
            self.client.cancel_goal()
            self.client.wait_for_result(rospy.Duration(5))

    def test_k_a_consumer_sleeping_in_simulated_time_is_woken_by_a_nudge(self):
        before = truth()["lockstep"]
        ANSWERER.sleep_once.set()
        time.sleep(LOCKSTEP_TIMEOUT + 1.0)
        self.assertFalse(ANSWERER.sleep_once.is_set(), "the sleep in simulated time never returned")
        after = truth()["lockstep"]
        counts = after["consumers"][ANSWER_TOPIC]
        # the one timeout: test_j's
        self.assertEqual((counts["state"], counts["timeouts"]), ("live", 1), counts)
        self.assertGreater(after["nudges"], before["nudges"])


if __name__ == "__main__":
    rospy.init_node("test_sim_node")
    ANSWERER = Answerer()
    rostest.rosrun("followme", "test_sim_node", SimNodeTest)
