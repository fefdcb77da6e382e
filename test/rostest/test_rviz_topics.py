#!/usr/bin/env python3
"""rostest node: every enabled display of config/followme.rviz gets a topic carrying what it shows.

It reads the config (YAML) and, from launch/scenario.launch's rviz node, the remaps rviz runs with,
subscribes to each enabled display's topic in the running scenario and waits until each has
delivered a message with the content that display needs (persons: CYLINDER bodies in ns
``persons`` and labels with a track name and d; the status text: the follower's state and the
identity line; the move_base goal and plan; the camera's field of view; ...). A display whose
class or topic has no check here fails the test, so a config that shows nothing -- or shows a
topic nobody publishes -- fails. ``~timeout`` (wall s): how long to wait for all of them (lock-step:
a loaded machine is slower, never different).

The real navigation stack's displays (both costmaps, AMCL's particle cloud, DWA's plans:
:data:`REAL_STACK_ONLY`) have no publisher with the move_base stand-in: they are waited for only
when the scenario runs the real stack (the monitor's ``~navigation`` is ``move_base``, the value
metrics.json reports). With the stand-in their topics must still resolve, through the rviz node's
remaps, to the scenario's names (so the move_base demo shows them).
"""
import os
import re
import threading
import time
import unittest

import rospy
import rostest
import yaml
from geometry_msgs.msg import PoseArray, PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
from roslaunch import config as launch_config
from sensor_msgs.msg import Image
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from followme.package_data import package_root

REPO = package_root()
TYPES = {"rviz/Map": OccupancyGrid, "rviz/Marker": Marker, "rviz/MarkerArray": MarkerArray,
         "rviz/Pose": PoseStamped, "rviz/Path": Path, "rviz/Image": Image,
         "rviz/PoseArray": PoseArray}
NO_TOPIC = {"rviz/Grid", "rviz/TF", "rviz/RobotModel"}   # tf / parameters, not a topic of ours


def added(msg, ns=None, kind=None):
    return [m for m in msg.markers if m.action == Marker.ADD and (ns is None or m.ns == ns)
            and (kind is None or m.type == kind)]


def grid_ok(msg):
    return msg.info.width > 0 and len(msg.data) == msg.info.width * msg.info.height


def in_map(msg):
    return msg.header.frame_id.lstrip("/") == "map"


def persons_ok(msg):
    bodies = added(msg, "persons", Marker.CYLINDER)
    labels = added(msg, "person_labels", Marker.TEXT_VIEW_FACING)
    # TARGET T<track> with ~identity track, #<index> with the paper's rule
    return (bool(bodies) and all(m.header.frame_id == "map" for m in bodies)
            and len(labels) == len(bodies)
            and any(re.match(r"TARGET (T\d+|#\d+)\n", t.text) and "d=" in t.text
                    and "lambda=" in t.text for t in labels))


#: the displays' topics (after rviz's remaps) -> what a message must carry
CHECKS = {
    "/followme/map": grid_ok,
    "/followme/footprint": lambda m: m.type == Marker.LINE_STRIP and len(m.points) > 10,
    "/followme/sim/markers": lambda m: bool(added(m, "sim_robot")),
    "/followme/persons": persons_ok,
    "/followme/target_pose": lambda m: m.header.frame_id == "map",
    "/followme/target_track": lambda m: any(len(x.points) >= 2 for x in added(m, "history"))
    and any(len(x.points) >= 2 for x in added(m, "prediction")),
    "/followme/safety_circle": lambda m: m.type == Marker.LINE_STRIP and len(m.points) > 10,
    "/followme/camera_fov": lambda m: m.type == Marker.LINE_STRIP and len(m.points) >= 4,
    "/followme/move_base/current_goal": lambda m: m.header.frame_id.lstrip("/") == "map",
    "/followme/move_base/NavfnROS/plan": lambda m: len(m.poses) >= 2 and m.header.frame_id == "map",
    "/followme/status_text": lambda m: m.type == Marker.TEXT_VIEW_FACING and "FSM: Follow" in m.text
    and "identity: SEEN" in m.text,
    "/followme/perception/debug_image": lambda m: m.width >= 320 and m.height >= 240,
    # the real navigation stack's (REAL_STACK_ONLY)
    "/followme/move_base/global_costmap/costmap": lambda m: grid_ok(m) and in_map(m),
    "/followme/move_base/local_costmap/costmap": grid_ok,
    "/followme/particlecloud": lambda m: len(m.poses) > 0 and in_map(m),
    "/followme/move_base/DWAPlannerROS/global_plan": lambda m: len(m.poses) >= 2,
    "/followme/move_base/DWAPlannerROS/local_plan": lambda m: len(m.poses) >= 2,
}
#: the displays' topics (after the remaps) that only the real move_base and AMCL publish
REAL_STACK_ONLY = {"/followme/move_base/global_costmap/costmap",
                   "/followme/move_base/local_costmap/costmap", "/followme/particlecloud",
                   "/followme/move_base/DWAPlannerROS/global_plan",
                   "/followme/move_base/DWAPlannerROS/local_plan"}
#: the monitor's ~navigation: the stack the scenario runs
NAVIGATION_PARAM = "/followme/monitor/navigation"


def rviz_remaps():
    """{from: to} of the rviz node in launch/scenario.launch (rviz:=true)."""
    config = launch_config.load_config_default([(os.path.join(REPO, "launch", "scenario.launch"),
                                                 ["roslaunch", "rviz:=true"])], None, verbose=False)
    (node,) = [n for n in config.nodes if n.package == "rviz"]
    return dict(node.remap_args)


def enabled_displays():
    """(name, class, topic or None) of every enabled display of config/followme.rviz."""
    with open(os.path.join(REPO, "config", "followme.rviz")) as handle:
        displays = yaml.safe_load(handle)["Visualization Manager"]["Displays"]
    out = []
    for d in displays:
        if d.get("Enabled"):
            topic = d.get("Topic") or d.get("Marker Topic") or d.get("Image Topic")
            out.append((d["Name"], d["Class"], topic))
    return out


class RvizTopicsTest(unittest.TestCase):
    def test_every_enabled_display_gets_what_it_shows(self):
        rospy.init_node("test_rviz_topics")
        remaps = rviz_remaps()
        displays = enabled_displays()
        real_stack = rospy.get_param(NAVIGATION_PARAM, "standin") == "move_base"
        rospy.loginfo("test_rviz_topics: navigation %s", "move_base" if real_stack else "standin")
        wanted, lock, got = {}, threading.Lock(), {}
        for name, kind, topic in displays:
            if kind in NO_TOPIC:
                continue
            self.assertIn(kind, TYPES, f"display {name!r}: class {kind} has no check in this test")
            self.assertTrue(topic, f"display {name!r} has no topic")
            resolved = remaps.get(topic, topic)
            self.assertIn(resolved, CHECKS,
                          f"display {name!r}: topic {resolved} has no check in this test (a "
                          "topic of the scenario's navigation stack: a remap missing from "
                          "scenario.launch's rviz node?)")
            if resolved in REAL_STACK_ONLY and not real_stack:
                continue
            wanted[resolved] = name

            def on_message(msg, topic=resolved):
                if CHECKS[topic](msg):
                    with lock:
                        got[topic] = msg
            rospy.Subscriber(resolved, TYPES[kind], on_message, queue_size=5)
        status = []
        rospy.Subscriber("/followme/status", String, lambda m: status.append(m.data), queue_size=5)
        self.assertGreaterEqual(len(wanted), 10, "config/followme.rviz shows almost nothing")
        deadline = time.monotonic() + float(rospy.get_param("~timeout", 560.0))
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with lock:
                if set(got) == set(wanted) and any("FSM: Follow" in s for s in status):
                    break
            time.sleep(0.5)
        with lock:
            missing = {wanted[t]: t for t in wanted if t not in got}
        self.assertEqual(missing, {}, "displays that never got what they show (display: topic)")
        text = [s for s in status if "FSM: Follow" in s][-1]
        self.assertIn("identity: SEEN", text)
        self.assertIn("calibration: done", text)
        self.assertIn("gesture: follow", text)


if __name__ == "__main__":
    rostest.rosrun("followme", "test_rviz_topics", RvizTopicsTest)
