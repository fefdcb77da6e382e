"""gesture_node: hand-gesture commands of the target person -> ``gesture`` ("follow" / "wait").

MediaPipe Hands on a crop of the full-resolution colour image: the target's box (``target_roi``,
grown by ``~margin``), upscaled, or the hand found there in the last frame
(:class:`followme.core.gestures.hand_finder.HandFinder`; no box, no search); only hands whose
wrist lies inside the grown box are classified by the SVM; a command is published once after
``~xi`` equal consecutive frames (see :mod:`followme.core.gestures.recognition`).

ROS interface
-------------
Subscribed:
    camera/color/image_raw (sensor_msgs/Image): rgb8, bgr8, rgba8, bgra8 or mono8; other
        encodings are logged (throttled) and skipped.
    target_roi (sensor_msgs/RegionOfInterest): the target's box in image pixels; a box of zero
        size, or one older than ~roi_timeout, means no target (no command is accepted). It has no
        header: its age is counted from its arrival, on this node's clock.
    hand_landmarks (std_msgs/Float32MultiArray): landmarks instead of images (simulator,
        tests): layout.dim sizes [hands, 21, 2 or 3] (or no layout and 42 / 63 values for one
        hand), x, y in pixels or normalised (~landmarks_units); no values = no hand seen.
Bad input (an image of another encoding, empty or stamped more than ~stamp_tolerance in the future,
    landmarks of a wrong layout or with NaN) is skipped, counted and named on /diagnostics; a jump
    back of the ROS clock forgets the target box and the count of equal frames (followme.core.
    time_sanity), as tf2 clears its buffer.
Published:
    gesture (std_msgs/String): "follow" or "wait", once per recognised command.
    ~debug_image (sensor_msgs/Image, bgr8): landmarks, target box, the crop searched (green:
        the tracked hand's, yellow: the person's), class and confidence; only
        drawn while someone subscribes (fed hand_landmarks rows, e.g. by the simulator: on a grey
        canvas of the landmarks' image size).
    /diagnostics: "gestures": WARN while inputs are being rejected (counts, last reason).
    ~processed (std_msgs/Header): one per processed frame (landmarks or image), stamp = the ROS
        time it was processed; the simulator's lock-step handshake waits for it (test harness).
Parameters: :data:`PARAMETERS` below (default, type, range, meaning of each ``~name``); read once
    at start, a bad value or a missing / corrupt model is fatal. config/gestures.yaml holds only
    deployment overrides.
Dynamic reconfigure (cfg/Gestures.cfg): xi, min_confidence, margin, applied live.
Services: none.
"""
import os
import threading

import diagnostic_updater
import numpy as np
import rospy
from dynamic_reconfigure.server import Server as ReconfigureServer
from sensor_msgs.msg import Image, RegionOfInterest
from std_msgs.msg import Float32MultiArray, Header, String

from followme.cfg import GesturesConfig
from followme.core.gestures.features import parse_landmarks
from followme.core.gestures.recognition import (
    Debouncer,
    GestureClassifier,
    GestureRecognizer,
    expand_box,
)
from followme.core.time_sanity import FUTURE_TOLERANCE_DEFAULT, ClockWatch, StampError, check_stamp
from followme.package_data import share_path
from followme.ros.bad_input import InputRejections, summarise
from followme.ros.node_start import clock_catch_up, start_node
from followme.ros.params import Param, read_params

#: the shipped model, used when ~model is empty (resolved at run time: install space or source tree)
SHIPPED_MODEL = ("data", "gestures", "gesture_svm.onnx")
ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8")

#: Every ``~param`` of the node: the single source of defaults (config/gestures.yaml only
#: overrides). The live ones (cfg/Gestures.cfg) have the .cfg's limits, so a start value is never
#: clamped silently.
PARAMETERS = (
    Param("model", "", str, "the trained classifier (scripts/train_gestures); ~ is expanded; "
          "empty: the package's data/gestures/gesture_svm.onnx", allow_empty=True),
    Param("xi", 4, int,
          "equal consecutive frames before a command (paper: 5; 4 from data/gestures/README.md)",
          low=1, high=50),
    Param("margin", 0.1, doc="the target box grows by this fraction of its size on every side",
          low=0.0, high=2.0),
    Param("min_confidence", 0.5, doc="SVM one-vs-one margin below which a frame counts as 'other'",
          low=0.0, high=5.0),
    Param("max_hands", 2, int, "MediaPipe Hands: most hands per image", low=1, high=10),
    Param("min_detection_confidence", 0.5, doc="MediaPipe Hands detection threshold",
          low=0.0, high=1.0),
    Param("model_complexity", 0, int,
          "MediaPipe Hands: 0 the faster landmark model, 1 the full one", choices=(0, 1)),
    Param("max_rate", 10.0, doc="Hz, the most images a second given to MediaPipe (0: every image)",
          low=0.0, high=100.0),
    Param("roi_timeout", 1.0, doc="s, a target_roi older than this means no target",
          positive=True, high=10.0),
    Param("stamp_tolerance", FUTURE_TOLERANCE_DEFAULT, doc="s, an image stamped further ahead of "
          "this node's clock is skipped (clock skew)", low=0.0, high=10.0),
    Param("landmarks_units", "pixels", str, "hand_landmarks input: pixels, or normalised "
          "(x ~image_width, y ~image_height)", choices=("pixels", "normalised")),
    Param("image_width", 640, int, "px, width of normalised hand_landmarks",
          positive=True, high=16384),
    Param("image_height", 480, int, "px, height of normalised hand_landmarks",
          positive=True, high=16384),
)


class GestureNode:
    """Wires images / landmarks and target_roi to a GestureRecognizer; publishes commands."""

    def __init__(self, params):
        model_path = (os.path.expanduser(params["model"]) if params["model"]
                      else share_path(*SHIPPED_MODEL))
        xi, margin, min_confidence = params["xi"], params["margin"], params["min_confidence"]
        self.roi_timeout = rospy.Duration(params["roi_timeout"])
        self.image_size = (params["image_width"], params["image_height"])
        self.normalised = params["landmarks_units"] == "normalised"
        max_rate = params["max_rate"]
        self.min_period = rospy.Duration(1.0 / max_rate) if max_rate > 0 else rospy.Duration(0)

        classifier = GestureClassifier.load(model_path)   # GestureModelError says what is wrong
        self.recognizer = GestureRecognizer(classifier, Debouncer(xi), min_confidence, margin)
        self.margin = margin
        self.max_hands = params["max_hands"]
        self.detection = params["min_detection_confidence"]
        self.complexity = params["model_complexity"]
        self.landmarker = None   # MediaPipe starts with the first image (the sim needs none)
        self.finder = None       # HandFinder over it
        self.lock = threading.Lock()
        self.roi, self.roi_stamp = None, rospy.Time(0)
        self.last_image = rospy.Time(0)
        self.stamp_tolerance = params["stamp_tolerance"]
        self.clock_catch_up = clock_catch_up(self.stamp_tolerance)
        self.rejections = InputRejections("gesture_node")
        self.clock = ClockWatch()
        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID("followme")
        self.updater.add("gestures", self.diagnose)
        rospy.Timer(rospy.Duration(1.0), lambda _e: self.updater.update(), reset=True)

        self.gesture_pub = rospy.Publisher("gesture", String, queue_size=10)
        self.debug_pub = rospy.Publisher("~debug_image", Image, queue_size=1)
        self.processed_pub = rospy.Publisher("~processed", Header, queue_size=10)
        rospy.Subscriber("target_roi", RegionOfInterest, self.on_roi, queue_size=1)
        rospy.Subscriber("hand_landmarks", Float32MultiArray, self.on_landmarks, queue_size=30)
        rospy.Subscriber("camera/color/image_raw", Image, self.on_image, queue_size=1,
                         buff_size=2 ** 24)
        self.reconfigure = ReconfigureServer(GesturesConfig, self.on_reconfigure)
        rospy.loginfo("gesture_node: model %s (%s), xi %d, margin %.2f, min confidence %.2f",
                      model_path, classifier.metadata.get("training_command", "?"), xi, margin,
                      min_confidence)

    def on_reconfigure(self, config, _level):
        """dynamic_reconfigure: xi (restarts the count), min_confidence and margin, applied live."""
        with self.lock:
            if config.xi != self.recognizer.debouncer.xi:
                self.recognizer.debouncer = Debouncer(config.xi)
            self.recognizer.min_confidence = float(config.min_confidence)
            self.recognizer.margin = self.margin = float(config.margin)
            if self.finder is not None:
                self.finder.margin = self.margin
        return config

    def diagnose(self, stat):
        """diagnostic_updater task: WARN while inputs are rejected, with the counts
        and the last reason."""
        summarise(stat, [], rejections=self.rejections, ok_message="running")
        self.rejections.report(stat)
        stat.add("clock jumps back", str(self.clock.jumps))
        return stat

    def _check_clock(self):
        """The ROS clock, after forgetting the box, the count of equal frames and the image
        throttle if it jumped back (their times are on the old timeline).
        Call with the lock held."""
        now = rospy.get_rostime()
        jump = self.clock.update(now.to_sec())
        if jump is not None:
            rospy.logwarn(f"gesture_node: the ROS clock jumped back by {jump:.3f} s: "
                          "target box and count forgotten")
            self.roi, self.roi_stamp, self.last_image = None, rospy.Time(0), rospy.Time(0)
            self.recognizer.debouncer.reset()
            if self.finder is not None:
                self.finder.reset()
            self.updater.force_update()
        return now

    def on_roi(self, msg):
        with self.lock:
            self._check_clock()
            self.roi = (msg.x_offset, msg.y_offset, msg.width, msg.height) \
                if msg.width > 0 and msg.height > 0 else None
            self.roi_stamp = rospy.get_rostime()

    def target_box(self):
        """The current target box (x, y, w, h), or None when absent or stale."""
        if self.roi is None or rospy.get_rostime() - self.roi_stamp > self.roi_timeout:
            return None
        return self.roi

    def process(self, hands):
        """Run one frame of landmarks (pixels) through the recognizer; publish a command."""
        with self.lock:
            self._check_clock()
            box = self.target_box()
            name, confidence, command = self.recognizer.update(list(hands), box)
        if command:
            rospy.loginfo("gesture: %s (confidence %.2f)", command, confidence)
            self.gesture_pub.publish(String(data=command))
        self.processed_pub.publish(Header(stamp=rospy.get_rostime()))
        return box, name, confidence

    def on_landmarks(self, msg):
        try:
            hands = parse_landmarks(msg.data, [d.size for d in msg.layout.dim], self.normalised,
                                    *self.image_size)
            # NaN landmarks: ValueError from the features
            box, name, confidence = self.process(hands)
        except ValueError as exc:
            self.rejections.reject("hand_landmarks", str(exc))
            return
        # no camera image here: drawn on a grey canvas
        if self.debug_pub.get_num_connections() > 0:
            width, height = self.image_size
            canvas = np.full((int(height), int(width), 3), 96, np.uint8)
            self.publish_debug(Header(stamp=rospy.get_rostime()), canvas, hands, box, name,
                               confidence)

    def on_image(self, msg):
        with self.lock:
            now = self._check_clock()
            if now - self.last_image < self.min_period:
                return
            self.last_image = now
        try:
            rgb = self._image(msg)
            self._landmarks_of(msg, rgb)
        except ValueError as exc:
            self.rejections.reject("image", str(exc))

    def _image(self, msg):
        """The image as HxWx3 RGB; ValueError (the image is skipped) for what cannot be used."""
        if msg.encoding not in ENCODINGS:
            raise ValueError(f"encoding {msg.encoding!r} not in {', '.join(ENCODINGS)}")
        if msg.width == 0 or msg.height == 0:
            raise ValueError(f"empty image ({msg.width}x{msg.height})")
        if not msg.header.stamp.is_zero():
            try:
                stamp = msg.header.stamp.to_sec()
                check_stamp(stamp, self.clock_catch_up.now_for(stamp), self.stamp_tolerance,
                            what="image stamp")
            except StampError as exc:
                raise ValueError(str(exc)) from None
        from cv_bridge import CvBridge
        try:
            return CvBridge().imgmsg_to_cv2(msg, desired_encoding="rgb8")
        except Exception as exc:  # noqa: BLE001
            # CvBridgeError, or TypeError / ValueError on a short buffer
            raise ValueError(f"malformed {msg.width}x{msg.height} {msg.encoding} image "
                             f"({len(msg.data)} bytes): {exc}") from None

    def _landmarks_of(self, msg, rgb):
        if self.landmarker is None:
            from followme.core.gestures.hand_finder import HandFinder
            from followme.core.gestures.landmarks import HandLandmarker
            # static image mode: the crops move, MediaPipe's own tracking assumes one frame
            self.landmarker = HandLandmarker(self.max_hands, self.detection,
                                             static_image_mode=True,
                                             model_complexity=self.complexity)
            self.finder = HandFinder(self.landmarker, margin=self.margin)
        with self.lock:
            box = self.target_box()
        hands = [hand.landmarks for hand in self.finder.find(rgb, box)]
        box, name, confidence = self.process(hands)
        if self.debug_pub.get_num_connections() > 0:
            self.publish_debug(msg.header, rgb, hands, box, name, confidence, self.finder.search)

    def publish_debug(self, header, rgb, hands, box, name, confidence, search=None):
        import cv2
        from cv_bridge import CvBridge

        image = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
        if box is not None:
            x0, y0, x1, y1 = (int(round(v)) for v in expand_box(box, self.margin))
            cv2.rectangle(image, (x0, y0), (x1, y1), (255, 160, 0), 2)
        if search is not None and search.crop is not None:
            colour = (0, 255, 0) if search.region == "hand" else (0, 255, 255)
            cv2.rectangle(image, search.crop[:2], search.crop[2:], colour, 1)
        for hand in hands:
            for x, y in hand[:, :2].astype(int):
                cv2.circle(image, (int(x), int(y)), 3, (0, 255, 0), -1)
        label = "no target hand" if name is None else f"{name} {confidence:.2f}"
        cv2.putText(image, label, (10, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.9, (0, 0, 255), 2)
        out = CvBridge().cv2_to_imgmsg(image, encoding="bgr8")
        out.header = header
        self.debug_pub.publish(out)


def main():
    start_node("gesture_node", lambda: GestureNode(read_params(PARAMETERS)))
    rospy.spin()
