#!/usr/bin/env python3
"""rostest node: drives gesture_node with real landmark rows (data/gestures/keypoint.csv).

Checks that "follow" and "wait" come out only after xi frames of a hand inside target_roi, once
per held gesture, and never without a target box or for a hand outside it.
"""
import os
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from sensor_msgs.msg import Image, RegionOfInterest
from std_msgs.msg import Float32MultiArray, MultiArrayDimension, String

from followme.core.gestures.dataset import classes_of, load_keypoint_csv
from followme.core.gestures.recognition import GestureClassifier
from followme.package_data import share_path
from followme.ros.gestures.node import PARAMETERS

DATA = share_path("data", "gestures")
BOX = (200, 80, 240, 380)         # the target's box in a 640 x 480 image
INSIDE, OUTSIDE = (320.0, 200.0), (600.0, 60.0)


def confident_rows(name, count):
    """Real rows of class ``name`` that the shipped model gets right with a clear margin."""
    hands, labels = load_keypoint_csv(os.path.join(DATA, "keypoint.csv"))
    classes = classes_of(labels)
    model = GestureClassifier.load(os.path.join(DATA, "gesture_svm.onnx"))
    rows = hands[classes == name][::7]
    predicted, confidence = model.predict(rows)
    return rows[(predicted == name) & (confidence > 1.0)][:count]


def message(rows, wrist):
    msg = Float32MultiArray()
    msg.layout.dim = [MultiArrayDimension("hands", len(rows), 42),
                      MultiArrayDimension("landmarks", 21, 2), MultiArrayDimension("xy", 2, 1)]
    msg.data = (np.asarray(wrist) + 90.0 * np.asarray(rows)).ravel().tolist()
    return msg


class GestureNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # the xi the node runs with: its parameter when a launch file sets one, else its
        # table default
        default_xi = next(p.default for p in PARAMETERS if p.name == "xi")
        cls.xi = rospy.get_param("/followme/gestures/xi", default_xi)
        cls.rows = {name: confident_rows(name, 12) for name in ("follow", "wait")}
        cls.received = []
        rospy.Subscriber("/followme/gesture", String, lambda m: cls.received.append(m.data))
        cls.landmarks = rospy.Publisher("/followme/hand_landmarks", Float32MultiArray,
                                        queue_size=50)
        cls.roi = rospy.Publisher("/followme/target_roi", RegionOfInterest, queue_size=1)
        cls.box_on = False
        threading.Thread(target=cls.publish_roi, daemon=True).start()
        deadline = rospy.Time.now() + rospy.Duration(30)
        while cls.landmarks.get_num_connections() == 0 and rospy.Time.now() < deadline:
            rospy.sleep(0.1)

    @classmethod
    def publish_roi(cls):
        rate = rospy.Rate(10)
        while not rospy.is_shutdown():
            if cls.box_on:
                cls.roi.publish(RegionOfInterest(x_offset=BOX[0], y_offset=BOX[1],
                                                 width=BOX[2], height=BOX[3]))
            rate.sleep()

    def send(self, name, frames, wrist=INSIDE):
        """Publish ``frames`` frames of class ``name``; returns the gestures received meanwhile."""
        before = len(self.received)
        for k in range(frames):
            self.landmarks.publish(message(self.rows[name][k % len(self.rows[name])][None], wrist))
            rospy.sleep(0.05)
        rospy.sleep(0.5)
        return self.received[before:]

    def lose_hand(self):
        self.landmarks.publish(Float32MultiArray())
        rospy.sleep(0.2)

    def test_commands_need_the_target_box_and_xi_frames(self):
        self.assertGreaterEqual(len(self.rows["follow"]), 5)
        self.assertGreaterEqual(len(self.rows["wait"]), 5)
        # no target_roi yet: no command however long the gesture is held
        self.assertEqual(self.send("follow", 3 * self.xi), [])
        type(self).box_on = True
        rospy.sleep(0.5)
        self.lose_hand()
        # a hand outside the target's box (a bystander) never commands
        self.assertEqual(self.send("follow", 3 * self.xi, wrist=OUTSIDE), [])
        self.lose_hand()
        self.assertEqual(self.send("follow", self.xi - 1), [])
        self.assertEqual(self.send("follow", 1), ["follow"])
        self.assertEqual(self.send("follow", 2 * self.xi), [])     # held: not re-emitted
        self.assertEqual(self.send("wait", self.xi - 1), [])
        self.assertEqual(self.send("wait", 1), ["wait"])
        # a stale box (older than ~roi_timeout = 1 s) is no box
        type(self).box_on = False
        rospy.sleep(1.5)
        self.lose_hand()
        self.assertEqual(self.send("follow", 3 * self.xi), [])

    def test_landmark_rows_alone_give_a_debug_image(self):
        """Fed only hand_landmarks (the simulator), the debug image is the landmarks on a canvas."""
        debug = []
        sub = rospy.Subscriber("/followme/gestures/debug_image", Image, debug.append)
        deadline = time.time() + 30.0
        while sub.get_num_connections() == 0 and time.time() < deadline:
            rospy.sleep(0.1)
        self.send("wait", 3)
        deadline = time.time() + 30.0
        while not debug and time.time() < deadline:
            self.send("wait", 1)
        sub.unregister()
        self.lose_hand()
        self.assertTrue(debug, "no debug_image from landmark rows")
        image = np.frombuffer(debug[-1].data, np.uint8).reshape(
            debug[-1].height, debug[-1].width, 3)
        self.assertEqual(debug[-1].encoding, "bgr8")
        self.assertTrue((image[:, :, 1] == 255).any(), "no landmark drawn")   # green landmark dots

    def test_images_of_a_real_frame_give_a_debug_image_and_no_command(self):
        import sys
        sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        import rgbd_bags  # test/rgbd_bags.py: the real RGB-D bags

        frame = rgbd_bags.load_frame(rgbd_bags.bag_paths()[0])
        images = rospy.Publisher("/followme/camera/color/image_raw", Image, queue_size=1)
        debug = []
        rospy.Subscriber("/followme/gestures/debug_image", Image, debug.append)
        type(self).box_on = True
        rospy.sleep(1.0)
        before = len(self.received)
        depth = Image(height=2, width=2, encoding="32FC1", step=8, data=bytes(16))
        # MediaPipe starts with the first image: allow it time on a loaded machine (was a fixed 4 s)
        deadline, sent = time.time() + 30.0, 0
        while sent < 10 or not debug and time.time() < deadline:
            images.publish(depth)     # unsupported: logged and skipped, the node keeps going
            rospy.sleep(0.15)
            images.publish(Image(height=frame.height, width=frame.width, encoding="rgb8",
                                 step=3 * frame.width, data=frame.rgb.tobytes()))
            rospy.sleep(0.15)
            sent += 1
        rospy.sleep(1.0)
        self.assertTrue(debug, "no debug_image")
        self.assertEqual((debug[-1].width, debug[-1].encoding), (frame.width, "bgr8"))
        self.assertEqual(self.received[before:], [])


if __name__ == "__main__":
    rospy.init_node("test_gesture_node")
    rostest.rosrun("followme", "test_gesture_node", GestureNodeTest)
