#!/usr/bin/env python3
"""rostest node for follower_node: one scenario, in order, against fake_move_base.py.

The robot stands still at (1, 1, yaw 0.3) in map (a static tf map -> base_link published here);
map -> odom is a pure (1, 0) shift. The defaults of follower_node.PARAMETERS (config/follower.yaml
overrides none): d_safe 1.26 m, follow distance 1.5 m, t_exp 3 s; the launch file shortens the
search step period to 0.5 s (8 steps of 45 deg). No /map until test_6 publishes one (latched), and
no target_status until test_6 (before it, every target_pose counts as a sighting). test_8 publishes
the frames itself: each target_status is one control step, answered on follower/processed.
"""
import math
import threading
import time
import unittest

import rospy
import rostest
import tf2_ros
from actionlib_msgs.msg import GoalID
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Point, Pose, PoseArray, PoseStamped, TransformStamped
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker

from followme.core.follower import navigation
from followme.msg import TargetStatus
from followme.ros.conversions import quaternion_yaw, yaw_quaternion

ROBOT = (1.0, 1.0, 0.3)
ODOM_IN_MAP = (1.0, 0.0)
FOLLOW_DISTANCE = 1.5
D_SAFE = 1.4 * 0.3 * 3.0
T_EXP = 3.0
TARGET_TIMEOUT = 1.0   # ~target_timeout: no target_pose for this long = no target


def standoff(target):
    dx, dy = target[0] - ROBOT[0], target[1] - ROBOT[1]
    gap = math.hypot(dx, dy)
    return (target[0] - FOLLOW_DISTANCE * dx / gap, target[1] - FOLLOW_DISTANCE * dy / gap,
            math.atan2(dy, dx))


def angle_diff(a, b):
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def static_transform(parent, child, x, y, yaw):
    t = TransformStamped()
    t.header.stamp = rospy.Time.now()
    t.header.frame_id, t.child_frame_id = parent, child
    t.transform.translation.x, t.transform.translation.y = x, y
    t.transform.rotation = yaw_quaternion(yaw)
    return t


class World:
    """The test's side: tf, a target publisher at 10 Hz, and recorders of what the node does."""

    def __init__(self):
        self.lock = threading.Lock()
        self.goals = []          # (receive time, (x, y, yaw), frame) from fake_move_base
        self.cancels = []        # receive times of move_base/cancel
        self.state = None
        self.follower_status = None
        self.target = None       # (x, y, frame) published at 10 Hz, or None
        self.seen = None         # with each target_pose a target_status of the same stamp saying
        #                          this (without a target: not seen); None: no target_status
        self.tf = tf2_ros.StaticTransformBroadcaster()
        self.tf.sendTransform([static_transform("map", "base_link", *ROBOT),
                               static_transform("map", "odom", ODOM_IN_MAP[0], ODOM_IN_MAP[1], 0)])
        self.target_pub = rospy.Publisher("target_pose", PoseStamped, queue_size=1)
        self.gesture_pub = rospy.Publisher("gesture", String, queue_size=1)
        self.status_pub = rospy.Publisher("target_status", TargetStatus, queue_size=5)
        rospy.Subscriber("fake_move_base/received", PoseStamped, self.on_goal)
        rospy.Subscriber("move_base/cancel", GoalID, self.on_cancel)
        rospy.Subscriber("state", String, self.on_state)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics)
        rospy.Timer(rospy.Duration(0.1), self.publish_target)

    def on_goal(self, msg):
        p = msg.pose
        with self.lock:
            self.goals.append((time.monotonic(),
                               (p.position.x, p.position.y, quaternion_yaw(p.orientation)),
                               msg.header.frame_id))

    def on_cancel(self, _msg):
        with self.lock:
            self.cancels.append(time.monotonic())

    def on_state(self, msg):
        self.state = msg.data

    def on_diagnostics(self, msg):
        for status in msg.status:
            if status.name.endswith("followme: follower"):
                self.follower_status = status

    def values(self):
        status = self.follower_status
        return {} if status is None else {kv.key: kv.value for kv in status.values}

    def publish_target(self, _event):
        target, stamp = self.target, rospy.Time.now()
        if target is None:
            # perception goes on reporting frames without the target
            if self.seen is not None:
                self.publish_status(stamp, False, tracking=False)
            return
        msg = PoseStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = target[2]
        msg.pose.position.x, msg.pose.position.y = target[0], target[1]
        msg.pose.orientation.w = 1.0
        self.target_pub.publish(msg)
        if self.seen is not None:
            self.publish_status(msg.header.stamp, self.seen)

    def publish_status(self, stamp, seen, tracking=True):
        status = TargetStatus(calibrated=True, seen=seen, tracking=tracking)
        status.header.stamp, status.header.frame_id = stamp, "map"
        self.status_pub.publish(status)

    def goals_since(self, start):
        with self.lock:
            return [g for g in self.goals if g[0] >= start]


def wait_until(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not rospy.is_shutdown():
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout:.1f} s waiting for {what}")


class FollowerNodeTest(unittest.TestCase):
    world = None

    @classmethod
    def setUpClass(cls):
        cls.world = World()

    def assertGoal(self, goal, expected, places=3):
        (_, (x, y, yaw), frame) = goal
        self.assertEqual(frame, "map")
        self.assertAlmostEqual(x, expected[0], places=places)
        self.assertAlmostEqual(y, expected[1], places=places)
        self.assertLess(angle_diff(yaw, expected[2]), 1e-3)

    def test_1_runs_and_reports_without_move_base(self):
        w = self.world
        wait_until(lambda: w.state == "Steady", 20, "state Steady (latched)")
        wait_until(lambda: w.values().get("tf ok") == "True", 20, "diagnostics with tf ok")
        self.assertEqual(w.values()["move_base connected"], "False")
        self.assertEqual(w.follower_status.level, DiagnosticStatus.WARN)
        self.assertIn("move_base not connected", w.follower_status.message)
        marker = rospy.wait_for_message("safety_circle", Marker, timeout=10)
        self.assertEqual(marker.header.frame_id, "map")
        self.assertEqual(marker.type, Marker.LINE_STRIP)
        first = marker.points[0]
        self.assertAlmostEqual(math.hypot(first.x - ROBOT[0], first.y - ROBOT[1]), D_SAFE, 3)
        self.assertEqual(w.goals, [])

    def test_2_follow_gesture_with_far_target_sends_the_standoff_goal(self):
        w = self.world
        rospy.ServiceProxy("fake_move_base/start", Trigger)()
        wait_until(lambda: w.values().get("move_base connected") == "True", 20,
                   "the node to connect to move_base once it is there")
        w.target = (5.0, 4.0, "map")
        start = time.monotonic()
        while w.state != "Follow" and time.monotonic() - start < 10:
            w.gesture_pub.publish(String(data="follow"))
            time.sleep(0.2)
        self.assertEqual(w.state, "Follow")
        wait_until(lambda: w.goals_since(start), 5, "a goal")
        goal = w.goals_since(start)[0]
        self.assertGoal(goal, (3.8, 3.1, math.atan2(3.0, 4.0)))
        rospy.loginfo("stand-off goal %s for target (5, 4), robot %s", goal[1], ROBOT)

    def test_3_aborted_goal_is_retried_with_backoff(self):
        w = self.world
        rospy.ServiceProxy("fake_move_base/abort_next", Trigger)()
        start = time.monotonic()
        w.target = (4.0, 6.0, "odom")           # (5, 6) in map: moved 2 m, a new goal at once
        wait_until(lambda: len(w.goals_since(start)) >= 2, 5, "a goal and its retry")
        first, retry = w.goals_since(start)[:2]
        expected = standoff((4.0 + ODOM_IN_MAP[0], 6.0 + ODOM_IN_MAP[1]))
        self.assertGoal(first, expected)
        self.assertGoal(retry, expected)
        gap = retry[0] - first[0]
        rospy.loginfo("aborted goal %s retried after %.2f s", first[1], gap)
        self.assertGreater(gap, 0.4)
        self.assertLess(gap, 1.5)
        wait_until(lambda: w.values().get("goal failures") == "1", 5, "the failure reported")

    def test_4_target_inside_the_safety_circle_cancels_and_keeps_following(self):
        w = self.world
        start = time.monotonic()
        w.target = (1.5, 1.5, "map")            # 0.71 m from the robot, d_safe 1.26 m
        wait_until(lambda: any(t >= start for t in w.cancels), 5, "a cancel")
        time.sleep(1.0)
        self.assertEqual(w.state, "Follow")
        self.assertEqual(w.goals_since(start), [])

    def test_5_expired_target_cancels_rotates_and_gives_up_after_a_full_turn(self):
        w = self.world
        start = time.monotonic()
        w.target = (5.0, 4.0, "map")            # out of the circle: a goal again
        wait_until(lambda: w.goals_since(start), 5, "a goal after leaving the circle")
        self.assertGoal(w.goals_since(start)[0], (3.8, 3.1, math.atan2(3.0, 4.0)))
        w.target = None
        lost = time.monotonic()
        wait_until(lambda: w.state == "Search", TARGET_TIMEOUT + 3, "Search after target_timeout")
        waited = time.monotonic() - lost
        self.assertGreater(waited, TARGET_TIMEOUT - 0.3)
        # the cancel and the state are separate topics: under load the state can arrive first
        expired = lost + TARGET_TIMEOUT - 0.3
        wait_until(lambda: any(t >= expired for t in w.cancels), 5, "a cancel on expiry")
        cancels = [t for t in w.cancels if t >= expired]
        wait_until(lambda: w.state == "Steady", 10, "Steady after a full turn")
        rotations = w.goals_since(cancels[0])
        # the target was last seen on the left (bearing 0.34 rad): face it, then +45 deg steps,
        # one full turn in all, every goal at the robot's position
        plan = navigation.search_rotation_plan(math.atan2(3.0, 4.0) - ROBOT[2], math.pi / 4)
        self.assertEqual(len(rotations), len(plan))
        self.assertAlmostEqual(plan[0], math.atan2(3.0, 4.0) - ROBOT[2])
        for k, goal in enumerate(rotations, start=1):
            self.assertGoal(goal, (ROBOT[0], ROBOT[1], ROBOT[2] + sum(plan[:k])))
        rospy.loginfo("search after %.2f s without target: %d rotation goals over %.2f s",
                      waited, len(rotations), rotations[-1][0] - rotations[0][0])

    def test_6_with_a_map_the_search_first_goes_to_where_the_target_was_last_seen(self):
        w = self.world
        wait_until(lambda: w.values().get("search map", "").startswith("none on /map"), 5,
                   "diagnostics saying there is no map")
        grid = OccupancyGrid()                  # 12 m x 10 m from (-2, -3), walls on the border
        grid.header.frame_id, grid.header.stamp = "map", rospy.Time.now()
        grid.info.resolution, grid.info.width, grid.info.height = 0.05, 240, 200
        grid.info.origin.position.x, grid.info.origin.position.y = -2.0, -3.0
        grid.info.origin.orientation.w = 1.0
        cells = [[100 if r in (0, 199) or c in (0, 239) else 0 for c in range(240)]
                 for r in range(200)]
        grid.data = [v for row in cells for v in row]
        map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        map_pub.publish(grid)
        wait_until(lambda: "240 x 200 cells" in w.values().get("search map", ""), 10,
                   "the map taken")
        # perception's target_status from now on: seen, with the same stamp as each target_pose
        w.seen = True
        w.target = (5.0, 4.0, "map")
        start = time.monotonic()
        while w.state != "Follow" and time.monotonic() - start < 10:
            w.gesture_pub.publish(String(data="follow"))
            time.sleep(0.2)
        self.assertEqual(w.state, "Follow")
        wait_until(lambda: w.values().get("sightings from") == "target_status seen", 5,
                   "sightings from target_status")
        # a target_status 10 s in the future is rejected and named on /diagnostics
        w.publish_status(rospy.Time.now() + rospy.Duration(10.0), True)
        wait_until(lambda: "target_status" in w.values().get("rejected inputs", ""), 5,
                   "the future status rejected")
        # a laser's people: counted on /diagnostics (the search's Glance and d_safe use them);
        # another frame is rejected. Far from the target's way, they change none of the goals below.
        laser_pub = rospy.Publisher("laser_people", PoseArray, queue_size=1)
        wait_until(lambda: laser_pub.get_num_connections() > 0, 5,
                   "the follower subscribed to laser_people")
        people = PoseArray(poses=[Pose(position=Point(x=-1.5, y=y)) for y in (-2.5, 2.5)])
        people.header.frame_id = "odom"
        laser_pub.publish(people)
        wait_until(lambda: "laser_people" in w.values().get("rejected inputs", ""), 5,
                   "laser_people in odom rejected")
        people.header.frame_id = "map"
        start = time.monotonic()
        while (not w.values().get("laser people", "").startswith("2 on")
               and time.monotonic() - start < 5):
            people.header.stamp = rospy.Time.now()
            laser_pub.publish(people)           # within ~people_timeout of the diagnostics
            time.sleep(0.1)
        self.assertTrue(w.values().get("laser people", "").startswith("2 on"), w.values())
        # the target walks +x at 0.5 m/s for 2 s, then is lost: re-identified up to (5.5, 4), then
        # perception's extrapolation
        for k in range(1, 21):
            w.seen = k <= 10
            w.target = (5.0 + 0.05 * k, 4.0, "map")
            time.sleep(0.3 if k == 10 else 0.1)   # (5.5, 4) goes out seen at least twice
        w.target = None
        lost = time.monotonic()
        wait_until(lambda: w.state == "Search", TARGET_TIMEOUT + 3, "Search after target_timeout")
        wait_until(lambda: w.goals_since(lost + TARGET_TIMEOUT - 0.3), 3, "a search goal")
        goal = w.goals_since(lost + TARGET_TIMEOUT - 0.3)[0]
        (_, (x, y, yaw), frame) = goal
        self.assertEqual(frame, "map")
        # the last sighting, not the last (extrapolated) pose at (6, 4)
        self.assertLess(math.hypot(x - 5.5, y - 4.0), 0.2,
                        f"search goal {goal[1]} is not the last seen spot")
        self.assertTrue(w.values().get("last sighting", "").startswith("(5.50, 4.00)"), w.values())
        self.assertLess(angle_diff(yaw, 0.0), 0.3, "the goal does not face the way the target went")
        wait_until(lambda: w.values().get("search step") == "LastSeen", 3,
                   "search step LastSeen on diagnostics")
        # re-identified: the search goal is cancelled at once and following resumes
        found = time.monotonic()
        w.seen = True
        w.target = (6.5, 4.0, "map")
        wait_until(lambda: w.state == "Follow", 3, "Follow on re-identification")
        self.assertTrue([t for t in w.cancels if t >= found], "no cancel on re-identification")
        wait_until(lambda: w.goals_since(found), 3, "the stand-off goal")
        self.assertGoal(w.goals_since(found)[0], standoff((6.5, 4.0)))
        rospy.loginfo("moving search: goal %s %.2f s after the loss; "
                      "Follow %.2f s after re-identification",
                      goal[1], goal[0] - lost, time.monotonic() - found)

    def test_7_with_perception_silent_the_search_only_turns_in_place(self):
        w = self.world
        wait_until(lambda: w.state == "Follow", 5, "Follow (test_6's end)")
        # perception stops reporting (camera outage): no target_status and no target_pose
        w.seen = None
        w.target = None
        lost = time.monotonic()
        wait_until(lambda: w.state == "Search", TARGET_TIMEOUT + 3, "Search after target_timeout")
        wait_until(lambda: any(self._at_robot(g) for g in w.goals_since(lost)), 3,
                   "a rotation goal")
        wait_until(lambda: w.values().get("perception reporting", "").startswith("no"), 3,
                   "diagnostics: silent")
        time.sleep(1.0)
        # rotations in place, or test_6's stand-off goal re-sent
        for goal in w.goals_since(lost):
            self.assertTrue(self._at_robot(goal)
                            or math.dist(goal[1][:2], standoff((6.5, 4.0))[:2]) < 1e-3,
                            f"a drive goal {goal[1]} with perception silent")
        self.assertNotEqual(w.values().get("search step"), "LastSeen")

    def test_8_each_target_status_is_stepped_with_its_own_pose_and_answered_on_processed(self):
        w = self.world
        w.seen = w.target = None                # the test publishes the frames itself from here on
        answers = []                            # (receive time, stamp, seq) of follower/processed
        rospy.Subscriber("follower/processed", Header,
                         lambda m: answers.append((time.monotonic(), m.stamp, m.seq)))

        def answered(stamp):
            return [t for t, s, _ in list(answers) if s == stamp]

        # the answer's count of goal and cancel messages sent so far
        def sent(stamp):
            return [n for _, s, n in list(answers) if s == stamp][0]

        def frame(x, y):
            stamp = rospy.Time.now()
            w.target_pub.publish(self._pose(x, y, stamp))
            w.publish_status(stamp, True)
            return stamp

        start = time.monotonic()
        while w.state != "Follow" and time.monotonic() - start < 10:
            frame(5.0, 4.0)
            w.gesture_pub.publish(String(data="follow"))
            time.sleep(0.1)
        self.assertEqual(w.state, "Follow")
        stamp = frame(5.0, 4.0)
        wait_until(lambda: answered(stamp), 5, "the answer to a frame")
        before = sent(stamp)
        self.assertGreater(before, 0,
                           "the answer does not count the goals sent (test_2..7 sent some)")
        self.assertEqual(w.values().get("control steps", "").split(" (")[0], "per frame",
                         w.values())
        # the status before its own pose: the step waits for the pose, then answers the frame
        stamp = rospy.Time.now()
        w.publish_status(stamp, True)
        time.sleep(0.2)
        self.assertFalse(answered(stamp), "answered before the frame's target_pose came")
        pose_sent = time.monotonic()
        w.target_pub.publish(self._pose(6.5, 4.0, stamp))
        wait_until(lambda: answered(stamp), 5, "the answer once the pose came")
        self.assertGreater(answered(stamp)[0], pose_sent)
        wait_until(lambda: w.goals_since(pose_sent), 3, "the goal of that frame")
        self.assertGoal(w.goals_since(pose_sent)[0], standoff((6.5, 4.0)))
        self.assertGreater(sent(stamp), before,
                           "the answer of the frame that sent a goal does not count it")
        # a frame whose pose never comes is stepped with what the node has after
        # ~frame_wait, and answered
        before = self._incomplete()
        stamp = rospy.Time.now()
        w.publish_status(stamp, True)
        wait_until(lambda: answered(stamp), 5, "the answer to a frame without its pose")
        wait_until(lambda: self._incomplete() == before + 1, 3,
                   "diagnostics: one more incomplete frame")
        self.assertEqual(w.state, "Follow")

    def _incomplete(self):
        """The frames stepped without their pose / persons, from /diagnostics' "control steps"."""
        line = self.world.values().get("control steps", "")
        return int(line.split(" without")[0].rsplit(" ", 1)[1]) if " without" in line else None

    @staticmethod
    def _pose(x, y, stamp):
        msg = PoseStamped()
        msg.header.stamp, msg.header.frame_id = stamp, "map"
        msg.pose.position.x, msg.pose.position.y = x, y
        msg.pose.orientation.w = 1.0
        return msg

    @staticmethod
    def _at_robot(goal):
        return math.dist(goal[1][:2], ROBOT[:2]) < 1e-3


if __name__ == "__main__":
    rospy.init_node("test_follower")
    rostest.rosrun("followme", "test_follower_node", FollowerNodeTest)
