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
Parameters: :data:`PARAMETERS` below; ~label and ~output have no default and must be given.
Services: none.
"""
import numpy as np
import rospy
from sensor_msgs.msg import Image, RegionOfInterest

from followme.core.gestures.dataset import append_keypoint_rows
from followme.core.gestures.landmarks import HandLandmarker
from followme.core.gestures.recognition import hands_in_box
from followme.core.gestures.vocabulary import CLASS_LABELS
from followme.ros.gestures.node import ENCODINGS
from followme.ros.node_start import start_node
from followme.ros.params import Param, read_params

#: Every ``~param`` of the node (a default of None: required).
PARAMETERS = (
    Param("label", None, str,
          "the class shown: wait, follow or other (label id 0, 1 or 2); required",
          choices=tuple(CLASS_LABELS)),
    Param("output", None, str, "the keypoint CSV file to append to; required"),
    Param("count", 200, int, "rows to record before the node exits", low=1),
    Param("max_rate", 5.0, doc="Hz, the most rows a second (successive frames are near-identical)",
          positive=True),
    Param("use_roi", False, bool, "keep only hands in the target's box (target_roi)"),
    Param("margin", 0.1,
          doc="with ~use_roi: the box grows by this fraction of its size on every side",
          low=0.0, high=2.0),
)


class GestureRecorder:
    """Appends one keypoint row per image with a (target) hand until ~count rows are written."""

    def __init__(self, params):
        self.label, self.output, self.count = params["label"], params["output"], params["count"]
        self.use_roi, self.margin = params["use_roi"], params["margin"]
        self.min_period = rospy.Duration(1.0 / params["max_rate"])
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
        rospy.loginfo_throttle(2.0, f"record_gestures: {self.written} / {self.count}")
        if self.written >= self.count:
            rospy.signal_shutdown(f"recorded {self.written} rows")


def main():
    start_node("record_gestures", lambda: GestureRecorder(read_params(PARAMETERS)))
    rospy.spin()
