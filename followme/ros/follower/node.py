"""follower_node: target pose + gestures + robot pose -> state machine -> move_base goals.

Runs :class:`followme.core.follower.fsm.FollowerStateMachine` once per perception frame (each
``target_status``, with that frame's target_pose and persons: followme.ros.follower.frames; the
timer is the watchdog while no frame comes) and carries out its actions with a
:class:`followme.ros.follower.move_base_client.MoveBaseClient`. The robot never drives on stale
data: perception_node publishes ``target_pose`` only while its filter is valid (``t_exp`` after the
last re-identification), stamped with the frame it comes from; a pose older than
``~target_timeout`` (perception stopped, or lost the target) counts as no target.

No message makes the robot move wrongly (README "What the nodes do with bad input"):

* a ``target_pose`` with a non-finite number, a zero stamp, a stamp more than ``~stamp_tolerance``
  in the future, older than ``~target_timeout`` or older than the last one, or in a frame with no
  transform, and an unknown ``gesture``, are rejected at the subscriber, counted and named on
  /diagnostics (followme.core.time_sanity is the stamp rule);
* the control tick cannot die: any exception in it cancels the goal, stops the base (a zero
  Twist when one is configured), restarts the state machine in Steady (the robot does not resume
  on its own: show follow again), is logged at ERROR (throttled) and shown as ERROR on
  /diagnostics; the next tick runs as usual. A goal that is not finite never reaches move_base;
* a jump back of the ROS clock (simulated time restarted, a bag looped) does the same without
  the ERROR, as tf2 clears its buffer: every time-based memory of the node is void.

ROS interface
-------------
Subscribed:
    target_pose (geometry_msgs/PoseStamped): the filtered target position, stamped with the
        camera frame it was estimated for; a pose in another frame than ``~map_frame`` is
        transformed with tf2, or rejected. Rejected (throttled warning, counted on diagnostics):
        non-finite numbers, a zero, future, stale or out-of-order stamp.
    gesture (std_msgs/String): "follow" or "wait" (case and surrounding blanks ignored); anything
        else is rejected the same way.
    tf: ``~map_frame`` -> ``~base_frame`` (the robot pose).
    ``~map_topic`` (nav_msgs/OccupancyGrid, latched, ``~map_frame``; default /map), persons
        (MarkerArray), ``~laser_people_topic`` (PoseArray) and target_status
        (followme/TargetStatus): the moving search's map, people, laser people and sightings (a
        ``seen`` frame's target_pose; followme.ros.follower.search_inputs).
Published:
    state (std_msgs/String, latched): Steady, Follow, Search or Wait.
    ``~processed`` (std_msgs/Header): the stamp of each frame once its step's goals are sent (the
        simulator's lock-step waits for it; on a robot nobody needs it).
    safety_circle (visualization_msgs/Marker): a line strip of radius d_safe around the robot in
        ``~map_frame``, red while the target is inside it.
    ``~cmd_vel_topic`` (geometry_msgs/Twist): only with ``~stop_with_zero_twist`` (a zero twist
        on each stop) or ``~search_with_cmd_vel`` (the search rotation).
    /diagnostics (diagnostic_msgs/DiagnosticArray): "followme: follower" with the state,
        move_base connection, last goal, result and feedback, failures, tf and target age, rejected
        inputs and control-tick faults (ERROR for 10 s after a fault).
Actions:
    ``~move_base_action`` (move_base_msgs/MoveBaseAction, client): goals in ``~map_frame``.
Parameters: :data:`PARAMETERS` below (default, type, range, meaning of each ``~name``); read once
    at start, a bad value is fatal. config/follower.yaml holds only deployment overrides. ``~t_exp``
    is perception's target expiration (default :data:`followme.core.target.filter.T_EXP_DEFAULT`):
    launch/followme.launch passes one value to both nodes.
Search (core.follower.search_states; ~moving_search, default true): with a map, to where the
    target was last seen (re-identified, not extrapolated), then to a look-out with line of sight
    to its predicted position, turning to look, then to look-outs over the places it can have
    walked to unseen; then the sweep (without a map, only the sweep: /diagnostics says so), then
    Steady; a re-identification cancels it at once.
Dynamic reconfigure (cfg/Follower.cfg): v_max, t_exp (d_safe recomputed), follow_distance,
    goal_min_displacement, goal_min_period, applied live.
"""
import math
import threading

import diagnostic_updater
import rospy
import tf2_geometry_msgs  # noqa: F401 (registers PoseStamped with tf2's transform)
import tf2_ros
from dynamic_reconfigure.server import Server as ReconfigureServer
from geometry_msgs.msg import PoseStamped, Twist
from std_msgs.msg import String
from visualization_msgs.msg import Marker

from followme.cfg import FollowerConfig as FollowerConfigCfg
from followme.core.checks import wrap_angle
from followme.core.follower import fsm, interface, navigation
from followme.core.target.filter import T_EXP_DEFAULT
from followme.core.time_sanity import (
    FUTURE_TOLERANCE_DEFAULT,
    ClockWatch,
    StampError,
    StampGuard,
    check_stamp,
)
from followme.ros.bad_input import InputRejections, StepFaults, quote
from followme.ros.conversions import finite_pose, quaternion_yaw
from followme.ros.follower import frames, search_inputs
from followme.ros.follower.diagnostics import diagnose
from followme.ros.follower.machine_config import check_relations, machine_config
from followme.ros.follower.markers import safety_circle
from followme.ros.follower.move_base_client import MoveBaseClient
from followme.ros.node_start import clock_catch_up, start_node
from followme.ros.params import Param, read_params
from followme.ros.tf_wait import wait_for_transform

WARN_PERIOD = 5.0

#: Every ``~param`` of the node: the single source of defaults (config/follower.yaml only
#: overrides). The live ones (cfg/Follower.cfg) have the .cfg's limits, so a start value is never
#: clamped silently.
_CONFIG = interface.FollowerConfig(d_safe=1.0, follow_distance=1.5)   # its defaults: one source

PARAMETERS = (
    Param("rate", 10.0, doc="Hz, the timer: the control step while no frame comes (watchdog), "
          "cmd_vel rotation, diagnostics", low=1.0, high=100.0),
    Param("map_frame", "map", str, "goals, target and safety circle are in this frame"),
    Param("base_frame", "base_link", str, "robot pose = tf map_frame -> base_frame"),
    Param("tf_timeout", 0.05, doc="s past a stamp (or now) a lookup at it waits", positive=True,
          high=1.0),
    Param("t_exp", T_EXP_DEFAULT, doc="s, perception's target expiration (for d_safe); "
          "followme.launch passes one value to both nodes", low=0.1, high=30.0),
    Param("target_timeout", 1.0,
          doc="s, a target_pose older than this counts as no target (then Search)",
          positive=True, high=10.0),
    Param("stamp_tolerance", FUTURE_TOLERANCE_DEFAULT,
          doc="s, a target_pose stamped further ahead of this node's clock is rejected (clock "
          "skew between machines)", low=0.0, high=10.0),
    Param("v_max", 0.3, doc="m/s, the base's maximum speed (set move_base's max_vel_x to match)",
          low=0.05, high=2.0),
    Param("safety_factor", navigation.PAPER_SAFETY_FACTOR,
          doc="d_safe = safety_factor * v_max * t_exp (paper Eq. 2: 1.4 * 0.3 * 3 = 1.26 m)",
          positive=True, high=5.0),
    Param("follow_distance", 1.5, doc="m, the goal stands this far before the target (>= d_safe)",
          positive=True, low=0.0, high=10.0),
    Param("goal_min_displacement", _CONFIG.goal_min_displacement,
          doc="m, re-send the goal when the target moved more than this",
          positive=True, low=0.0, high=5.0),
    Param("goal_min_period", _CONFIG.goal_min_period,
          doc="s, or when this long passed since the last goal",
          positive=True, low=0.0, high=30.0),
    Param("search_step_angle", _CONFIG.search_step_angle,
          doc="rad per in-place search step (at most one full turn)",
          positive=True, high=2 * math.pi),
    Param("search_step_period", _CONFIG.search_step_period,
          doc="s allowed per search step", positive=True, high=30.0),
    Param("search_with_cmd_vel", False, bool,
          "rotate with a Twist on ~cmd_vel_topic instead of move_base"),
    Param("search_angular_speed", 0.5, doc="rad/s, only with ~search_with_cmd_vel", positive=True,
          high=5.0),
    Param("stop_with_zero_twist", False, bool,
          "publish a zero Twist on ~cmd_vel_topic at every stop"),
    Param("cmd_vel_topic", "cmd_vel", str,
          "Twist topic of ~search_with_cmd_vel / ~stop_with_zero_twist"),
    Param("move_base_action", "move_base", str, "move_base action namespace"),
    Param("server_wait", 5.0, doc="wall s, bounded wait for move_base at start (then retries)",
          positive=True, high=60.0),
    Param("retry_backoff_initial", 0.5,
          doc="s, first retry after an aborted / rejected goal, doubling...",
          positive=True, high=60.0),
    Param("retry_backoff_max", 8.0, doc="s, ...up to this (>= ~retry_backoff_initial)",
          positive=True, high=600.0),
    Param("diagnostic_period", 1.0,
          doc="s, /diagnostics period (read by diagnostic_updater itself)",
          positive=True, high=60.0),
) + search_inputs.PARAMETERS + frames.PARAMETERS


class FollowerNode:
    """Feeds the state machine from topics and tf and executes its actions."""

    def __init__(self, params):
        self.params = params
        self.config = machine_config(params)
        self.machine = fsm.FollowerStateMachine(self.config)
        self.map_frame = params["map_frame"]
        self._lock = threading.Lock()
        # one control step at a time (frame callbacks and the timer)
        self._step_lock = threading.Lock()
        self._last_now = None        # the last step's time: steps never go back in time
        self._running = False        # frames step once the node is fully up
        self._target = None          # (x, y, stamp seconds) in the map frame
        self._gesture = None
        self._robot = None
        self._tf_ok = False
        self._rotation = None        # (angular velocity, timer ticks left) of a cmd_vel rotation
        self._published_state = None
        self.rejections = InputRejections("follower", WARN_PERIOD)
        self.faults = StepFaults("follower", "control tick", WARN_PERIOD)
        self.stamps = StampGuard(params["stamp_tolerance"], max_age=params["target_timeout"],
                                 what="target_pose stamp")
        self.clock, self.clock_catch_up = ClockWatch(), clock_catch_up(params["stamp_tolerance"])

        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.state_pub = rospy.Publisher("state", String, queue_size=1, latch=True)
        self.marker_pub = rospy.Publisher("safety_circle", Marker, queue_size=1)
        self.twist_pub = None
        if params["stop_with_zero_twist"] or params["search_with_cmd_vel"]:
            self.twist_pub = rospy.Publisher(params["cmd_vel_topic"], Twist, queue_size=1)
        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID("followme")
        self.updater.add("followme: follower", self.diagnose)
        self.client = MoveBaseClient(params["move_base_action"], self.map_frame,
                                     params["retry_backoff_initial"], params["retry_backoff_max"])
        self._publish_state()
        self.frames = frames.FrameSync(params, self.map_frame)
        self.search = search_inputs.SearchInputs(params, self.map_frame, self.rejections,
                                                   on_frame=self.on_frame,
                                                   on_persons=self.frames.persons)
        rospy.Subscriber("target_pose", PoseStamped, self.on_target, queue_size=1)
        rospy.Subscriber("gesture", String, self.on_gesture, queue_size=5)
        rospy.loginfo("follower: d_safe %.2f m, follow distance %.2f m, waiting up to %.1f s for "
                      "move_base", self.config.d_safe, self.config.follow_distance,
                      params["server_wait"])
        if not self.client.wait_for_server(params["server_wait"]):
            rospy.logwarn("follower: move_base action server '%s' not available; running without "
                          "it and retrying", rospy.resolve_name(params["move_base_action"]))
        self.reconfigure = ReconfigureServer(FollowerConfigCfg, self.on_reconfigure)
        # reset=True: the timer survives a jump back of the ROS clock (by default its thread dies)
        self.timer = rospy.Timer(rospy.Duration(1.0 / params["rate"]), self.tick, reset=True)
        self._running = True

    def on_reconfigure(self, config, _level):
        """dynamic_reconfigure: v_max / t_exp (d_safe recomputed), follow distance, goal throttle.

        A follow distance below the new d_safe is raised to d_safe (and reported back).
        """
        params = dict(self.params, v_max=config.v_max, t_exp=config.t_exp,
                      goal_min_displacement=config.goal_min_displacement,
                      goal_min_period=config.goal_min_period,
                      follow_distance=config.follow_distance)
        d_safe = navigation.safety_distance(params["v_max"], params["t_exp"],
                                            params["safety_factor"])
        if params["follow_distance"] < d_safe:
            rospy.logwarn("follower: follow_distance %.2f m < d_safe %.2f m: using d_safe",
                          params["follow_distance"], d_safe)
            params["follow_distance"] = config.follow_distance = d_safe
        try:
            new = machine_config(params)
        except ValueError as exc:
            rospy.logerr("follower: reconfigure rejected: %s", exc)
            for name in ("v_max", "t_exp", "follow_distance", "goal_min_displacement",
                         "goal_min_period"):
                setattr(config, name, self.params[name])
            return config
        with self._lock:
            self.params, self.config = params, new
            self.machine.userdata.config = new
        rospy.loginfo("follower: reconfigured: d_safe %.2f m, follow distance %.2f m",
                      new.d_safe, new.follow_distance)
        return config

    def on_target(self, msg):
        """Store a target_pose that passes every check; reject (count, say why) any other."""
        try:
            finite_pose(msg.pose)
            if msg.header.stamp.is_zero():
                raise ValueError("no stamp (0)")
            if msg.header.frame_id != self.map_frame:
                try:
                    frame, stamp, timeout = (msg.header.frame_id, msg.header.stamp,
                                             self.params["tf_timeout"])
                    wait_for_transform(self.tf_buffer, self.map_frame, frame, stamp, timeout)
                    msg = self.tf_buffer.transform(msg, self.map_frame)
                except tf2_ros.TransformException as exc:
                    raise ValueError(f"in '{msg.header.frame_id}', no transform to "
                                     f"'{self.map_frame}': {exc}") from None
                finite_pose(msg.pose)
            stamp = msg.header.stamp.to_sec()
            now = self.clock_catch_up.now_for(stamp)   # outside the lock: it may wait for /clock
            with self._lock:
                self.stamps.check(stamp, now)
                self._target = (msg.pose.position.x, msg.pose.position.y, stamp)
        except ValueError as exc:      # StampError included
            self.rejections.reject("target_pose", str(exc))
            return
        self.search.add_pose(msg.pose.position.x, msg.pose.position.y, stamp)
        self.frames.pose(stamp)

    def on_gesture(self, msg):
        gesture = msg.data.strip().lower() if isinstance(msg.data, str) else None
        if gesture not in interface.GESTURES:
            self.rejections.reject("gesture", f"unknown gesture {quote(msg.data)} "
                                   f"(valid: {', '.join(interface.GESTURES)})")
            return
        with self._lock:
            self._gesture = gesture

    def lookup_robot_pose(self, stamp=None):
        """``(x, y, yaw)`` of the base in the map frame from tf (at ``stamp`` when tf has it
        within ``~tf_timeout`` past it, followme.ros.tf_wait: a frame's own pose; else the
        latest), or None."""
        base, timeout = self.params["base_frame"], self.params["tf_timeout"]
        try:
            at = rospy.Time.from_sec(stamp) if stamp is not None else None
            if at is not None and wait_for_transform(self.tf_buffer, self.map_frame, base, at,
                                                     timeout):
                t = self.tf_buffer.lookup_transform(self.map_frame, base, at)
            else:
                self.frames.latest_poses += at is not None
                t = self.tf_buffer.lookup_transform(self.map_frame, base, rospy.Time(0))
        except tf2_ros.TransformException as exc:
            rospy.logwarn_throttle(WARN_PERIOD, f"follower: no robot pose ({self.map_frame} -> "
                                   f"{self.params['base_frame']}), no goal is sent: {exc}")
            return None
        translation = t.transform.translation
        return (translation.x, translation.y, quaternion_yaw(t.transform.rotation))

    def observe(self, now, people=None):
        """The :class:`interface.Observation` at ``now`` (takes the pending gesture; ``people``
        None: the latest)."""
        with self._lock:
            target, gesture, self._gesture = self._target, self._gesture, None
        valid = target is not None and self._fresh(target[2], now)
        sightings, sighting, perceiving = self.search.sighting(now)
        return interface.Observation(target=None if target is None else target[:2],
                                     target_valid=valid, robot_pose=self._robot, gesture=gesture,
                                     candidates=self.search.people(now, True),
                                     people=self.search.people(now) if people is None else people,
                                     target_stamp=None if target is None else target[2],
                                     sightings=sightings, sighting=sighting, perceiving=perceiving)

    def _fresh(self, stamp, now):
        """Whether a stored target stamp is fresh at ``now`` (time_sanity: not stale, not in the
        future)."""
        try:
            check_stamp(stamp, now, self.params["stamp_tolerance"], self.params["target_timeout"])
        except StampError:
            return False
        return True

    def tick(self, _event=None):
        """The timer: the control step only after ``~frame_timeout`` without a frame; rotation,
        diagnostics."""
        self._control(None, None)

    def on_frame(self, msg):
        """An accepted target_status: the control step of its frame, then the frame's
        ``~processed``."""
        stamp = msg.header.stamp.to_sec()
        missing = self.frames.wait_for(stamp, bool(msg.tracking), int(msg.persons))
        if not self._running:         # a status during start-up: the simulator re-sends the frame
            return
        self._control(rospy.get_time(), (stamp, () if msg.persons == 0 else None, stamp))
        self.frames.stepped(stamp, rospy.get_time(), missing)

    def _control(self, ros_now, frame):
        """One step (``frame``: (stamp, people), None: the timer). It cannot die (see the module
        docstring)."""
        with self._step_lock:
            # the timer's: read under the lock
            ros_now = rospy.get_time() if ros_now is None else ros_now
            try:
                jump = self.clock.update(ros_now)
                if jump is not None:
                    rospy.logwarn(f"follower: the ROS clock jumped back by {jump:.3f} s: goal "
                                  "cancelled, target forgotten, state machine restarted in Steady")
                    self._restart()
                    self.frames.reset()
                    self.updater.force_update()   # its next-update time is in the future now
                if frame is not None or self.frames.watchdog_due(ros_now):
                    now = frame[0] if frame is not None else ros_now
                    now = now if self._last_now is None else max(now, self._last_now)
                    self._last_now = now
                    self._step(now, *(frame[1:] if frame is not None else ()))
                if frame is None:
                    self._drive_rotation()
            except Exception as exc:  # noqa: BLE001 -- the control loop must survive any fault
                self.faults.record(exc, "goal cancelled, base stopped, state machine restarted "
                                   "in Steady")
                self._restart()
            try:
                self.updater.update()
            except Exception as exc:  # noqa: BLE001
                rospy.logerr_throttle(WARN_PERIOD, f"follower: diagnostics failed: {exc!r}")

    def _step(self, now, people=None, stamp=None):
        self._robot = self.lookup_robot_pose(stamp)
        self._tf_ok = self._robot is not None
        self.machine.set_map(self.search.grid)   # every step: a restarted machine gets it too
        config = self.search.with_camera(self.config)   # camera_info's field of view, once it came
        if config is not self.config:
            with self._lock:
                self.config = self.machine.userdata.config = config
        observation = self.observe(now, people)
        for action in self.machine.step(observation, now):
            self.execute(action, now)
        self.client.poll(now)
        self._publish_state()
        self._publish_circle(observation)

    def _restart(self):
        """Stop the robot and start over: cancel the goal, a zero Twist (when configured), forget
        the target and any pending gesture, a new state machine in Steady. Never raises."""
        self._last_now = None
        steps = (("cancel the goal", self.client.cancel), ("stop the base", self._stop_base),
                 ("restart the state machine", self._reset_machine),
                 ("publish the state", self._publish_state))
        for what, step in steps:
            try:
                step()
            except Exception as exc:  # noqa: BLE001 -- each step is tried, whatever the others did
                rospy.logerr_throttle(WARN_PERIOD, f"follower: could not {what}: {exc!r}")

    def _stop_base(self):
        self._rotation = None
        if self.twist_pub is not None:
            self.twist_pub.publish(Twist())

    def _reset_machine(self):
        with self._lock:
            self._target = self._gesture = None
            self.stamps.reset()
            self.machine = fsm.FollowerStateMachine(self.config)
        self.search.reset()

    def execute(self, action, now):
        """Carry out one action of the state machine."""
        if isinstance(action, interface.SendGoal):
            self._rotation = None
            self.client.send(action.x, action.y, action.yaw, now)
        elif isinstance(action, interface.CancelGoal):
            self.client.cancel()
        elif isinstance(action, interface.Stop):
            rotating, self._rotation = self._rotation is not None, None
            if self.twist_pub is not None and (rotating or self.params["stop_with_zero_twist"]):
                self.twist_pub.publish(Twist())
        elif isinstance(action, interface.Rotate):
            self._rotate(action, now)
        else:
            raise TypeError(f"unknown action {action!r}")

    def _rotate(self, action, now):
        if self.params["search_with_cmd_vel"]:
            # whole timer periods, at a speed <= ~search_angular_speed that makes the angle exact
            period = 1.0 / self.params["rate"]
            ticks = max(1, math.ceil(abs(action.angle) /
                                     (self.params["search_angular_speed"] * period) - 1e-9))
            self._rotation = (action.angle / (ticks * period), ticks)
            return
        if self._robot is None:
            rospy.logwarn_throttle(WARN_PERIOD, "follower: search rotation skipped, no robot pose")
            return
        x, y, yaw = self._robot
        target_yaw = action.yaw if action.yaw is not None else yaw + action.angle
        self.client.send(x, y, wrap_angle(target_yaw), now)

    def _drive_rotation(self):
        if self._rotation is None:
            return
        speed, ticks = self._rotation
        twist = Twist()
        if ticks > 0:
            twist.angular.z = speed
            self._rotation = (speed, ticks - 1)
        else:
            self._rotation = None
        self.twist_pub.publish(twist)

    def _publish_state(self):
        if self.machine.current != self._published_state:
            self._published_state = self.machine.current
            self.state_pub.publish(String(data=self.machine.current))

    def _publish_circle(self, observation):
        if self._robot is None:
            return
        inside = observation.alpha and navigation.inside_safety_circle(
            self._robot, observation.target, self.config.d_safe)
        self.marker_pub.publish(safety_circle(self._robot, self.config.d_safe, inside,
                                              self.map_frame, rospy.Time.now()))

    def diagnose(self, stat):
        """diagnostic_updater task (:func:`followme.ros.follower.diagnostics.diagnose`)."""
        with self._lock:
            target = self._target
        return diagnose(stat, self, target, self._tf_ok)

def main():
    node = start_node("follower", lambda: FollowerNode(check_relations(read_params(PARAMETERS))))
    rospy.spin()
    node.timer.shutdown()
