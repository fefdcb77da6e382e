"""setup_check_node: reports whether this machine can run followme, on diagnostics and a service.

A robot engineer's first stop after installing: it checks the Python dependencies (the same
list ``make setup`` checks), the ROS Python packages, the catkin-generated ``followme.srv``
module, and the model files named in ``~model_files``, and publishes the result.

ROS interface
-------------
Published:
    /diagnostics (diagnostic_msgs/DiagnosticArray): one status "followme: setup" per period,
        ERROR naming what is missing, OK otherwise.
Services:
    ~check (std_srvs/Trigger): re-runs the checks; success false and a message naming what is
        missing when something is.
Parameters:
    ~once (bool, false): run the checks once, print the report and exit (status 0 when all is
        well, 1 otherwise) instead of staying up.
    ~model_files (dict name -> path, {}): files that must exist (weights, profiles, classifiers).
    ~period (float, 5.0 s): how often diagnostics are refreshed.
"""
import os
import sys

import diagnostic_msgs.msg
import diagnostic_updater
import rospy
import std_srvs.srv

from followme.ros.node_start import start_node
from followme.tools import dependencies


def check_generated_services():
    """Return '' when catkin's ``followme.srv`` imports beside the source package, else the error."""
    try:
        import followme.core  # noqa: F401
        from followme.srv import Calibrate, CalibrateRequest  # noqa: F401 (import is the check)
    except ImportError as exc:
        return f"followme.srv not importable ({exc}): source .ws/devel/setup.bash"
    return ""


def check_model_files(model_files):
    """Return one problem string per named file that does not exist."""
    return [f"{name}: no file at {path}"
            for name, path in sorted(model_files.items())
            if not os.path.isfile(os.path.expanduser(str(path)))]


class SetupCheckNode:
    """Runs the checks and exposes them on diagnostics and ``~check``."""

    def __init__(self):
        self.model_files = rospy.get_param("~model_files", {})
        if not isinstance(self.model_files, dict):
            raise ValueError(f"~model_files must be a dict name -> path, got {self.model_files!r}")
        self.period = float(rospy.get_param("~period", 5.0))
        if self.period <= 0:
            raise ValueError(f"~period must be > 0, got {self.period}")
        self.problems = []
        self.versions = {}
        self.run_checks()

    def run_checks(self):
        """Run every check; store and return the list of problems (empty when all is well)."""
        statuses = dependencies.check_requirements(
            dependencies.PYTHON_REQUIREMENTS + dependencies.ROS_REQUIREMENTS)
        self.versions = {s.requirement.module: s.version for s in statuses if s.ok}
        problems = [s.problem for s in statuses if not s.ok]
        srv_problem = check_generated_services()
        if srv_problem:
            problems.append(srv_problem)
        problems.extend(check_model_files(self.model_files))
        self.problems = problems
        return problems

    def report(self):
        """A human-readable report of the last check."""
        lines = ["followme setup check: %s" % ("OK" if not self.problems else "PROBLEMS")]
        lines += [f"  {module} {version}" for module, version in sorted(self.versions.items())]
        lines += [f"  PROBLEM: {p}" for p in self.problems]
        return "\n".join(lines)

    def diagnose(self, stat):
        """diagnostic_updater task: ERROR listing problems, or OK."""
        self.run_checks()
        if self.problems:
            stat.summary(diagnostic_msgs.msg.DiagnosticStatus.ERROR, "; ".join(self.problems))
        else:
            stat.summary(diagnostic_msgs.msg.DiagnosticStatus.OK, "all dependencies present")
        for module, version in sorted(self.versions.items()):
            stat.add(module, version)
        return stat

    def handle_check(self, _request):
        problems = self.run_checks()
        return std_srvs.srv.TriggerResponse(
            success=not problems,
            message="all dependencies present" if not problems else "; ".join(problems))

    def spin(self):
        updater = diagnostic_updater.Updater()
        updater.setHardwareID("followme")
        updater.add("followme: setup", self.diagnose)
        rospy.Service("~check", std_srvs.srv.Trigger, self.handle_check)
        rospy.loginfo(self.report())
        rate = rospy.Rate(1.0 / self.period)
        while not rospy.is_shutdown():
            updater.force_update()
            try:
                rate.sleep()
            except rospy.ROSInterruptException:
                break


def main():
    node = start_node("setup_check", SetupCheckNode)
    if rospy.get_param("~once", False):
        print(node.report())
        sys.exit(0 if not node.problems else 1)
    node.spin()
