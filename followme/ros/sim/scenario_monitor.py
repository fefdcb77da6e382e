"""scenario_monitor: records a closed-loop scenario and writes its metrics when it ends.

Feeds a :class:`followme.sim.metrics.ScenarioRecord` from the topics below (all times are ROS =
simulated seconds); when the ground truth reaches the scenario's duration it writes
``~output_dir/metrics.json`` (with the after-change metrics when the scenario changes the target's
look) and ``~output_dir/timeline.json``, publishes the metrics and, with
``~exit_when_done``, shuts down (a required node then ends the launch). Logs progress every 5 s
of simulated time.

ROS interface
-------------
Subscribed:
    sim/ground_truth (std_msgs/String JSON), target_pose (geometry_msgs/PoseStamped),
    target_status (followme/TargetStatus), state (std_msgs/String),
    move_base/goal (move_base_msgs/MoveBaseActionGoal), move_base/result (MoveBaseActionResult),
    sim/events (std_msgs/String): what the director did (calibration, faults).
Published:
    sim/metrics (std_msgs/String JSON, latched): {"metrics": {...}, "output_dir": ...} at the end.
Parameters: :data:`PARAMETERS` below; ``~follower/v_max``, ``~follower/t_exp`` and
    ``~follower/safety_factor`` are read with the follower's own table
    (:data:`followme.ros.follower.node.PARAMETERS`), so d_safe is the follower's.

The metrics also get, from the last ground-truth sample, ``lockstep`` (the simulator's handshake
counts: a consumer's ``timeouts`` or ``lost`` > 0 means the run was not fully in lock-step) and
``gestures_waiting`` (scripted gestures whose condition never happened).
"""
import dataclasses
import json
import os

import rospy
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseActionGoal, MoveBaseActionResult
from std_msgs.msg import String

from followme.core.follower import navigation
from followme.msg import TargetStatus
from followme.ros.follower import node as follower_node
from followme.ros.node_start import start_node
from followme.ros.params import Param, read_params
from followme.sim.appearance import first_change
from followme.sim.metrics import ScenarioRecord
from followme.sim.scenario import load_scenario

PROGRESS_PERIOD = 5.0
FOLLOWER_KEYS = ("v_max", "t_exp", "safety_factor")

#: Every ``~param`` of the node: the single source of defaults.
PARAMETERS = (
    Param("scenario", "", str, "the scenario YAML (its name and duration); required",
          allow_empty=True),
    Param("output_dir", "", str, "where metrics.json and timeline.json go; required",
          allow_empty=True),
    Param("exit_when_done", False, bool,
          "shut down when the scenario ends (a required node ends the launch)"),
    Param("false_follow_tolerance", 0.75, doc="m, see followme.sim.metrics", positive=True),
) + tuple(dataclasses.replace(p, name="follower/" + p.name)
          for p in follower_node.PARAMETERS if p.name in FOLLOWER_KEYS)


class ScenarioMonitor:
    """Subscribes the scenario's topics into a ScenarioRecord and finishes at the duration."""

    def __init__(self, params):
        if not params["scenario"] or not params["output_dir"]:
            raise ValueError("~scenario and ~output_dir are required")
        self.scenario = load_scenario(params["scenario"])
        self.output_dir = params["output_dir"]
        self.exit_when_done = params["exit_when_done"]
        self.tolerance = params["false_follow_tolerance"]
        self.d_safe = navigation.safety_distance(*(params["follower/" + k] for k in FOLLOWER_KEYS))
        self.record = ScenarioRecord()
        self.lockstep, self.gestures_waiting = None, []
        self.done = False
        self.next_progress = 0.0
        self.metrics_pub = rospy.Publisher("sim/metrics", String, queue_size=1, latch=True)
        rospy.Subscriber("sim/ground_truth", String, self.on_truth, queue_size=50)
        rospy.Subscriber("target_pose", PoseStamped, self.on_pose, queue_size=50)
        rospy.Subscriber("target_status", TargetStatus, self.on_status, queue_size=50)
        rospy.Subscriber("state", String, self.on_state, queue_size=10)
        rospy.Subscriber("move_base/goal", MoveBaseActionGoal, self.on_goal, queue_size=50)
        rospy.Subscriber("move_base/result", MoveBaseActionResult, self.on_result, queue_size=50)
        rospy.Subscriber("sim/events", String, self.on_event, queue_size=10)

    def on_pose(self, msg):
        self.record.add_pose(msg.header.stamp.to_sec(), msg.pose.position.x, msg.pose.position.y)

    def on_status(self, msg):
        self.record.add_status(msg.header.stamp.to_sec(), msg.seen, msg.tracking, msg.calibrated,
                               msg.distance, msg.threshold)

    def on_state(self, msg):
        self.record.add_state(rospy.get_time(), msg.data)

    def on_goal(self, msg):
        p = msg.goal.target_pose.pose.position
        self.record.add_goal(msg.header.stamp.to_sec(), p.x, p.y)

    def on_result(self, msg):
        self.record.add_result(msg.header.stamp.to_sec(), msg.status.status, msg.status.text)

    def on_event(self, msg):
        self.record.add_event(rospy.get_time(), msg.data)

    def on_truth(self, msg):
        if self.done:
            return
        sample = json.loads(msg.data)
        self.record.add_truth(sample)
        self.lockstep = sample.get("lockstep")
        self.gestures_waiting = sample.get("gestures_waiting", [])
        t = sample["t"]
        if t >= self.next_progress:
            self.next_progress += PROGRESS_PERIOD
            rospy.loginfo("scenario_monitor: [%s] t %5.1f / %.0f s  %-6s robot-target %.2f m  "
                          "collisions %d",
                          self.scenario.name, t, self.scenario.duration,
                          self.record.state_at(t) or "-",
                          self.record.robot_target_distance(self.record.truth[-1]),
                          sample["collisions"])
        if t >= self.scenario.duration - 1e-6:
            self.finish()

    def finish(self):
        self.done = True
        metrics = self.record.metrics(self.d_safe, self.tolerance,
                                      after=first_change(self.scenario))
        metrics["lockstep"] = self.lockstep
        metrics["gestures_waiting"] = self.gestures_waiting
        os.makedirs(self.output_dir, exist_ok=True)
        with open(os.path.join(self.output_dir, "timeline.json"), "w") as handle:
            json.dump(self.record.timeline(), handle)
        with open(os.path.join(self.output_dir, "metrics.json"), "w") as handle:
            json.dump(metrics, handle, indent=1, sort_keys=True)
        self.metrics_pub.publish(String(data=json.dumps({"metrics": metrics,
                                                         "output_dir": self.output_dir})))
        rospy.loginfo("scenario_monitor: [%s] done: %s", self.scenario.name,
                      json.dumps(metrics, sort_keys=True))
        if self.gestures_waiting:
            rospy.logwarn("scenario_monitor: [%s] gestures never shown (their condition did not "
                          "happen): %s", self.scenario.name, self.gestures_waiting)
        lockstep = self.lockstep or {}
        troubled = {k: c for k, c in lockstep.get("consumers", {}).items()
                    if c.get("timeouts") or c.get("lost")}
        if troubled:
            rospy.logwarn("scenario_monitor: [%s] not fully in lock-step: %s", self.scenario.name,
                          troubled)
        if self.exit_when_done:
            rospy.signal_shutdown(f"scenario {self.scenario.name} done")


def main():
    start_node("monitor", lambda: ScenarioMonitor(read_params(PARAMETERS)))
    rospy.spin()
