"""scenario_director: calibrates the target at the start of a scenario and runs scripted faults.

At scenario time ``~calibrate_at`` (the simulator starts its world once perception serves
``calibrate``; in lock-step its clock passes the first frame only once every consumer answered
it, so no re-sent start-up frame is a calibration sample) it calls perception's real
``calibrate`` service with ``~calibration_samples`` frames, while the scenario keeps the target
alone in front of the robot, and announces ``calibrating`` once perception says on /rosout that
it started collecting (its "perception_node: calibrating (" line; at most ``~calibrating_timeout``
wall seconds after sending the call, then with a warning). scenario.launch holds the simulator's
clock just after ``~calibrate_at``, before the next frame, until that announcement (sim_node's start
gate, followme.ros.sim.gates), so the calibration's first frame is the same in every run however
long the call takes to reach perception (a fixed wall-time grace did not, nor a gate at the frame's
own time, which the call raced: under load the first frame moved and lambda with it, 1.62 vs 1.81).
Then it carries out ``~events`` at their simulated times. Everything it does is announced on
``sim/events``, for the monitor and for the simulator's gestures that wait for a condition
(:mod:`followme.sim.conditions`: the first word of an announcement is its condition).

Events (``~events``, a list of dicts, times in simulated seconds):
    {t: 30.0, action: kill_perception}: ``rosnode kill`` of ``~perception_node``; roslaunch
        respawns it (respawn="true") and the new process loads ``~profile_path`` from disk. Once
        the old process has gone and the new one published its first ``target_status``, the
        director announces ``perception_restarted``.
    {t: 55.0, action: kill_move_base}: ``rosnode kill`` of ``~move_base_node`` (the real one of
        scenario.launch navigation:=move_base; launch/navigation.launch respawns it): the base
        stops once its last cmd_vel is stale, and the follower holds its goals until the new
        server is up.

ROS interface
-------------
Subscribed:
    target_status (followme/TargetStatus): only to see a killed perception come back.
    /rosout (rosgraph_msgs/Log): only for perception's "calibrating" line.
Published:
    sim/events (std_msgs/String): "calibrating", "calibrated lambda=... samples=... skipped=...",
        "calibration_failed: ...", "kill_perception", "kill_move_base",
        "profile_missing: ..." (before a kill),
        "perception_restarted calibrated=true|false"; no latched history (the monitor records).
Services called:
    calibrate (followme/Calibrate).
Parameters: :data:`PARAMETERS` below.
"""
import os
import threading
import time

import rosnode
import rospy
from rosgraph_msgs.msg import Log
from std_msgs.msg import String

from followme.msg import TargetStatus
from followme.ros.node_start import start_node
from followme.ros.params import Param, read_params
from followme.srv import Calibrate

ACTIONS = ("kill_perception", "kill_move_base")
GONE_TIMEOUT_S = 30.0       # wall s for a killed perception's connection to close
# perception_node logs it once collecting started
CALIBRATING_LINE = "perception_node: calibrating ("

#: Every ``~param`` of the node: the single source of defaults.
PARAMETERS = (
    Param("calibration_samples", 20, int, "frames of the target alone for the calibrate call",
          low=3),
    Param("calibrate_at", 0.5, doc="s of simulated time at which the calibrate call starts",
          low=0.0),
    Param("calibrating_timeout", 30.0, doc="wall s to wait for perception's 'calibrating' log line "
          "after the calibrate call before announcing calibrating anyway", positive=True,
          high=600.0),
    Param("perception_node", "/followme/perception", str, "the node kill_perception kills"),
    Param("move_base_node", "/followme/move_base", str, "the node kill_move_base kills"),
    Param("profile_path", "", str, "perception's profile; checked to exist before a kill",
          allow_empty=True),
    Param("events", [], list,
          "scripted faults [{t, action}], t in simulated s; actions: " + ", ".join(ACTIONS)),
)


def parse_events(values):
    """``[{t, action}]`` -> sorted ``[(t, action)]``; ValueError naming a bad entry."""
    if not isinstance(values, list):
        raise ValueError(f"~events must be a list, got {values!r}")
    out = []
    for i, event in enumerate(values):
        if not isinstance(event, dict) or set(event) != {"t", "action"}:
            raise ValueError(f"~events[{i}] must be {{t, action}}, got {event!r}")
        if event["action"] not in ACTIONS:
            raise ValueError(f"~events[{i}].action must be one of {ACTIONS}, "
                             f"got {event['action']!r}")
        t = event["t"]
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not t >= 0:
            raise ValueError(f"~events[{i}].t must be a time >= 0 (s), got {t!r}")
        out.append((float(t), event["action"]))
    return sorted(out)


class ScenarioDirector:
    """Calibration at the start, then the scripted events."""

    def __init__(self, params):
        self.samples, self.calibrate_at = params["calibration_samples"], params["calibrate_at"]
        self.calibrating_timeout = params["calibrating_timeout"]
        self.collecting = threading.Event()
        self.perception = params["perception_node"]
        self.move_base = params["move_base_node"]
        self.profile_path = params["profile_path"]
        self.events = parse_events(params["events"])
        self.pub = rospy.Publisher("sim/events", String, queue_size=10)
        self.restart_pending = threading.Event()
        self.status_sub = rospy.Subscriber("target_status", TargetStatus, self.on_status,
                                           queue_size=1)
        self.log_sub = rospy.Subscriber("/rosout", Log, self.on_log, queue_size=50)

    def announce(self, text):
        rospy.loginfo("scenario_director: t %.2f s: %s", rospy.get_time(), text)
        self.pub.publish(String(data=text))

    def on_log(self, msg):
        if msg.msg.startswith(CALIBRATING_LINE):
            self.collecting.set()

    def on_status(self, msg):
        if self.restart_pending.is_set():
            self.restart_pending.clear()
            self.announce(f"perception_restarted calibrated={str(msg.calibrated).lower()}")

    def calibrate(self):
        rospy.wait_for_service("calibrate")
        # wall-time polling: the simulator may hold its clock right at calibrate_at (a sleep in
        # simulated time that ends past it would never wake)
        while not rospy.is_shutdown() and rospy.get_time() < max(self.calibrate_at, 1e-3):
            time.sleep(0.01)
        result = {}

        def call():
            try:
                result["response"] = rospy.ServiceProxy("calibrate", Calibrate)(
                    samples=self.samples, duration=0.0)
            except (rospy.ServiceException, rospy.ROSInterruptException) as exc:
                result["error"] = exc

        caller = threading.Thread(target=call, daemon=True)
        caller.start()
        if not self.collecting.wait(self.calibrating_timeout):
            rospy.logwarn("scenario_director: no 'calibrating' line from perception %.0f s after "
                          "the calibrate call; announcing calibrating anyway",
                          self.calibrating_timeout)
        self.announce("calibrating")
        caller.join()
        response = result.get("response")
        if response is None:
            self.announce(f"calibration_failed: {result.get('error')!r}")
        elif response.success:
            self.announce(f"calibrated lambda={response.threshold:.3f} samples={response.samples} "
                          f"skipped={response.skipped}")
        else:
            self.announce(f"calibration_failed: {response.message}")

    def kill_perception(self):
        if not os.path.isfile(self.profile_path):
            self.announce(f"profile_missing: {self.profile_path}")
        self.announce("kill_perception")
        rosnode.kill_nodes([self.perception])
        threading.Thread(target=self._watch_restart, daemon=True).start()

    def kill_move_base(self):
        self.announce("kill_move_base")
        rosnode.kill_nodes([self.move_base])

    def _watch_restart(self):
        """Once the killed process's connection has closed, the next status is the new process's."""
        deadline = time.monotonic() + GONE_TIMEOUT_S
        while self.status_sub.get_num_connections() > 0 and time.monotonic() < deadline:
            time.sleep(0.02)
        self.restart_pending.set()

    def run(self):
        self.calibrate()
        for t, action in self.events:
            while not rospy.is_shutdown() and rospy.get_time() < t:
                rospy.sleep(0.05)
            if rospy.is_shutdown():
                return
            if action == "kill_perception":
                self.kill_perception()
            elif action == "kill_move_base":
                self.kill_move_base()


def main():
    director = start_node("director", lambda: ScenarioDirector(read_params(PARAMETERS)))
    director.run()
    rospy.spin()
