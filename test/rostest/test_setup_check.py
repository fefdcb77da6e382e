#!/usr/bin/env python3
"""rostest node: calls setup_check_node's ~check service and reads its diagnostics."""
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from std_srvs.srv import Trigger


class SetupCheckTest(unittest.TestCase):
    def test_generated_service_and_source_package_coexist(self):
        # catkin's generated followme.srv (devel space) and the source followme.core (the repo)
        # are both reachable through the one `followme` package.
        import followme.tools.dependencies as deps
        from followme.srv import Calibrate, CalibrateRequest, CalibrateResponse

        self.assertEqual(Calibrate._type, "followme/Calibrate")
        self.assertEqual(CalibrateRequest().__slots__, ["samples", "duration"])
        self.assertEqual(CalibrateResponse().__slots__,
                         ["success", "message", "threshold", "samples", "skipped"])
        self.assertTrue(deps.PYTHON_REQUIREMENTS)

    def test_check_service_reports_the_missing_model_file(self):
        rospy.wait_for_service("/followme/setup_check/check", timeout=30)
        check = rospy.ServiceProxy("/followme/setup_check/check", Trigger)
        response = check()
        # Every dependency is installed, but the launch file names a model file that is absent.
        self.assertFalse(response.success)
        self.assertIn("missing_example", response.message)
        self.assertIn("/nonexistent/followme/weights.pt", response.message)
        self.assertNotIn("cannot import", response.message)

    def test_diagnostics_published(self):
        deadline = rospy.Time.now() + rospy.Duration(30)
        while not rospy.is_shutdown() and rospy.Time.now() < deadline:
            msg = rospy.wait_for_message("/diagnostics", DiagnosticArray, timeout=30)
            statuses = [s for s in msg.status if "followme: setup" in s.name]
            if statuses:
                self.assertEqual(statuses[0].level, DiagnosticStatus.ERROR)
                self.assertIn("missing_example", statuses[0].message)
                keys = {kv.key for kv in statuses[0].values}
                self.assertIn("numpy", keys)
                return
        self.fail("no 'followme: setup' status on /diagnostics")


if __name__ == "__main__":
    rospy.init_node("test_setup_check")
    rostest.rosrun("followme", "test_setup_check", SetupCheckTest)
