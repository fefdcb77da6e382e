#!/usr/bin/env python3
"""rostest node for laser_node: scans of the simulator's scanner (followme.sim.laser, real leg
model in the node), real tf2, then perception's target confirmed and lost, then bad input.

The robot stands at (1, 0.5, yaw 0) in map (a static tf map -> base_link published here;
base_link -> laser is the identity). A person walks back and forth 2 m to its left (45 to 127 deg:
in the laser's 270 deg, never in the camera's 60 deg) at 0.4 m/s; the scans are cast at 15 Hz
from where the person is at the stamp. In order:
1. laser_people has a pose near the person (map frame);
2. target_pose + target_status seen (same stamps, the person's position) -> fused_target_pose
   near the person; then the confirmations stop and fused_target_pose goes on following the
   person for more than ~camera_timeout (the laser alone keeps the target);
3. bad scans (zero stamp, a frame without tf, NaN angles, no ranges) and a NaN target_pose:
   named on /diagnostics, and the node still tracks (laser_people near the person again).
"""
import math
import threading
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped, TransformStamped
from sensor_msgs.msg import LaserScan

from followme.msg import TargetStatus
from followme.ros.conversions import yaw_quaternion
from followme.sim.laser import LaserRenderer
from followme.sim.laser_spec import LaserSpec
from followme.sim.people import PersonState, body
from followme.sim.scenario import Clothing, Material, PersonSpec

ROBOT = (1.0, 0.5, 0.0)
SPEED = 0.4
NEAR = 0.25            # m: a pose this close to the person is the person
SPEC = PersonSpec("p", True, 1.75, 0.0, 0.0, (), ((0.0, 0.0),), (0.0,),
                  Clothing(Material((200, 30, 30)), Material((30, 30, 120))))


def transform(parent, child, x, y, yaw):
    t = TransformStamped()
    t.header.stamp = rospy.Time.now()
    t.header.frame_id, t.child_frame_id = parent, child
    t.transform.translation.x, t.transform.translation.y = x, y
    t.transform.rotation = yaw_quaternion(yaw)
    return t


class Scene:
    """The person, the scanner publishing at 15 Hz, and recorders of the node's outputs."""

    def __init__(self):
        self.renderer = LaserRenderer(LaserSpec(x=0.0), [])
        self.start = rospy.get_time()
        self.bad = None                  # a function that spoils the next scan, or None
        self.lock = threading.RLock()
        self.people, self.fused, self.diagnostics = [], [], []
        self.scan_pub = rospy.Publisher("/followme/scan", LaserScan, queue_size=5)
        self.pose_pub = rospy.Publisher("/followme/target_pose", PoseStamped, queue_size=5)
        self.status_pub = rospy.Publisher("/followme/target_status", TargetStatus, queue_size=5)
        rospy.Subscriber("/followme/laser_people", PoseArray, lambda m: self._add(self.people, m))
        rospy.Subscriber("/followme/fused_target_pose", PoseStamped, lambda m: self._add(self.fused, m))
        rospy.Subscriber("/diagnostics", DiagnosticArray, lambda m: self._add(self.diagnostics, m))
        self.timer = rospy.Timer(rospy.Duration(1.0 / 15.0), self.publish_scan)

    def _add(self, where, msg):
        with self.lock:
            where.append((rospy.get_time(), msg))

    def person(self, t):
        """(x, y) in map at ROS time ``t``: walking +x along y = 2.5, back and forth over 3 m."""
        d = SPEED * (t - self.start)
        phase = d % 6.0
        return (-0.5 + (phase if phase < 3.0 else 6.0 - phase), 2.5), d

    def publish_scan(self, _event):
        stamp = rospy.Time.now()
        (x, y), d = self.person(stamp.to_sec())
        # the person in the robot's (= laser's) frame
        c, s = math.cos(ROBOT[2]), math.sin(ROBOT[2])
        lx, ly = c * (x - ROBOT[0]) + s * (y - ROBOT[1]), -s * (x - ROBOT[0]) + c * (y - ROBOT[1])
        parts = body(SPEC, PersonState(lx, ly, -ROBOT[2], True, d, None), 1)[0]
        ranges = self.renderer.ranges((0.0, 0.0, 0.0), parts)
        spec = self.renderer.spec
        msg = LaserScan(angle_min=spec.angle_min, angle_max=spec.angle_min + spec.angle_increment * (len(ranges) - 1),
                        angle_increment=spec.angle_increment, range_min=spec.min_range, range_max=spec.max_range,
                        ranges=ranges.tolist())
        msg.header.stamp, msg.header.frame_id = stamp, "laser"
        bad, self.bad = self.bad, None
        if bad is not None:
            bad(msg)
        self.scan_pub.publish(msg)

    def confirm(self):
        """perception's target_pose and a seen target_status of one frame at the person."""
        stamp = rospy.Time.now()
        (x, y), _ = self.person(stamp.to_sec())
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = stamp, "map"
        pose.pose.position.x, pose.pose.position.y, pose.pose.orientation.w = x, y, 1.0
        status = TargetStatus(calibrated=True, seen=True, tracking=True)
        status.header.stamp, status.header.frame_id = stamp, "map"
        self.pose_pub.publish(pose)
        self.status_pub.publish(status)

    def near(self, msg):
        """The distance of a pose (PoseStamped) or the nearest of a PoseArray to the person at its stamp."""
        (x, y), _ = self.person(msg.header.stamp.to_sec())
        poses = msg.poses if isinstance(msg, PoseArray) else [msg.pose]
        return min((math.hypot(p.position.x - x, p.position.y - y) for p in poses), default=math.inf)

    def wait(self, what, timeout=20.0):
        deadline = rospy.get_time() + timeout
        while rospy.get_time() < deadline and not rospy.is_shutdown():
            with self.lock:
                if what():
                    return True
            rospy.sleep(0.05)
        return False

    def laser_message(self):
        with self.lock:
            for _t, array in reversed(self.diagnostics):
                for status in array.status:
                    if status.name.endswith("followme: laser"):
                        return status.message
        return ""


class LaserNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_laser_node")
        cls.tf = tf2_ros.StaticTransformBroadcaster()
        cls.tf.sendTransform([transform("map", "base_link", *ROBOT), transform("base_link", "laser", 0.0, 0.0, 0.0)])
        cls.scene = Scene()

    def test_1_laser_people_near_the_person(self):
        scene = self.scene
        self.assertTrue(scene.wait(lambda: sum(scene.near(m) < NEAR for _t, m in scene.people[-30:]) >= 10, 40.0),
                        f"laser_people: {[round(self.scene.near(m), 2) for _t, m in scene.people[-10:]]}")

    def test_2_fused_target_confirmed_then_held_by_the_laser(self):
        scene = self.scene
        for _ in range(10):
            scene.confirm()
            rospy.sleep(0.1)
        self.assertTrue(scene.wait(lambda: scene.fused and scene.near(scene.fused[-1][1]) < NEAR),
                        "no fused_target_pose at the person")
        last_confirmation = rospy.get_time()
        # no more confirmations: the laser alone keeps the target (camera_timeout 0.5 s)
        self.assertTrue(scene.wait(lambda: scene.fused[-1][0] > last_confirmation + 2.0))
        held = [m for t, m in scene.fused if t > last_confirmation + 1.0]
        self.assertGreater(len(held), 5)
        errors = [scene.near(m) for m in held]
        self.assertLess(float(np.mean(errors)), 0.15, errors)
        stamps = [m.header.stamp.to_sec() for _t, m in scene.fused]
        self.assertEqual(stamps, sorted(stamps), "fused_target_pose stamps went back")

    def test_3_bad_input_is_named_and_the_node_keeps_tracking(self):
        scene = self.scene

        def zero_stamp(msg):
            msg.header.stamp = rospy.Time(0)

        def no_tf(msg):
            msg.header.frame_id = "nowhere"

        def nan_angle(msg):
            msg.angle_increment = float("nan")

        def no_ranges(msg):
            msg.ranges = []

        for spoil, words in ((zero_stamp, "not a time"), (no_tf, "nowhere"), (nan_angle, "angle_increment"),
                             (no_ranges, "ranges")):
            scene.bad = spoil
            self.assertTrue(scene.wait(lambda words=words: words in scene.laser_message()),
                            f"{spoil.__name__}: diagnostics say {scene.laser_message()!r}")
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = rospy.Time.now(), "map"
        pose.pose.position.x = float("nan")
        scene.pose_pub.publish(pose)
        self.assertTrue(scene.wait(lambda: "target_pose" in scene.laser_message()), scene.laser_message())
        since = rospy.get_time()
        self.assertTrue(scene.wait(lambda: sum(scene.near(m) < NEAR for t, m in scene.people if t > since) >= 5),
                        "no laser_people near the person after the bad input")


if __name__ == "__main__":
    rostest.rosrun("followme", "test_laser_node", LaserNodeTest)
