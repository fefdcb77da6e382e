#!/usr/bin/env python3
"""rostest node for laser_node: scans of the simulator's scanner (followme.sim.laser, real leg
model in the node), real tf2, then perception's target confirmed and lost, then bad input.

The robot stands at (1, 0.5, yaw 0) in map (a static tf map -> base_link published here;
base_link -> laser is the identity). A person walks back and forth 2 m to its left (45 to 127 deg:
in the laser's 270 deg, never in the camera's 60 deg) at 0.4 m/s; the scans are cast at 15 Hz
from where the person is at the stamp. In order:
1. laser_people has a pose near the person (map frame);
2. target_pose + target_status seen (same stamps, the person's position) -> fused_target_pose
   near the person; then the confirmations stop while perception runs on (target_status, not
   seen, at 10 Hz) and fused_target_pose goes on following the person for more than
   ~camera_timeout (the laser alone keeps the target);
3. bad scans (zero stamp, a frame without tf, NaN angles, no ranges) and a NaN target_pose:
   named on /diagnostics, and the node still tracks (laser_people near the person again);
4. perception goes silent (no target_status: killed, camera out): the hold ends, no
   fused_target_pose stamped more than ~perception_timeout after its last frame;
5. re-confirmed, then perception's own diagnostics in error: the association ends and the laser
   holds nothing while statuses still come; well again and a confirmation: fused again.
"""
import math
import threading
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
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
PERCEPTION_TIMEOUT = 0.5   # s, laser_node's default ~perception_timeout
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
        self.alive = False               # perception "running": unseen target_status at 10 Hz
        self.last_status = None          # stamp (s) of the last target_status published
        self.lock = threading.RLock()
        self.people, self.fused, self.diagnostics = [], [], []
        self.scan_pub = rospy.Publisher("/followme/scan", LaserScan, queue_size=5)
        self.pose_pub = rospy.Publisher("/followme/target_pose", PoseStamped, queue_size=5)
        self.status_pub = rospy.Publisher("/followme/target_status", TargetStatus, queue_size=5)
        rospy.Subscriber("/followme/laser_people", PoseArray, lambda m: self._add(self.people, m))
        rospy.Subscriber("/followme/fused_target_pose", PoseStamped,
                         lambda m: self._add(self.fused, m))
        rospy.Subscriber("/diagnostics", DiagnosticArray, lambda m: self._add(self.diagnostics, m))
        self.diagnostics_pub = rospy.Publisher("/diagnostics", DiagnosticArray, queue_size=5)
        self.timer = rospy.Timer(rospy.Duration(1.0 / 15.0), self.publish_scan)
        self.status_timer = rospy.Timer(rospy.Duration(0.1), self.publish_status)

    def publish_status(self, _event):
        """perception processing a frame in which it does not see the target."""
        with self.lock:
            if not self.alive:
                return
            status = TargetStatus(calibrated=True, seen=False, tracking=False)
            status.header.stamp, status.header.frame_id = rospy.Time.now(), "map"
            self.status_pub.publish(status)
            self.last_status = status.header.stamp.to_sec()

    def perception_diagnostics(self, level, message):
        """perception's own diagnostics (its hardware id, laser_node's default
        ~perception_hardware_id)."""
        array = DiagnosticArray()
        array.header.stamp = rospy.Time.now()
        array.status = [DiagnosticStatus(level=level, name="perception: target", message=message,
                                         hardware_id="followme perception")]
        self.diagnostics_pub.publish(array)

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
        msg = LaserScan(angle_min=spec.angle_min,
                        angle_max=spec.angle_min + spec.angle_increment * (len(ranges) - 1),
                        angle_increment=spec.angle_increment, range_min=spec.min_range,
                        range_max=spec.max_range, ranges=ranges.tolist())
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
        with self.lock:
            self.pose_pub.publish(pose)
            self.status_pub.publish(status)
            self.last_status = stamp.to_sec()

    def near(self, msg):
        """The distance of a pose (PoseStamped) or the nearest of a PoseArray to the person
        at its stamp."""
        (x, y), _ = self.person(msg.header.stamp.to_sec())
        poses = msg.poses if isinstance(msg, PoseArray) else [msg.pose]
        return min((math.hypot(p.position.x - x, p.position.y - y) for p in poses),
                   default=math.inf)

    def wait(self, what, timeout=20.0):
        deadline = rospy.get_time() + timeout
        while rospy.get_time() < deadline and not rospy.is_shutdown():
            with self.lock:
                if what():
                    return True
            rospy.sleep(0.05)
        return False

    def laser_status(self, index=-1):
        """laser_node's diagnostics status, the ``index``-th of those received (None: none yet)."""
        with self.lock:
            mine = [s for _t, a in self.diagnostics for s in a.status
                    if s.name.endswith("followme: laser")]
        return mine[index] if len(mine) >= abs(index) else None

    def laser_message(self):
        status = self.laser_status()
        return status.message if status is not None else ""

    def laser_values(self, status):
        return {v.key: v.value for v in status.values}

    def laser_statuses(self):
        with self.lock:
            return [s for _t, a in self.diagnostics for s in a.status
                    if s.name.endswith("followme: laser")]

    def laser_holds_nothing(self, released):
        """None when the node released the target (``released`` in its 'last release') and, over
        the next five of its diagnostics, published no target ('fused' and 'laser' counts still)
        while it processed scans; else what went wrong."""
        def last_release():
            statuses = self.laser_statuses()
            return statuses and released in self.laser_values(statuses[-1]).get("last release", "")

        if not self.wait(last_release):
            return f"never released for {released!r}: {self.laser_message()!r}"
        first = len(self.laser_statuses())
        if not self.wait(lambda: len(self.laser_statuses()) >= first + 5):
            return "no more diagnostics"
        statuses = self.laser_statuses()
        before, after = (self.laser_values(statuses[first - 1]),
                         self.laser_values(statuses[first + 4]))
        if int(after["scans"]) <= int(before["scans"]):
            return f"no scans processed: {before} -> {after}"
        moved = {k: (before[k], after[k]) for k in ("fused", "laser") if before[k] != after[k]}
        return f"targets still published after the release: {moved}" if moved else None


class LaserNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_laser_node")
        cls.tf = tf2_ros.StaticTransformBroadcaster()
        cls.tf.sendTransform([transform("map", "base_link", *ROBOT),
                              transform("base_link", "laser", 0.0, 0.0, 0.0)])
        cls.scene = Scene()

    def test_1_laser_people_near_the_person(self):
        scene = self.scene
        self.assertTrue(
            scene.wait(lambda: sum(scene.near(m) < NEAR for _t, m in scene.people[-30:]) >= 10,
                       40.0),
            f"laser_people: {[round(self.scene.near(m), 2) for _t, m in scene.people[-10:]]}")

    def test_2_fused_target_confirmed_then_held_by_the_laser(self):
        scene = self.scene
        self._confirm()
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

        for spoil, words in ((zero_stamp, "not a time"), (no_tf, "nowhere"),
                             (nan_angle, "angle_increment"), (no_ranges, "ranges")):
            scene.bad = spoil
            self.assertTrue(scene.wait(lambda words=words: words in scene.laser_message()),
                            f"{spoil.__name__}: diagnostics say {scene.laser_message()!r}")
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = rospy.Time.now(), "map"
        pose.pose.position.x = float("nan")
        scene.pose_pub.publish(pose)
        self.assertTrue(scene.wait(lambda: "target_pose" in scene.laser_message()),
                        scene.laser_message())
        since = rospy.get_time()
        self.assertTrue(scene.wait(lambda: sum(scene.near(m) < NEAR
                                               for t, m in scene.people if t > since) >= 5),
                        "no laser_people near the person after the bad input")


    def test_4_a_silent_perception_ends_the_hold(self):
        scene = self.scene
        self._confirm_and_hold()
        with scene.lock:
            scene.alive = False  # perception killed / its camera out: no target_status
            last = scene.last_status
        problem = scene.laser_holds_nothing("silent")
        self.assertIsNone(problem, problem)
        with scene.lock:
            late = [m.header.stamp.to_sec() - last for _t, m in scene.fused
                    if m.header.stamp.to_sec() > last + PERCEPTION_TIMEOUT + 1e-6]
        self.assertEqual(late, [],
                         "fused_target_pose stamped this long after perception's last frame")

    def test_5_perception_in_error_ends_the_association(self):
        scene = self.scene
        self._confirm_and_hold()
        scene.perception_diagnostics(DiagnosticStatus.ERROR, "tf to map failing")
        problem = scene.laser_holds_nothing("tf to map failing")      # statuses still arriving
        self.assertIsNone(problem, problem)
        scene.perception_diagnostics(DiagnosticStatus.OK, "profile loaded")
        rospy.sleep(0.3)
        since = rospy.get_time()
        for _ in range(5):
            scene.confirm()
            rospy.sleep(0.1)
        self.assertTrue(scene.wait(lambda: any(t > since and scene.near(m) < NEAR
                                               for t, m in scene.fused)),
                        f"not fused again once perception is well: {scene.laser_message()!r}")
        self.assertIn(scene.laser_values(scene.laser_status())["last release"],
                      ("none", "tf to map failing"), "a release after the re-confirmation")

    def _confirm(self):
        """Perception alive, and the camera confirms the target for 1 s."""
        with self.scene.lock:
            self.scene.alive = True
        for _ in range(10):
            self.scene.confirm()
            rospy.sleep(0.1)

    def _confirm_and_hold(self):
        """Confirmed, then held by the laser alone (camera_timeout 0.5 s) with perception alive."""
        scene = self.scene
        self._confirm()
        last_confirmation = rospy.get_time()
        self.assertTrue(scene.wait(lambda: any(t > last_confirmation + 1.5 and scene.near(m) < NEAR
                                               for t, m in scene.fused)),
                        f"not held: {scene.laser_message()!r}")


if __name__ == "__main__":
    rostest.rosrun("followme", "test_laser_node", LaserNodeTest)
