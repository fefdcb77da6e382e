#!/usr/bin/env python3
"""rostest: `roslaunch followme followme.launch` brings up perception, gestures and follower."""
import inspect
import time
import unittest

import rosnode
import rospy
import rostest
from dynamic_reconfigure.client import Client as ReconfigureClient
from std_msgs.msg import String
from std_srvs.srv import Trigger

from followme.core.perception import defaults
from followme.core.perception.segmentation import BACKENDS
from followme.package_data import share_path
from followme.ros.gestures import node as gesture_node
from followme.srv import Calibrate, Profile

NODES = ("/followme/perception", "/followme/gestures", "/followme/follower")


def default_of(table, name):
    return next(p.default for p in table if p.name == name)


class FollowmeLaunchTest(unittest.TestCase):
    def test_1_all_nodes_alive(self):
        deadline = time.time() + 60
        while time.time() < deadline and not set(NODES) <= set(rosnode.get_node_names()):
            time.sleep(0.5)
        self.assertLessEqual(set(NODES), set(rosnode.get_node_names()))
        for node in NODES:
            self.assertTrue(rosnode.rosnode_ping(node, max_count=1), f"{node} does not answer")

    def test_2_services(self):
        for name, _srv in (("calibrate", Calibrate), ("save_profile", Profile),
                          ("load_profile", Profile), ("reset_target", Trigger)):
            rospy.wait_for_service("/followme/" + name, timeout=60)
        # no profile yet: saving says so instead of writing an empty file
        save = rospy.ServiceProxy("/followme/save_profile", Profile)
        self.assertFalse(save(path="").success)
        self.assertTrue(rospy.ServiceProxy("/followme/reset_target", Trigger)().success)

    def test_3_follower_is_steady_and_parameters_are_loaded(self):
        state = rospy.wait_for_message("/followme/state", String, timeout=60)
        self.assertEqual(state.data, "Steady")
        # the backends are the node's own defaults (followme.core.perception.defaults): the launch
        # file sets none unless asked to
        self.assertFalse(rospy.has_param("/followme/perception/segmenter"))
        self.assertFalse(rospy.has_param("/followme/perception/extractor"))
        self.assertEqual(rospy.get_param("/followme/follower/move_base_action"), "/move_base")
        # dynamic_reconfigure writes the node's start value (its table default) to the server
        self.assertEqual(rospy.get_param("/followme/gestures/xi"),
                         default_of(gesture_node.PARAMETERS, "xi"))
        # followme.launch's one t_exp arg (2.5 in the .test) reaches both nodes
        self.assertEqual(rospy.get_param("/followme/perception/t_exp"), 2.5)
        self.assertEqual(rospy.get_param("/followme/follower/t_exp"), 2.5)
        # gestures.launch's model arg names the file gesture_node's own default does
        self.assertEqual(rospy.get_param("/followme/gestures/model"),
                         share_path("data", "gestures", "gesture_svm.onnx"))

    def test_4_live_parameters(self):
        follower = ReconfigureClient("/followme/follower", timeout=60)
        applied = follower.update_configuration({"v_max": 0.5, "follow_distance": 1.0})
        # d_safe = 1.4 * 0.5 * 2.5 = 1.75 m (t_exp 2.5 from the launch arg): the follow
        # distance is raised to it
        self.assertAlmostEqual(applied["v_max"], 0.5)
        self.assertAlmostEqual(applied["t_exp"], 2.5)
        self.assertAlmostEqual(applied["follow_distance"], 1.75, places=3)
        perception = ReconfigureClient("/followme/perception", timeout=60)
        # the live detection score starts at the default segmenter's own threshold
        own = inspect.signature(BACKENDS[defaults.SEGMENTER]).parameters["score_threshold"].default
        self.assertAlmostEqual(perception.get_configuration(timeout=30)["detection_score"], own)
        applied = perception.update_configuration({"threshold_k": 3.0, "detection_score": 0.7})
        self.assertAlmostEqual(applied["threshold_k"], 3.0)
        gestures = ReconfigureClient("/followme/gestures", timeout=60)
        self.assertEqual(gestures.update_configuration({"xi": 7})["xi"], 7)


if __name__ == "__main__":
    rospy.init_node("test_followme_launch")
    rostest.rosrun("followme", "test_followme_launch", FollowmeLaunchTest)
