"""The test side of fuzz_nodes.test: simulated clock, the nodes' inputs, recorders of what they do.

Everything waits on wall time (``time.sleep``): rospy.sleep raises when the simulated clock jumps
back, which one test does on purpose.
"""
import math
import os
import sys
import threading
import time

import numpy as np
import rosnode
import rospy
from actionlib_msgs.msg import GoalID
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist
from move_base_msgs.msg import MoveBaseActionGoal
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest
from std_msgs.msg import Float32MultiArray, Header, String

from followme.msg import TargetStatus
from followme.ros.conversions import quaternion_yaw

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rgbd_replayer import image_msg  # noqa: E402  (test/rostest/rgbd_replayer.py)

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import rgbd_bags  # noqa: E402  (test/rgbd_bags.py: the real RGB-D frames)

NS = "/followme/"


def wait_until(predicate, timeout, what):
    """Poll ``predicate`` (wall time) until true; AssertionError naming ``what`` after
    ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not rospy.is_shutdown():
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout:.1f} s waiting for {what}")


def alive(node):
    """Whether ``node`` answers a ping (rosnode's own check)."""
    return rosnode.rosnode_ping(node, max_count=1, verbose=False)


class SimClock:
    """Publishes /clock at 100 Hz: wall time minus an offset that :meth:`jump_back` grows."""

    def __init__(self):
        self.offset = 0.0
        self.pub = rospy.Publisher("/clock", Clock, queue_size=10)
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self):
        while not rospy.core.is_shutdown_requested():
            self.pub.publish(Clock(clock=rospy.Time.from_sec(time.time() - self.offset)))
            time.sleep(0.01)

    def now(self):
        return time.time() - self.offset

    def jump_back(self, seconds):
        self.offset += seconds


class Recorder:
    """What the nodes did: goals received by fake_move_base and sent on move_base/goal,
    cancels, twists, states, diagnostics, perception's and gestures' outputs."""

    def __init__(self):
        self.lock = threading.Lock()
        self.goals, self.sent, self.cancels, self.twists = [], [], [], []     # (wall time, ...)
        self.poses, self.statuses, self.commands, self.processed = [], [], [], []
        self.state = None
        self.diagnostics = []                                  # (wall time, DiagnosticStatus)
        rospy.Subscriber(NS + "fake_move_base/received", PoseStamped,
                         lambda m: self._goal(self.goals, m.pose))
        rospy.Subscriber(NS + "move_base/goal", MoveBaseActionGoal,
                         lambda m: self._goal(self.sent, m.goal.target_pose.pose))
        rospy.Subscriber(NS + "move_base/cancel", GoalID, lambda _m: self._add(self.cancels, None))
        rospy.Subscriber(NS + "cmd_vel", Twist, lambda m: self._add(self.twists, m))
        rospy.Subscriber(NS + "state", String, self._state)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._diagnostics)
        rospy.Subscriber(NS + "target_pose", PoseStamped, lambda m: self._add(self.poses, m))
        rospy.Subscriber(NS + "target_status", TargetStatus, lambda m: self._add(self.statuses, m))
        rospy.Subscriber(NS + "fuzz/gesture_out", String,
                         lambda m: self._add(self.commands, m.data))
        rospy.Subscriber(NS + "gestures/processed", Header, lambda m: self._add(self.processed, m))

    def _add(self, into, item):
        with self.lock:
            into.append((time.monotonic(), item))

    def _goal(self, into, p):
        self._add(into, (p.position.x, p.position.y, quaternion_yaw(p.orientation)))

    def _state(self, msg):
        self.state = msg.data

    def _diagnostics(self, msg):
        with self.lock:
            self.diagnostics.extend((time.monotonic(), status) for status in msg.status)

    @staticmethod
    def since(items, start):
        return [item for t, item in list(items) if t >= start]

    def status(self, name_part, start, predicate=lambda status, values: True):
        """The first diagnostic status since ``start`` whose name contains ``name_part`` and that
        satisfies ``predicate(status, {key: value})``, or None."""
        with self.lock:
            found = [s for t, s in self.diagnostics if t >= start and name_part in s.name]
        for status in found:
            values = {kv.key: kv.value for kv in status.values}
            if predicate(status, values):
                return status
        return None

    def wait_status(self, name_part, start, predicate, timeout, what):
        return wait_until(lambda: self.status(name_part, start, predicate), timeout, what)


def pose_msg(x, y, stamp, frame="map", z=0.0, w=1.0):
    msg = PoseStamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    msg.pose.orientation.w = w
    return msg


class TargetStream:
    """A good target_pose for the follower at 10 Hz, stamped now, while ``position`` is not None."""

    def __init__(self):
        self.position = None
        self.pub = rospy.Publisher(NS + "fuzz/target_pose", PoseStamped, queue_size=10)
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self):
        while not rospy.core.is_shutdown_requested():
            position = self.position
            if position is not None:
                self.pub.publish(pose_msg(position[0], position[1], rospy.Time.now()))
            time.sleep(0.1)


def camera_info(frame, width, height, stamp, K=None):
    info = CameraInfo(width=width, height=height, distortion_model="plumb_bob")
    info.header.frame_id, info.header.stamp = frame.frame_id, stamp
    scale = np.diag([width / frame.width, height / frame.height, 1.0])
    info.K = (scale @ frame.K).reshape(-1).tolist() if K is None else list(K)
    info.D = [0.0] * 5
    info.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    info.P = [info.K[0], 0, info.K[2], 0, 0, info.K[4], info.K[5], 0, 0, 0, 1, 0]
    return info


class Camera:
    """perception's camera: the real bag frame with the person alone (frame 0, for
    calibration and tracking) at 4 Hz, stamped now, with noise so no two frames are
    identical; :meth:`send` for bad ones."""

    def __init__(self):
        self.frames = rgbd_bags.load_frames()
        self.frame = self.frames[0]
        self.running = True
        self.rng = np.random.default_rng(0)
        self.pub_rgb = rospy.Publisher(NS + "camera/color/image_raw", Image, queue_size=2)
        self.pub_depth = rospy.Publisher(NS + "camera/aligned_depth_to_color/image_raw", Image,
                                         queue_size=2)
        self.pub_info = rospy.Publisher(NS + "camera/color/camera_info", CameraInfo, queue_size=2)
        threading.Thread(target=self._run, daemon=True).start()

    def good(self, stamp=None):
        """(colour, depth, camera_info) of the good frame at ``stamp`` (now)."""
        f = self.frame
        stamp = rospy.Time.now() if stamp is None else stamp
        rgb = np.clip(f.rgb + self.rng.normal(0.0, 2.0, f.rgb.shape), 0, 255).astype(np.uint8)
        depth = np.nan_to_num(f.depth * 1000.0, nan=0.0).astype(np.uint16)
        return (image_msg(rgb, "rgb8", f.frame_id, stamp),
                image_msg(depth, "16UC1", f.frame_id, stamp),
                camera_info(f, f.width, f.height, stamp))

    def send(self, colour, depth, info):
        self.pub_info.publish(info)
        self.pub_rgb.publish(colour)
        self.pub_depth.publish(depth)

    def _run(self):
        while not rospy.core.is_shutdown_requested():
            if self.running:
                try:
                    self.send(*self.good())
                except rospy.ROSException:      # the clock is not running yet / shutting down
                    pass
            time.sleep(0.25)


class GestureInputs:
    """gesture_node's inputs: target_roi at 10 Hz while ``box`` is set, landmark rows, images."""

    def __init__(self, rows):
        # class name -> real landmark rows (21 x 2, normalised)
        self.rows = rows
        self.box = None
        self.roi = rospy.Publisher(NS + "fuzz/target_roi", RegionOfInterest, queue_size=1)
        self.landmarks = rospy.Publisher(NS + "fuzz/hand_landmarks", Float32MultiArray,
                                         queue_size=50)
        self.image = rospy.Publisher(NS + "fuzz/gesture_image", Image, queue_size=5)
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self):
        while not rospy.core.is_shutdown_requested():
            box = self.box
            if box is not None:
                self.roi.publish(RegionOfInterest(x_offset=box[0], y_offset=box[1], width=box[2],
                                                  height=box[3]))
            time.sleep(0.1)

    @staticmethod
    def message(values, dims=None):
        from std_msgs.msg import MultiArrayDimension
        msg = Float32MultiArray()
        if dims:
            msg.layout.dim = [MultiArrayDimension(str(i), int(d), 0) for i, d in enumerate(dims)]
        msg.data = [float(v) for v in values]
        return msg

    def hand(self, name, k, wrist=(320.0, 200.0)):
        """One real hand of class ``name`` (row k) at ``wrist``, as the simulator sends it."""
        row = self.rows[name][k % len(self.rows[name])]
        return self.message((np.asarray(wrist) + 90.0 * np.asarray(row)).ravel(), [1, 21, 2])

    def show(self, name, frames):
        for k in range(frames):
            self.landmarks.publish(self.hand(name, k))
            time.sleep(0.05)

    def lose_hand(self):
        self.landmarks.publish(Float32MultiArray())
        time.sleep(0.2)


def finite_goal(goal):
    return all(math.isfinite(v) for v in goal)
