#!/usr/bin/env python3
"""rostest: perception_node on real RGB-D bags: calibration, target_pose, profiles, bad input."""
import math
import os
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Image
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from followme.msg import TargetStatus
from followme.srv import Calibrate, Profile

NS = "/followme/"
TMP = "/tmp/followme_rostest/perception"


def wait_for(topic, msg_type, timeout=20.0):
    return rospy.wait_for_message(topic, msg_type, timeout=timeout)


def diagnostic(name_part, timeout=15.0, contains=""):
    """The newest DiagnosticStatus whose name contains name_part (and message contains
    ``contains``)."""
    deadline = time.time() + timeout
    last = None
    while time.time() < deadline:
        msg = wait_for("/diagnostics", DiagnosticArray, timeout)
        for status in msg.status:
            if name_part in status.name:
                last = status
                if contains in status.message:
                    return status
    return last


class PerceptionBagsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.wait_for_service(NS + "calibrate", timeout=60)
        cls.calibrate = rospy.ServiceProxy(NS + "calibrate", Calibrate)
        cls.load = rospy.ServiceProxy(NS + "load_profile", Profile)
        cls.save = rospy.ServiceProxy(NS + "save_profile", Profile)
        cls.mode = rospy.Publisher(NS + "rgbd_replayer/mode", String, queue_size=1, latch=True)
        response = cls.calibrate(samples=8, duration=0.0)
        cls.calibration = response

    def set_mode(self, mode):
        self.mode.publish(String(mode))
        rospy.sleep(1.5)  # frames already in flight drain

    def test_1_calibration_on_the_real_person(self):
        r = self.calibration
        self.assertTrue(r.success, r.message)
        self.assertEqual(r.samples, 8)
        self.assertTrue(math.isfinite(r.threshold) and r.threshold > 0, r.threshold)
        self.assertTrue(os.path.isfile("/tmp/followme_rostest/perception/target.npz"))
        self.assertTrue(os.path.isfile("/tmp/followme_rostest/perception/target_calibration.png"))

    def test_2_target_pose_in_map_at_the_expected_range(self):
        # what this launch set (unset: the node's default, off)
        adapt = rospy.get_param("~adapt", False)
        self.assertEqual(rospy.get_param(NS + "perception/adapt", False), adapt)
        status = diagnostic("followme/perception: target")
        values = {v.key: v.value for v in status.values}
        self.assertEqual(values["adaptation"].startswith("on"), adapt, values["adaptation"])
        pose = wait_for(NS + "target_pose", PoseStamped)
        self.assertEqual(pose.header.frame_id, "map")
        distance = math.hypot(pose.pose.position.x, pose.pose.position.y)
        self.assertTrue(1.3 <= distance <= 2.3, f"target at {distance:.2f} m")
        self.assertGreater(pose.pose.position.x, 0.0)  # in front of the robot
        self.assertEqual(pose.pose.position.z, 0.0)    # projected on the floor plane
        status = wait_for(NS + "target_status", TargetStatus)
        self.assertTrue(status.calibrated)
        self.assertTrue(status.seen or status.tracking)

    def test_3_persons_and_debug_image(self):
        # the profile comes from the one bag frame with the person alone (the others have seated
        # people within 2.2 m): that frame's replays are re-identified, the others may not be
        seen = []
        deadline = time.time() + 15.0
        while time.time() < deadline and not any(t.startswith("TARGET") for t in seen):
            markers = wait_for(NS + "persons", MarkerArray)
            seen = [m.text for m in markers.markers if m.text]
            self.assertTrue(seen, "persons markers without labels")
        self.assertTrue(any(t.startswith("TARGET") for t in seen), seen)
        image = wait_for(NS + "perception/debug_image", Image)
        self.assertEqual((image.width, image.height, image.encoding), (640, 480, "rgb8"))

    def test_4_profiles(self):
        os.makedirs(TMP, exist_ok=True)
        corrupt = os.path.join(TMP, "corrupt.npz")
        with open(corrupt, "wb") as f:
            f.write(b"this is not a profile")
        r = self.load(path=corrupt)
        self.assertFalse(r.success)
        self.assertIn("corrupt.npz", r.message)
        wait_for(NS + "target_pose", PoseStamped)   # the old profile is kept
        copy = os.path.join(TMP, "copy.npz")
        self.assertTrue(self.save(path=copy).success)
        self.assertTrue(os.path.isfile(copy))
        self.assertTrue(self.load(path=copy).success)

    def check_bad_input(self, mode, expected):
        self.set_mode(mode)
        try:
            got = []
            sub = rospy.Subscriber(NS + "target_pose", PoseStamped, got.append)
            status = diagnostic("followme/perception: input", contains=expected)
            sub.unregister()
            self.assertIsNotNone(status)
            self.assertIn(expected, status.message)
            self.assertEqual(got, [], f"target_pose published on {mode} input")
        finally:
            self.set_mode("normal")
        wait_for(NS + "target_pose", PoseStamped)   # and it recovers

    def test_5_unsupported_encoding(self):
        self.check_bad_input("bad_encoding", "unsupported colour encoding")

    def test_6_depth_of_another_size(self):
        self.check_bad_input("size_mismatch", "depth is 320x240 but colour is 640x480")

    def test_7_all_nan_depth(self):
        self.check_bad_input("nan_depth", "no valid pixel")

    def test_8_missing_camera_info(self):
        if not rospy.get_param("~noinfo_node", True):
            self.skipTest("this launch has no perception node without camera_info")
        status = diagnostic("followme_noinfo/perception: input", contains="no camera_info")
        self.assertIsNotNone(status)
        self.assertIn("no camera_info", status.message)


if __name__ == "__main__":
    rospy.init_node("test_perception_bags")
    rostest.rosrun("followme", "test_perception_bags", PerceptionBagsTest)
