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
    move_base/recovery_status (move_base_msgs/RecoveryStatus: real move_base only),
    sim/events (std_msgs/String): what the director did (calibration, faults),
    tf: map -> base_link at each ground-truth sample's time (the robot's estimated position: perfect
    with the stand-in, AMCL's with move_base). A sample whose transform is not in the buffer
    within ``~localisation_wait`` s of simulated time (judged by the later ground-truth samples; at
    the end, a bounded wait) counts in ``localisation_lookups_failed``.
Published:
    sim/metrics (std_msgs/String JSON, latched): {"metrics": {...}, "output_dir": ...} at the end.
Parameters: :data:`PARAMETERS` below; ``~follower/v_max``, ``~follower/t_exp``,
    ``~follower/safety_factor`` and ``~follower/follow_distance`` are read with the follower's own
    table (:data:`followme.ros.follower.node.PARAMETERS`), so d_safe and follow_distance (raised
    to d_safe as the follower does) are the follower's.

The metrics also get ``navigation`` (``~navigation``: the stack that drove the robot) and, from
the last ground-truth sample, ``lockstep`` (the simulator's handshake
counts: a consumer's ``timeouts`` or ``lost`` > 0 means the run was not fully in lock-step) and
``gestures_waiting`` (scripted gestures whose condition never happened).
"""
import dataclasses
import json
import os

import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseActionGoal, MoveBaseActionResult, RecoveryStatus
from std_msgs.msg import String

from followme.core.follower import navigation
from followme.msg import TargetStatus
from followme.ros.follower import node as follower_node
from followme.ros.node_start import start_node
from followme.ros.params import Param, read_params
from followme.ros.tf_wait import wait_for_transform
from followme.sim.appearance import first_change
from followme.sim.metrics import ScenarioRecord
from followme.sim.scenario import load_scenario

PROGRESS_PERIOD = 5.0
FOLLOWER_KEYS = ("v_max", "t_exp", "safety_factor")     # d_safe's, in safety_distance's order
MAP_FRAME, BASE_FRAME = "map", "base_link"              # the simulator's frames
NAVIGATION = ("standin", "move_base")

#: Every ``~param`` of the node: the single source of defaults.
PARAMETERS = (
    Param("scenario", "", str, "the scenario YAML (its name and duration); required",
          allow_empty=True),
    Param("output_dir", "", str, "where metrics.json and timeline.json go; required",
          allow_empty=True),
    Param("exit_when_done", False, bool,
          "shut down when the scenario ends (a required node ends the launch)"),
    Param("false_follow_tolerance", 0.75, doc="m, see followme.sim.metrics", positive=True),
    Param("navigation", "standin", str, "the stack that drives the robot (metrics.json navigation)",
          choices=NAVIGATION),
    Param("localisation_wait", 0.5, doc="s of simulated time a ground-truth sample waits for its "
          "tf map -> base_link (then the lookup counts as failed)", positive=True, high=5.0),
) + tuple(dataclasses.replace(p, name="follower/" + p.name)
          for p in follower_node.PARAMETERS if p.name in FOLLOWER_KEYS + ("follow_distance",))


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
        self.follow_distance = max(params["follower/follow_distance"], self.d_safe)
        self.navigation = params["navigation"]
        self.localisation_wait = params["localisation_wait"]
        self.pending = []     # ground-truth times whose map -> base_link is not looked up yet
        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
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
        rospy.Subscriber("move_base/recovery_status", RecoveryStatus, self.on_recovery,
                         queue_size=10)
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

    def on_recovery(self, msg):
        stamp = msg.pose_stamped.header.stamp.to_sec()
        self.record.add_recovery(stamp or rospy.get_time(), msg.recovery_behavior_name)
        rospy.loginfo("scenario_monitor: [%s] move_base recovery %d/%d: %s", self.scenario.name,
                      msg.current_recovery_number + 1, msg.total_number_of_recoveries,
                      msg.recovery_behavior_name)

    def on_event(self, msg):
        self.record.add_event(rospy.get_time(), msg.data)

    def look_up_estimates(self, now, final=False):
        """Record map -> base_link at each pending ground-truth time that the buffer can give;
        count as failed those older than ``~localisation_wait`` at ``now`` (all, when ``final``)."""
        waiting = []
        for t in self.pending:
            stamp = rospy.Time.from_sec(t)
            try:
                if self.tf_buffer.can_transform(MAP_FRAME, BASE_FRAME, stamp):
                    p = self.tf_buffer.lookup_transform(MAP_FRAME, BASE_FRAME, stamp).transform
                    self.record.add_estimate(t, p.translation.x, p.translation.y)
                    continue
            except tf2_ros.TransformException as exc:
                rospy.logdebug("scenario_monitor: map -> base_link at %.2f: %s", t, exc)
            if final or now - t > self.localisation_wait:
                self.record.add_estimate_failure(t)
            else:
                waiting.append(t)
        self.pending = waiting

    def on_truth(self, msg):
        if self.done:
            return
        sample = json.loads(msg.data)
        self.record.add_truth(sample)
        self.pending.append(self.record.truth[-1]["t"])
        self.look_up_estimates(self.record.truth[-1]["t"])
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
        if self.pending:      # the last samples' transforms: one bounded wait for the newest
            wait_for_transform(self.tf_buffer, MAP_FRAME, BASE_FRAME,
                               rospy.Time.from_sec(self.pending[-1]), self.localisation_wait)
            self.look_up_estimates(self.pending[-1], final=True)
        metrics = self.record.metrics(self.d_safe, self.tolerance,
                                      after=first_change(self.scenario),
                                      follow_distance=self.follow_distance)
        metrics["navigation"] = self.navigation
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
