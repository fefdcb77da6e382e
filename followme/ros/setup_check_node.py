"""setup_check_node: reports whether this machine can run followme, on diagnostics and a service.

A robot engineer's first stop after installing: it checks the Python dependencies (the same
list ``make setup`` checks), the ROS Python packages, the catkin-generated modules
(``followme.msg``, ``followme.srv``, the dynamic_reconfigure ``followme.cfg``), the package's
shipped files where the nodes look for them (:func:`followme.package_data.share_path`: the install
space's share folder, or the source tree), and the model files named in ``~model_files``, and
publishes the result.

``rosrun followme setup_check_node _once:=true`` needs no ROS master: with ``_once:=true`` on the
command line it reads every parameter from there (``_model_files:="{name: path}"``, YAML-typed as
rospy reads them), prints the report and exits 0 when all is well, 1 otherwise, without contacting
a master. Otherwise it is a node (``roslaunch followme setup_check.launch [once:=true]``).

ROS interface
-------------
Published:
    /diagnostics (diagnostic_msgs/DiagnosticArray): one status "followme: setup" per period,
        ERROR naming what is missing, OK otherwise.
Services:
    ~check (std_srvs/Trigger): re-runs the checks; success false and a message naming what is
        missing when something is.
Parameters: :data:`PARAMETERS` below.
"""
import os
import sys

import diagnostic_msgs.msg
import diagnostic_updater
import rospy
import std_srvs.srv

from followme.package_data import package_root, share_path
from followme.ros import command_line, node_start
from followme.ros.params import Param, read_params
from followme.tools import dependencies

#: Every ``~param`` of the node.
PARAMETERS = (
    Param("once", False, bool, "run the checks once, print the report and exit (0 when all is "
                               "well, 1 otherwise) instead of staying up"),
    Param("model_files", {}, dict,
          "name -> path of files that must exist (weights, profiles, classifiers)"),
    Param("period", 5.0, doc="s, how often diagnostics are refreshed", positive=True, high=3600.0),
)

#: what the nodes read from the package at run time (see launch/*.launch and the node defaults)
PACKAGE_FILES = ("config/perception.yaml", "config/gestures.yaml", "config/follower.yaml",
                 "data/gestures/gesture_svm.onnx", "data/laser/leg_detector.onnx",
                 "data/models/person-reidentification-retail-0287/FP16/"
                 "person-reidentification-retail-0287.xml",
                 "data/models/person-reidentification-retail-0287/FP16/"
                 "person-reidentification-retail-0287.bin",
                 "data/models/yolox_nano/yolox_nano.onnx", "launch/followme.launch")


def check_generated_modules():
    """'' when catkin's generated modules import beside the Python package, else the error."""
    try:
        import followme.core  # noqa: F401
        from followme.cfg import FollowerConfig, GesturesConfig, PerceptionConfig  # noqa: F401
        from followme.msg import TargetStatus  # noqa: F401 (the import is the check)
        from followme.srv import Calibrate, CalibrateRequest  # noqa: F401
    except ImportError as exc:
        return (f"catkin's generated followme modules are not importable ({exc}): source the "
                "workspace's devel/ or install/ setup.bash")
    return ""


def check_package_files():
    """Return one problem string per shipped file the nodes would not find."""
    return [f"package file {name}: no file at {share_path(name)}"
            for name in PACKAGE_FILES if not os.path.isfile(share_path(name))]


def check_model_files(model_files):
    """Return one problem string per named file that does not exist."""
    return [f"{name}: no file at {path}"
            for name, path in sorted(model_files.items())
            if not os.path.isfile(os.path.expanduser(str(path)))]


class SetupCheckNode:
    """Runs the checks and exposes them on diagnostics and ``~check``."""

    def __init__(self, params):
        self.once, self.model_files = params["once"], params["model_files"]
        self.period = params["period"]
        self.problems = []
        self.versions = {}
        self.run_checks()

    def run_checks(self):
        """Run every check; store and return the list of problems (empty when all is well)."""
        statuses = dependencies.check_requirements(
            dependencies.PYTHON_REQUIREMENTS + dependencies.ROS_REQUIREMENTS)
        self.versions = {s.requirement.module: s.version for s in statuses if s.ok}
        problems = [s.problem for s in statuses if not s.ok]
        generated = check_generated_modules()
        if generated:
            problems.append(generated)
        problems.extend(check_package_files())
        problems.extend(check_model_files(self.model_files))
        self.problems = problems
        return problems

    def report(self):
        """A human-readable report of the last check."""
        lines = [f"followme setup check: {'PROBLEMS' if self.problems else 'OK'}",
                 f"  package files: {package_root()}"]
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
    """``_once:=true`` on the command line: check, print the report, exit 0 / 1, with no master
    (every parameter from the command line). Otherwise a node (``~once`` may then come from the
    parameter server, as setup_check.launch sets it)."""
    try:
        once = command_line.command_line_values().get("once") is True
        node = SetupCheckNode(command_line.command_line_params(PARAMETERS)) if once else None
    except ValueError as exc:
        node_start.fatal_start("setup_check", exc)
    if not once:
        node = node_start.start_node("setup_check",
                                     lambda: SetupCheckNode(read_params(PARAMETERS)))
    if node.once:
        print(node.report())
        sys.exit(0 if not node.problems else 1)
    node.spin()
