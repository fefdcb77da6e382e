"""scenario_director: calibrates the target at the start of a scenario and runs scripted faults.

At scenario time 0 (the simulator starts its world once perception serves ``calibrate``) it
calls perception's real ``calibrate`` service with ``~calibration_samples`` frames, while the
scenario keeps the target alone in front of the robot. Then it carries out ``~events`` at their
simulated times. Everything it does is announced on ``sim/events`` for the monitor.

Events (``~events``, a list of dicts, times in simulated seconds):
    {t: 30.0, action: kill_perception}: ``rosnode kill`` of ``~perception_node``; roslaunch
        respawns it (respawn="true") and the new process loads ``~profile_path`` from disk.

ROS interface
-------------
Published:
    sim/events (std_msgs/String): "calibrated lambda=... samples=...", "calibration failed: ...",
        "kill_perception", "profile missing" (latched history is not kept: the monitor records).
Services called:
    calibrate (followme/Calibrate).
Parameters:
    ~calibration_samples (int, 20), ~perception_node (str, /followme/perception),
    ~profile_path (str): checked to exist before a kill, ~events (list, []).
"""
import os

import rosnode
import rospy
from std_msgs.msg import String

from followme.ros.node_start import start_node
from followme.srv import Calibrate

ACTIONS = ("kill_perception",)


def parse_events(values):
    """``[{t, action}]`` -> sorted ``[(t, action)]``; ValueError naming a bad entry."""
    if not isinstance(values, list):
        raise ValueError(f"~events must be a list, got {values!r}")
    out = []
    for i, event in enumerate(values):
        if not isinstance(event, dict) or set(event) != {"t", "action"}:
            raise ValueError("~events[%d] must be {t, action}, got %r" % (i, event))
        if event["action"] not in ACTIONS:
            raise ValueError("~events[%d].action must be one of %s, got %r" % (i, ACTIONS, event["action"]))
        out.append((float(event["t"]), event["action"]))
    return sorted(out)


class ScenarioDirector:
    """Calibration at the start, then the scripted events."""

    def __init__(self):
        self.samples = int(rospy.get_param("~calibration_samples", 20))
        if self.samples < 3:
            raise ValueError("~calibration_samples must be >= 3, got %d" % self.samples)
        self.perception = rospy.get_param("~perception_node", "/followme/perception")
        self.profile_path = rospy.get_param("~profile_path", "")
        self.events = parse_events(rospy.get_param("~events", []))
        self.pub = rospy.Publisher("sim/events", String, queue_size=10)

    def announce(self, text):
        rospy.loginfo("scenario_director: t %.2f s: %s", rospy.get_time(), text)
        self.pub.publish(String(data=text))

    def calibrate(self):
        rospy.wait_for_service("calibrate")
        while not rospy.is_shutdown() and rospy.get_time() <= 0.0:   # the world has started
            rospy.sleep(0.05)
        response = rospy.ServiceProxy("calibrate", Calibrate)(samples=self.samples, duration=0.0)
        if response.success:
            self.announce("calibrated lambda=%.3f samples=%d skipped=%d"
                          % (response.threshold, response.samples, response.skipped))
        else:
            self.announce(f"calibration failed: {response.message}")

    def run(self):
        self.calibrate()
        for t, action in self.events:
            while not rospy.is_shutdown() and rospy.get_time() < t:
                rospy.sleep(0.05)
            if rospy.is_shutdown():
                return
            if action == "kill_perception":
                if not os.path.isfile(self.profile_path):
                    self.announce(f"profile missing: {self.profile_path}")
                rosnode.kill_nodes([self.perception])
                self.announce("kill_perception")


def main():
    director = start_node("director", ScenarioDirector)
    director.run()
    rospy.spin()
