"""record_gestures: record labelled landmarks of your own hands to a keypoint CSV.

Show one gesture to the camera (or ``rosbag play`` a recording of it) and run, e.g.
``rosrun followme record_gestures _label:=follow _output:=my_gestures.csv _count:=200``;
repeat per class. Every image with a hand appends one row (the most confident hand, or with
``~use_roi`` the most confident one inside target_roi) in the format of data/gestures/
keypoint.csv, so ``scripts/train_gestures data/gestures/keypoint.csv my_gestures.csv ...``
retrains for your robot and camera.

ROS interface
-------------
Subscribed:
    camera/color/image_raw (sensor_msgs/Image, rgb8 / bgr8 / rgba8 / bgra8 / mono8).
    target_roi (sensor_msgs/RegionOfInterest): only with ~use_roi.
Published: none.
Parameters:
    ~label (str, required): wait, follow or other (written as label id 0, 1 or 2).
    ~output (str, required): CSV file to append to.
    ~count (int, 200): rows to record before the node exits.
    ~max_rate (float, 5.0 Hz): the most rows a second (successive frames are near-identical).
    ~use_roi (bool, false), ~margin (float, 0.1): keep only hands in the target's box.
Services: none.
"""
import numpy as np
import rospy
from sensor_msgs.msg import Image, RegionOfInterest

from followme.core.gestures.dataset import CLASS_LABELS, append_keypoint_rows
from followme.core.gestures.landmarks import HandLandmarker
from followme.core.gestures.recognition import hands_in_box
from followme.ros.gesture_node import ENCODINGS
from followme.ros.node_start import start_node


class GestureRecorder:
    """Appends one keypoint row per image with a (target) hand until ~count rows are written."""

    def __init__(self):
        self.label = rospy.get_param("~label", "")
        if self.label not in CLASS_LABELS:
            raise ValueError(f"~label must be one of {sorted(CLASS_LABELS)}, got {self.label!r}")
        self.output = rospy.get_param("~output", "")
        if not self.output:
            raise ValueError("~output must name the CSV file to append to")
        self.count = int(rospy.get_param("~count", 200))
        max_rate = float(rospy.get_param("~max_rate", 5.0))
        if self.count < 1 or max_rate <= 0:
            raise ValueError(f"~count must be >= 1 and ~max_rate > 0, got {self.count}, {max_rate}")
        self.use_roi = bool(rospy.get_param("~use_roi", False))
        self.margin = float(rospy.get_param("~margin", 0.1))
        self.min_period = rospy.Duration(1.0 / max_rate)
        self.written, self.last, self.roi = 0, rospy.Time(0), None
        self.landmarker = HandLandmarker(max_hands=2)
        rospy.Subscriber("target_roi", RegionOfInterest, self.on_roi, queue_size=1)
        rospy.Subscriber("camera/color/image_raw", Image, self.on_image, queue_size=1,
                         buff_size=2 ** 24)
        rospy.loginfo("record_gestures: show '%s'; writing %d rows to %s",
                      self.label, self.count, self.output)

    def on_roi(self, msg):
        self.roi = (msg.x_offset, msg.y_offset, msg.width, msg.height) if msg.width else None

    def on_image(self, msg):
        now = rospy.get_rostime()
        if now - self.last < self.min_period or self.written >= self.count:
            return
        if msg.encoding not in ENCODINGS:
            rospy.logwarn_throttle(5.0, f"image skipped: encoding {msg.encoding!r}")
            return
        from cv_bridge import CvBridge
        hands = [h.landmarks for h in self.landmarker.detect(
            CvBridge().imgmsg_to_cv2(msg, desired_encoding="rgb8"))]
        if self.use_roi:
            hands = hands_in_box(hands, self.roi, self.margin) if self.roi else []
        if not hands:
            return
        self.last = now
        append_keypoint_rows(self.output, CLASS_LABELS[self.label], [np.asarray(hands[0])])
        self.written += 1
        rospy.loginfo_throttle(2.0, "record_gestures: %d / %d" % (self.written, self.count))
        if self.written >= self.count:
            rospy.signal_shutdown("recorded %d rows" % self.written)


def main():
    start_node("record_gestures", GestureRecorder)
    rospy.spin()
