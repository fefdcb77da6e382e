#!/usr/bin/env python3
"""rostest node of fuzz_nodes.test: generated bad messages at perception, gestures and the follower.

After each bad input: the node answers a ping, its /diagnostics say what was wrong, the robot got
a cancel or no new goal (fake_move_base records every goal), and good input afterwards is handled
again. The cases and their outcomes are written to /tmp/followme_rostest/fuzz/cases.md (the
README's "What the nodes do with bad input" table is the promise these checks keep).
"""
import math
import os
import stat
import subprocess
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticStatus
from fuzz_world import (
    NS,
    Camera,
    GestureInputs,
    Recorder,
    SimClock,
    TargetStream,
    alive,
    camera_info,
    finite_goal,
    image_msg,
    pose_msg,
    wait_until,
)
from std_msgs.msg import String
from std_srvs.srv import Trigger

from followme.core.gestures.dataset import classes_of, load_keypoint_csv
from followme.core.gestures.recognition import GestureClassifier
from followme.core.perception import defaults
from followme.package_data import share_path
from followme.srv import Calibrate, Profile

OUT = "/tmp/followme_rostest/fuzz"
TARGET = (4.0, 0.0)             # the good target; the robot stands at the map origin facing +x
STANDOFF = (2.5, 0.0, 0.0)      # its goal: follow_distance 1.5 m before it
BOX = (200, 80, 240, 380)       # the gesture target's box (x, y, w, h)
CASES = []                      # (node, input, what happened) for the report
#: (node type, parameters, what the one FATAL line must say): each must exit with status 2
BAD_STARTS = [
    ("follower_node", ["_rate:=1.0e-9"], "~rate must be in [1.0, 100.0], got 1e-09"),
    ("follower_node", ["_server_wait:=1.0e+12"], "~server_wait must be in [-inf, 60.0]"),
    ("follower_node", ["_v_max:=3.0"], "~v_max must be in [0.05, 2.0], got 3.0"),
    ("gesture_node", ["_xi:=abc"], "~xi must be an integer, got 'abc'"),
    ("perception_node", ["_segmenter:=yolo_onnx"],
     "~segmenter_params: model_path: no ONNX model at None"),
    ("perception_node", ["_segmenter_params:={working_widht: 320}"],
     f"~segmenter_params: {defaults.SEGMENTER}'s parameters: unknown parameter 'working_widht'"),
]


def confident_rows(name, count):
    data = share_path("data", "gestures")
    hands, labels = load_keypoint_csv(os.path.join(data, "keypoint.csv"))
    model = GestureClassifier.load(os.path.join(data, "gesture_svm.onnx"))
    rows = hands[classes_of(labels) == name][::7]
    predicted, confidence = model.predict(rows)
    return rows[(predicted == name) & (confidence > 1.0)][:count]


def stamp_at(offset):
    return rospy.Time.from_sec(rospy.get_time() + offset)


class FuzzNodesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        os.makedirs(OUT, exist_ok=True)
        cls.clock = SimClock()
        cls.rec = Recorder()
        cls.camera = Camera()
        cls.target = TargetStream()
        cls.gestures = GestureInputs({name: confident_rows(name, 12)
                                      for name in ("follow", "wait")})
        cls.gesture_pub = rospy.Publisher(NS + "fuzz/gesture", String, queue_size=10)
        rospy.wait_for_service(NS + "calibrate", timeout=90)
        cls.calibrate = rospy.ServiceProxy(NS + "calibrate", Calibrate)
        cls.load = rospy.ServiceProxy(NS + "load_profile", Profile)
        cls.reset = rospy.ServiceProxy(NS + "reset_target", Trigger)
        wait_until(lambda: cls.rec.status("follower", 0,
                                          lambda s, v: v.get("move_base connected") == "True"),
                   30, "the follower connected to fake_move_base")

    @classmethod
    def tearDownClass(cls):
        with open(os.path.join(OUT, "cases.md"), "w") as f:
            f.write("| node | input | outcome |\n|---|---|---|\n")
            f.writelines(f"| {node} | {what} | {outcome} |\n" for node, what, outcome in CASES)
        rospy.loginfo("fuzz_nodes: %d cases, table in %s/cases.md", len(CASES), OUT)

    # -- helpers -----------------------------------------------------------------------------------
    def gesture(self, text, until_state=None, timeout=5.0):
        deadline = time.monotonic() + timeout
        while True:
            self.gesture_pub.publish(String(data=text))
            time.sleep(0.2)
            if until_state is None or self.rec.state == until_state or time.monotonic() > deadline:
                return

    def follow_good_target(self, sent=False):
        """Good input: the target stream on, follow until a goal at the stand-off point arrives (at
        fake_move_base, or with ``sent`` on move_base/goal)."""
        start = time.monotonic()
        goals = self.rec.sent if sent else self.rec.goals
        self.target.position = TARGET
        self.gesture("follow", until_state="Follow")
        self.assertEqual(self.rec.state, "Follow")
        try:
            return wait_until(lambda: [g for g in self.rec.since(goals, start)
                                       if np.allclose(g, STANDOFF, atol=1e-3)], 5,
                              "the stand-off goal")
        except AssertionError:
            last = self.rec.status("follower", start)
            raise AssertionError(f"no stand-off goal; state {self.rec.state}, goals since "
                                 f"{self.rec.since(self.rec.goals, start)}, diagnostics "
                                 f"{last and [(kv.key, kv.value) for kv in last.values]}") from None

    def assert_no_goal_but_the_standoff(self, start, what):
        wrong = [g for g in self.rec.since(self.rec.goals, start)
                 if not np.allclose(g, STANDOFF, atol=1e-3)]
        self.assertEqual(wrong, [], f"{what}: goals other than the good target's stand-off point")

    def follower_rejects(self, what, messages, reason):
        """Each bad target_pose of ``messages`` (built now) rejected while the good stream runs."""
        start = time.monotonic()
        for build in messages:
            for _ in range(2):
                self.target.pub.publish(build())
                time.sleep(0.1)
        self.rec.wait_status("follower", start,
                             lambda s, v: reason in v.get("last rejected input", ""), 5,
                             f"follower diagnostics naming '{reason}' for {what}")
        time.sleep(0.3)
        self.assertTrue(alive(NS + "follower"))
        self.assertEqual(self.rec.state, "Follow", what)
        self.assert_no_goal_but_the_standoff(start, what)
        CASES.append(("follower", what,
                      f"rejected ('{reason}'), no goal toward it, still following"))

    # -- perception (its cases run in a thread, beside the follower's and the gestures') -----------
    def test_10_perception_calibrates_on_the_real_frames_and_tracks(self):
        response = self.calibrate(samples=12, duration=0.0)
        self.assertTrue(response.success, response.message)
        start = time.monotonic()
        wait_until(lambda: self.rec.since(self.rec.poses, start), 20,
                   "target_pose after calibration")
        cls = type(self)
        cls.perception_failures = []
        cls.perception_thread = threading.Thread(target=self.perception_cases, daemon=True)
        cls.perception_thread.start()

    def perception_cases(self):
        for case in (self.perception_bad_frames, self.perception_backwards,
                     self.perception_calibrate_bounded, self.perception_load_profile):
            self.attempt(case.__name__, case)

    def attempt(self, name, case, *args, resume=True):
        """Run one perception case, its failure recorded (test_39 reports them); the camera stream
        runs again afterwards unless ``resume`` is false."""
        try:
            case(*args)
        except Exception as exc:  # noqa: BLE001 -- AssertionError or anything else: a failed case
            rospy.logerr("fuzz: perception case %s failed: %r", name, exc)
            type(self).perception_failures.append(f"{name}: {exc!r}")
            self.camera.running = False
            time.sleep(0.6)
        finally:
            self.camera.running = resume

    def test_38_bad_parameters_are_one_fatal_line_and_exit_2(self):
        self.bad_start_thread.join(120.0)
        self.assertEqual(len(self.bad_starts), len(BAD_STARTS))
        for node, args, expected, returncode, output in self.bad_starts:
            with self.subTest(f"{node} {' '.join(args)}"):
                fatal = [line for line in output.splitlines() if "[FATAL]" in line]
                self.assertEqual(returncode, 2, output[-2000:])
                self.assertEqual(len(fatal), 1, output[-2000:])
                self.assertIn(expected, fatal[0])
                self.assertNotIn("Traceback", output)
                line = fatal[0][fatal[0].index("]: ") + 3:]
                CASES.append(("all", f"{node} {' '.join(args)}",
                              f"exit 2, one FATAL line: \"{line[:110]}\""))

    def test_39_every_perception_case_passed(self):
        self.perception_thread.join(120.0)
        self.assertFalse(self.perception_thread.is_alive(), "the perception cases did not finish")
        self.assertEqual(self.perception_failures, [])

    def frame_status(self, stamp, sent, what, timeout=10.0):
        """perception's target_status of the frame stamped ``stamp`` (sent at ``sent``)."""
        return wait_until(lambda: [m for m in self.rec.since(self.rec.statuses, sent)
                                   if m.header.stamp == stamp],
                          timeout, what)[0]

    def good_frame_handled(self, what, tracked=False):
        """Good input again: the real frames (the stream resumed) are processed -- a person in
        them -- and, with ``tracked``, give a fresh target_pose (the target is judged over a
        track's frames); then the stream pauses again."""
        resumed, resumed_sim = time.monotonic(), rospy.get_time()
        self.camera.running = True
        try:
            wait_until(lambda: [m for m in self.rec.since(self.rec.statuses, resumed)
                                if m.header.stamp.to_sec() >= resumed_sim and m.persons >= 1], 10,
                       f"a good frame processed after {what}")
            if tracked:
                wait_until(lambda: [p for p in self.rec.since(self.rec.poses, resumed)
                                    if p.header.stamp.to_sec() >= resumed_sim], 10,
                           f"target_pose again after {what}")
        finally:
            self.camera.running = False
            time.sleep(0.6)

    def perception_rejects(self, what, build, reason, tracked=False):
        """Bad frames (the stream paused): skipped with ``reason`` on diagnostics, no target_pose,
        the node alive; then a good frame is handled again."""
        start, start_sim, bad_stamps = time.monotonic(), rospy.get_time(), set()
        for _ in range(2):
            frame = build()
            bad_stamps.add(frame[0].header.stamp)
            self.camera.send(*frame)
            time.sleep(0.2)
        status = self.rec.wait_status(
            "perception: input", start,
            lambda s, v: reason in v.get("last error", "") or reason in s.message, 5,
            f"perception diagnostics naming '{reason}' for {what}")
        # (a good frame still in flight, stamped before this case, may give one)
        from_bad = [p for p in self.rec.since(self.rec.poses, start)
                    if p.header.stamp in bad_stamps or p.header.stamp.to_sec() >= start_sim]
        self.assertEqual(from_bad, [], f"target_pose from {what}")
        self.assertTrue(alive(NS + "perception"), what)
        self.good_frame_handled(what, tracked)
        message = dict((kv.key, kv.value) for kv in status.values).get("last error", status.message)
        CASES.append(("perception", what,
                      f"frame skipped: \"{message[:90]}\"; good frames handled again"))

    def paused_camera(self):
        self.camera.running = False
        time.sleep(0.6)                                        # frames in flight are processed

    def perception_bad_frames(self):
        f, good = self.camera.frame, self.camera.good

        def small(w, h):
            stamp = rospy.Time.now()
            return (image_msg(np.full((h, w, 3), 114, np.uint8), "rgb8", f.frame_id, stamp),
                    image_msg(np.full((h, w), 2000, np.uint16), "16UC1", f.frame_id, stamp),
                    camera_info(f, w, h, stamp))

        def changed(colour=None, depth=None, info=None, stamp=None):
            c, d, i = good(stamp)
            return (colour(c) if colour else c, depth(d) if depth else d, info(i) if info else i)

        def encoding(msg, value):
            msg.encoding = value
            return msg

        def short(msg):
            msg.data = msg.data[:len(msg.data) // 3]
            return msg

        def nan_depth(_msg):
            return image_msg(np.full((f.height, f.width), np.nan, np.float32), "32FC1", f.frame_id,
                             _msg.header.stamp)

        def half_depth(msg):
            return image_msg(np.zeros((f.height // 2, f.width // 2), np.uint16) + 2000, "16UC1",
                             f.frame_id, msg.header.stamp)

        def nan_focal(info):
            info.K = [math.nan] + list(info.K[1:])
            return info

        cases = [
            ("80x60 colour + depth (crashed OpenCV's HOG)", lambda: small(80, 60),
             "too small for hog_selfie"),
            ("0x0 colour + depth", lambda: small(0, 0), "no valid pixel"),
            ("colour as yuv422", lambda: changed(colour=lambda m: encoding(m, "yuv422")),
             "unsupported colour encoding"),
            ("depth as rgb8", lambda: changed(depth=lambda m: encoding(m, "rgb8")),
             "unsupported depth encoding"),
            ("colour data a third of its size", lambda: changed(colour=short),
             "malformed colour image"),
            ("depth of half the size", lambda: changed(depth=half_depth),
             "depth is 320x240 but colour is 640x480"),
            ("depth all NaN (32FC1)", lambda: changed(depth=nan_depth), "no valid pixel"),
            ("camera_info with fx = NaN", lambda: changed(info=nan_focal), "focal length"),
            ("stamped 1 h in the future", lambda: good(stamp_at(3600.0)), "s in the future"),
            ("stamped 1 h in the past", lambda: good(stamp_at(-3600.0)), "s old"),
        ]
        self.paused_camera()
        for what, build, reason in cases:
            self.attempt(what, self.perception_rejects, what, build, reason, "stamped" in what,
                         resume=False)

    def perception_backwards(self):
        self.paused_camera()
        colour, depth, info = self.camera.good()
        newest = colour.header.stamp
        sent = time.monotonic()
        self.camera.send(colour, depth, info)                 # the newest frame...
        self.frame_status(newest, sent, "the newest frame processed")
        self.perception_rejects("stamps going 0.3 s backwards",  # ...then older ones
                                lambda: self.camera.good(newest - rospy.Duration(0.3)),
                                "out of order", tracked=True)

    def perception_calibrate_bounded(self):
        for duration, reason in ((1e30, "longer than the calibration timeout"),
                                 (math.nan, "finite number")):
            start = time.monotonic()
            response = self.calibrate(samples=0, duration=duration)
            self.assertFalse(response.success)
            self.assertIn(reason, response.message)
            self.assertLess(time.monotonic() - start, 2.0)
            CASES.append(("perception", f"calibrate duration {duration}",
                          f"refused at once: \"{response.message}\""))
        first = {}
        thread = threading.Thread(
            target=lambda: first.update(r=self.calibrate(samples=10000, duration=0.0)))
        thread.start()
        wait_until(lambda: self.rec.status("perception: target", time.monotonic() - 0.5,
                                           lambda s, v: v.get("calibrating") == "True"), 5,
                   "calibrating")
        second = self.calibrate(samples=5, duration=0.0)
        self.assertFalse(second.success)
        self.assertIn("already running (reset_target cancels it)", second.message)
        reset = self.reset()
        self.assertIn("calibration cancelled", reset.message)
        thread.join(5.0)
        self.assertFalse(thread.is_alive(), "reset_target did not end the running calibrate call")
        self.assertFalse(first["r"].success)
        self.assertIn("cancelled by reset_target", first["r"].message)
        CASES.append(("perception",
                      "calibrate 10000 frames, then calibrate again, then reset_target",
                      "second: \"already running\"; reset_target ends the first: "
                      "\"cancelled\"; profile kept"))
        start = time.monotonic()
        wait_until(lambda: self.rec.since(self.rec.poses, start), 10,
                   "tracking again after the cancel")

    def perception_load_profile(self):
        npy, directory, fifo = (os.path.join(OUT, name)
                                for name in ("profile.npy", "profile_dir", "profile_fifo"))
        np.save(npy, np.zeros(1280, np.float32))
        os.makedirs(directory, exist_ok=True)
        if not (os.path.exists(fifo) and stat.S_ISFIFO(os.stat(fifo).st_mode)):
            os.mkfifo(fifo)
        for path, reason in ((npy, "holds one ndarray"), (directory, "not a regular file"),
                             (fifo, "not a regular file"), ("/dev/zero", "not a regular file")):
            start = time.monotonic()
            response = self.load(path=path)
            self.assertFalse(response.success)
            self.assertIn(reason, response.message)
            self.assertLess(time.monotonic() - start, 3.0)
            CASES.append(("perception", f"load_profile {os.path.basename(path)}",
                          f"success false in {time.monotonic() - start:.2f} s: "
                          f"\"{response.message[:80]}\""))
        start = time.monotonic()
        wait_until(lambda: self.rec.since(self.rec.poses, start), 10,
                   "tracking with the kept profile")

    # -- follower ----------------------------------------------------------------------------------
    def test_20_follower_follows_the_good_target(self):
        # bad parameters: the nodes started one after the other beside these tests
        # (checked in test_38)
        cls = type(self)
        cls.bad_starts = []

        def start_them():
            for k, (node, args, expected) in enumerate(BAD_STARTS):
                process = subprocess.run(
                    ["rosrun", "followme", node, f"__name:=bad_start_{k}",
                     "__ns:=/fuzz_bad_start", *args],
                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=90)
                cls.bad_starts.append((node, args, expected, process.returncode, process.stdout))

        cls.bad_start_thread = threading.Thread(target=start_them, daemon=True)
        cls.bad_start_thread.start()
        self.follow_good_target()

    def test_21_follower_rejects_bad_target_poses(self):
        self.follow_good_target()
        now = rospy.Time.now
        cases = [
            ("x = NaN", lambda: pose_msg(math.nan, 3.0, now()), "position.x = nan"),
            ("y = inf", lambda: pose_msg(8.0, math.inf, now()), "position.y = inf"),
            ("z = -inf", lambda: pose_msg(8.0, 3.0, now(), z=-math.inf), "position.z = -inf"),
            ("orientation.w = NaN", lambda: pose_msg(8.0, 3.0, now(), w=math.nan),
             "orientation.w = nan"),
            ("stamped 1 h in the future", lambda: pose_msg(8.0, 3.0, stamp_at(3600.0)),
             "s in the future"),
            ("stamped 1 h in the past", lambda: pose_msg(8.0, 3.0, stamp_at(-3600.0)), "s old"),
            ("zero stamp", lambda: pose_msg(8.0, 3.0, rospy.Time(0)), "no stamp"),
            ("older than the last one", lambda: pose_msg(8.0, 3.0, stamp_at(-0.5)), "out of order"),
            ("frame 'nowhere'", lambda: pose_msg(8.0, 3.0, now(), frame="nowhere"),
             "no transform to 'map'"),
        ]
        for what, build, reason in cases:
            with self.subTest(what):
                self.follower_rejects(what, [build], reason)

    def test_22_follower_rejects_unknown_gestures(self):
        self.follow_good_target()
        start = time.monotonic()
        for text in ("jump", "", "   ", "fol low", "x" * 10000, "\u2603", "wait!", "follow\x00"):
            self.gesture_pub.publish(String(data=text))
            time.sleep(0.05)
        self.rec.wait_status("follower", start,
                             lambda s, v: "unknown gesture" in v.get("last rejected input", ""),
                             5, "diagnostics naming the unknown gesture")
        status = self.rec.status("follower", start,
                                 lambda s, v: "gesture: " in v.get("rejected inputs", ""))
        self.assertIsNotNone(status)
        self.assertEqual(self.rec.state, "Follow")
        self.assertTrue(alive(NS + "follower"))
        self.gesture(" WAIT ", until_state="Wait")                   # case and blanks ignored
        self.assertEqual(self.rec.state, "Wait")
        CASES.append(("follower", "gestures 'jump', '', 10 kB, '\u2603', 'wait!', 'follow\\0'",
                      "rejected ('unknown gesture ...'), counted, "
                      "state unchanged; ' WAIT ' obeyed"))

    def test_23_one_nan_pose_then_wait_stops_the_robot(self):
        """Issue 18 #1: one NaN pose killed the control timer; "wait" was then ignored."""
        self.follow_good_target()
        self.target.position = None
        time.sleep(0.3)
        self.target.pub.publish(pose_msg(math.nan, 0.0, rospy.Time.now()))
        time.sleep(0.3)
        start = time.monotonic()
        self.gesture("wait", until_state="Wait")
        self.assertEqual(self.rec.state, "Wait")
        wait_until(lambda: self.rec.since(self.rec.cancels, start), 3, "a cancel on wait")
        self.rec.wait_status("follower", start, lambda s, v: True, 3,
                             "follower diagnostics after the NaN pose")
        CASES.append(("follower", "one NaN pose after 3 s of following, then 'wait'",
                      "pose rejected; Wait, cancel sent (the timer survives)"))
        self.follow_good_target()

    def test_24_one_future_pose_gives_no_goal(self):
        """Issue 18 #2: a pose stamped +1 h was fresh for an hour (a goal every 2 s)."""
        self.follow_good_target()
        self.target.position = None
        start = time.monotonic()
        self.target.pub.publish(pose_msg(8.0, 3.0, stamp_at(3600.0)))
        wait_until(lambda: self.rec.state == "Search", 5, "Search once the good target expired")
        time.sleep(2.0)
        toward = [g for g in self.rec.since(self.rec.goals, start)
                  if math.hypot(g[0] - 6.8, g[1] - 2.1) < 0.5]
        self.assertEqual(toward, [], "a goal toward the future-stamped pose")
        self.assertTrue(self.rec.since(self.rec.cancels, start),
                        "no cancel when the target expired")
        CASES.append(("follower", "one pose stamped +1 h after the stream stops",
                      "rejected; no goal toward it; the target expires: Search, cancel"))
        self.follow_good_target()

    def test_25_a_fault_in_the_control_tick_stops_the_robot_and_the_loop_goes_on(self):
        """(1.7e308, 1.7e308) passes every input check but overflows the stand-off geometry."""
        self.follow_good_target()
        self.target.position = None
        time.sleep(0.2)
        start = time.monotonic()
        self.target.pub.publish(pose_msg(1.7e308, 1.7e308, rospy.Time.now()))
        status = self.rec.wait_status("follower", start,
                                      lambda s, v: s.level == DiagnosticStatus.ERROR, 5,
                                      "ERROR on the follower's diagnostics")
        self.assertIn("control tick failed: ValueError", status.message)
        wait_until(lambda: self.rec.since(self.rec.cancels, start), 3, "a cancel after the fault")
        wait_until(lambda: any(t.angular.z == 0 and t.linear.x == 0
                               for t in self.rec.since(self.rec.twists, start)),
                   3, "a zero Twist after the fault")
        wait_until(lambda: self.rec.state == "Steady", 3, "the machine restarted in Steady")
        bad = [g for g in self.rec.since(self.rec.goals, start)
               if not finite_goal(g) or abs(g[0]) > 1e3]
        self.assertEqual(bad, [])
        later = time.monotonic()
        wait_until(lambda: self.rec.status("follower", later, lambda s, v: True), 3,
                   "diagnostics after the fault")
        self.assertTrue(alive(NS + "follower"))
        CASES.append(("follower",
                      "a pose at (1.7e308, 1.7e308): the stand-off geometry overflows in the tick",
                      f"ERROR \"{status.message[:70]}...\", cancel, zero Twist, "
                      "Steady; ticking on"))
        self.follow_good_target()

    # -- gestures ----------------------------------------------------------------------------------
    def command_after(self, start):
        return [c for c in self.rec.since(self.rec.commands, start)]

    def good_follow_command(self):
        self.gestures.box = BOX
        time.sleep(0.3)
        self.gestures.lose_hand()
        start = time.monotonic()
        self.gestures.show("follow", 8)
        wait_until(lambda: self.command_after(start) == ["follow"], 3, "one 'follow' command")

    def test_30_gestures_rejects_bad_landmarks(self):
        self.good_follow_command()
        g = self.gestures
        row = np.asarray(g.hand("follow", 0).data)
        cases = [
            ("landmarks with NaN", g.message(np.where(np.arange(42) == 5, np.nan, row), [1, 21, 2]),
             "NaN or infinite"),
            ("landmarks with inf", g.message(np.where(np.arange(42) == 7, np.inf, row), [1, 21, 2]),
             "NaN or infinite"),
            ("dims [1, 20, 2]", g.message(row[:40], [1, 20, 2]), "dims must be"),
            ("41 values without a layout", g.message(row[:41]), "without a layout"),
        ]
        for what, msg, reason in cases:
            with self.subTest(what):
                g.lose_hand()
                start = time.monotonic()
                for _ in range(8):
                    g.landmarks.publish(msg)
                    time.sleep(0.05)
                self.rec.wait_status(
                    "gestures: gestures", start,
                    lambda s, v, reason=reason: reason in v.get("last rejected input", ""), 5,
                    f"gesture diagnostics naming '{reason}'")
                self.assertEqual(self.command_after(start), [], what)
                self.assertTrue(alive(NS + "gestures"))
                self.good_follow_command()
                CASES.append(("gestures", what,
                              f"skipped ('{reason}'), no command; real rows obeyed again"))

    def good_image_processed(self, good, what, timeout=10.0):
        later = time.monotonic()
        self.gestures.image.publish(good(rospy.Time.now()))
        wait_until(lambda: self.rec.since(self.rec.processed, later), timeout,
                   f"a good image processed after {what}")

    def test_31_gestures_rejects_bad_images(self):
        f = self.camera.frame

        def good(stamp):
            return image_msg(f.rgb, "rgb8", f.frame_id, stamp)

        self.good_image_processed(good, "the start (MediaPipe loads)", timeout=30.0)

        def with_(msg, **fields):
            for key, value in fields.items():
                setattr(msg, key, value)
            return msg

        cases = [
            ("image as yuv422", lambda: with_(good(rospy.Time.now()), encoding="yuv422"),
             "encoding 'yuv422'"),
            ("0x0 image", lambda: image_msg(np.zeros((0, 0, 3), np.uint8), "rgb8", f.frame_id,
                                            rospy.Time.now()),
             "empty image"),
            ("image data a third of its size",
             lambda: with_(good(rospy.Time.now()),
                           data=good(rospy.Time.now()).data[:len(f.rgb.tobytes()) // 3]),
             "malformed"),
            ("image stamped 1 h in the future", lambda: good(stamp_at(3600.0)), "s in the future"),
        ]
        for what, build, reason in cases:
            with self.subTest(what):
                start = time.monotonic()
                for _ in range(3):
                    self.gestures.image.publish(build())
                    time.sleep(0.15)
                self.rec.wait_status(
                    "gestures: gestures", start,
                    lambda s, v, reason=reason: reason in v.get("last rejected input", ""), 5,
                    f"gesture diagnostics naming '{reason}'")
                self.assertTrue(alive(NS + "gestures"))
                self.good_image_processed(good, what)
                CASES.append(("gestures", what,
                              f"skipped ('{reason}'); the real frame processed again"))

    # -- the clock ---------------------------------------------------------------------------------
    def test_40_a_jump_back_of_the_clock_resets_every_node(self):
        self.follow_good_target()
        self.gestures.box = BOX
        before = rospy.get_time()
        start = time.monotonic()
        self.clock.jump_back(30.0)
        for node in ("follower", "gestures: gestures"):
            self.rec.wait_status(node, start, lambda s, v: v.get("clock jumps back") == "1", 5,
                                 f"{node} diagnostics counting the clock jump")
        wait_until(lambda: self.rec.state == "Steady", 3, "the follower restarted in Steady")
        self.assertTrue(self.rec.since(self.rec.cancels, start), "no cancel on the clock jump")
        wait_until(lambda: [p for p in self.rec.since(self.rec.poses, start)
                            if p.header.stamp.to_sec() < before - 20],
                   15, "perception tracking on the new timeline")
        # actionlib's SimpleActionServer (move_base's too) recalls goals stamped before its current
        # one: after the jump fake_move_base refuses them (RECALLED) until the clock passes the old
        # goal's stamp; the follower sends them, which is what it can do
        self.follow_good_target(sent=True)
        self.good_follow_command()
        for node in ("follower", "perception", "gestures"):
            self.assertTrue(alive(NS + node), node)
        CASES.append(("all", "the ROS clock jumps back 30 s",
                      "follower: cancel, Steady, then goals again (a SimpleActionServer recalls "
                      "them until the clock passes its last goal); perception tracks on the new "
                      "timeline; "
                      "gestures: box and count forgotten, commands again"))


if __name__ == "__main__":
    rospy.init_node("test_fuzz_nodes")
    rostest.rosrun("followme", "test_fuzz_nodes", FuzzNodesTest)
