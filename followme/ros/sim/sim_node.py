"""sim_node: the simulated RGB-D world of a scenario file, with a move_base stand-in.

Runs :class:`followme.sim.world.World` with a fixed step ``~dt`` (the world never reads a wall
clock), renders the robot's level RGB-D camera every ``~camera_period`` of simulated time
(:class:`followme.ros.sim.camera.SimCamera`), and serves ``move_base`` through
:class:`followme.ros.sim.move_base.MoveBaseStandIn`, a test double for move_base + AMCL (perfect
localisation, the scenario map inflated by the robot radius, people as obstacles). The scenario
YAML (:mod:`followme.sim.scenario`) drives everything, its appearance and lighting changes and
its gestures included; gestures that wait for a condition (``after``) hear of it here, from the
director's ``sim/events`` and the follower's ``state`` (:mod:`followme.sim.conditions`).

Time: with ``/use_sim_time`` true (set it globally,
``<param name="/use_sim_time" value="true"/>`` before any node starts, so every node follows the
simulator) this node publishes ``/clock`` = scenario time and paces steps at most at
``~real_time_factor`` x real time (a slow step lowers the achieved factor, never changes the
step). Without sim time it runs at real time (factor 1), stamps = start wall time + scenario time.

Lock-step (``~lockstep``, needs sim time; a test-harness feature, not part of the robot's
graph): after publishing a camera frame stamped T the world steps once more (T + dt; move_base
takes no new goal in that step, however fast the consumers answered) and the clock then waits
until every topic of ``~lockstep_consumers`` answered that frame (a message with a Header stamped
in (T - camera_period + dt, T + 1.5 dt]: perception's ``target_status``, the gesture node's
``gestures/processed``), so each simulated second gets the same number of processed frames
however busy the machine is. Bounded: a consumer that does not answer within
``~lockstep_timeout`` (wall s) is not waited for until it answers again; one that goes away
(killed, respawning) is waited for up to ``~lockstep_restart_timeout`` while the frame is re-sent
every ``~lockstep_resend_period`` (so a respawn costs no simulated time), then the simulation
goes on without it. A consumer that sleeps in simulated time meanwhile (tf2's lookup polling for
a transform the image overtook) is woken by 1 ms nudges of the clock after 1 s (at most half a
step; the world stays put). All of it is logged, on /diagnostics, and counted in the ground
truth's ``lockstep`` (see :mod:`followme.sim.lockstep`). Without it (free-running, interactive
use with rviz) the clock never waits and a busy pipeline drops frames.
Gates (:mod:`followme.ros.sim.gates`): the clock also stops at the start (``~hold_until``) and
after the calibration's frames (``~hold_again_until``) until the director's announcement.

ROS interface
-------------
Subscribed:
    cmd_vel (geometry_msgs/Twist): used while no move_base goal is active, for
        ``~cmd_vel_timeout``.
    ~events_topic (std_msgs/String, sim/events), ~state_topic (std_msgs/String, state): conditions
        of the scenario's gestures (the director's announcements, the follower's state).
    ~lockstep_consumers: the answers of the handshake (any type with a std_msgs/Header first).
Published:
    /clock (rosgraph_msgs/Clock): only with /use_sim_time.
    camera/color/image_raw (sensor_msgs/Image rgb8), camera/aligned_depth_to_color/image_raw
        (16UC1 mm, 0 = no depth), camera/color/camera_info, camera/instance_mask
        (16UC1: 0 background, k = person k of the scenario, 1-based): all in
        ``~optical_frame``, same stamp.
    map (nav_msgs/OccupancyGrid, latched), odom (nav_msgs/Odometry: the noisy wheel odometry).
    sim/ground_truth (std_msgs/String, JSON, map frame): {scenario, duration, t,
        robot {x, y, yaw, v, w}, target_id,
        people [{id, name, x, y, yaw, moving, gesture, visible}],
        collisions (count of contacts begun), in_contact, goal {x, y, yaw} or null,
        goal_taken_at (t of the step that took the last goal),
        gestures_waiting [{person, index, after}],
        lockstep {mode, frames, wait_s, wall_s, real_time_factor, consumers {topic: counts}}}.
    sim/people (geometry_msgs/PoseArray, scenario order), sim/markers
        (visualization_msgs/MarkerArray, only while subscribed).
    sim/target_roi (sensor_msgs/RegionOfInterest): the target's box in the image (all 0 if unseen).
    hand_landmarks (std_msgs/Float32MultiArray [hands][21][2]): pixel landmarks of every visible
        hand showing a scripted gesture (real keypoint rows), one message per camera frame.
    scan (sensor_msgs/LaserScan, ``~laser_frame``): the 2D laser of the scenario's robot.laser
        (default 270 deg, 0.33 deg, 10 m, 15 Hz of simulated time; followme.ros.sim.laser).
    tf: map -> odom -> base_link (dynamic), base_link -> camera_link -> optical frame and
        base_link -> ``~laser_frame`` (static).
    /diagnostics (diagnostic_msgs/DiagnosticArray): "followme sim: lock-step" (OK / WARN).
Actions:
    move_base (move_base_msgs/MoveBaseAction): see followme.ros.sim.move_base.
Parameters: :data:`PARAMETERS` below (default, type, range, meaning); config/sim.yaml overrides.
"""
import math
import threading
import time

import diagnostic_updater
import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseArray, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from followme.core.perception.camera import PinholeCamera
from followme.package_data import share_path
from followme.ros.node_start import start_node
from followme.ros.params import Param, read_params
from followme.ros.sim import messages as msgs
from followme.ros.sim.camera import SimCamera
from followme.ros.sim.external_navigation import ExternalNavigation
from followme.ros.sim.gates import ClockGates
from followme.ros.sim.laser import SimLaser
from followme.ros.sim.lockstep import LockStepHandshake
from followme.ros.sim.move_base import MoveBaseStandIn
from followme.sim.cmd_vel_gate import SHORT, CmdVelGate
from followme.sim.conditions import DIRECTOR_EVENTS, event_condition, state_condition
from followme.sim.gestures import KeypointBank
from followme.sim.navigator import Navigator
from followme.sim.people import BODY_RADIUS
from followme.sim.planner import GridPlanner
from followme.sim.render import Renderer, d415
from followme.sim.scenario import load_scenario
from followme.sim.world import CameraMount, World

# wall s behind the requested pace after which the pace restarts from now
REBASE_LAG_S = 0.5

#: Every ``~param`` of the node: the single source of defaults (config/sim.yaml only overrides).
PARAMETERS = (
    Param("scenario", "", str, "the scenario YAML (required; test/scenarios/*.yaml)",
          allow_empty=True),
    Param("dt", 0.02, doc="s, the fixed world step", low=0.001, high=0.1),
    Param("real_time_factor", 1.0, doc="the most simulated s per wall s (> 1 needs /use_sim_time)",
          positive=True),
    Param("camera_period", 0.1, doc="s of simulated time between frames, a multiple of ~dt",
          positive=True),
    Param("ground_truth_period", 0.1,
          doc="s, sim/ground_truth, sim/people, sim/markers, a multiple of ~dt", positive=True),
    Param("width", 640, int, "px, image width", low=8, high=4096),
    Param("height", 480, int, "px, image height", low=8, high=4096),
    Param("fx", 0.0, doc="px, focal length; 0: a RealSense D415's scaled to the image size",
          low=0.0),
    Param("fy", 0.0, doc="px; 0: the D415's", low=0.0),
    Param("cx", 0.0, doc="px, principal point; 0: the D415's", low=0.0),
    Param("cy", 0.0, doc="px; 0: the D415's", low=0.0),
    Param("max_range", 10.0, doc="m; farther surfaces have colour but depth 0", positive=True),
    Param("camera_x", 0.1, doc="m, camera_link in base_link (the camera is level)"),
    Param("camera_y", 0.0, doc="m"),
    Param("camera_z", 1.2, doc="m", positive=True),
    Param("camera_yaw", 0.0, doc="rad"),
    Param("odom_noise_v", 0.0, doc="relative std of the executed v in the odom frame (0: no drift)",
          low=0.0),
    Param("odom_noise_w", 0.0, doc="relative std of the executed w", low=0.0),
    Param("seed", 0, int, "odometry noise and gesture keypoint draws"),
    Param("person_radius", BODY_RADIUS,
          doc="m, every person (the target too) is a disc obstacle of this radius", low=0.0),
    Param("xy_tolerance", 0.15, doc="m, move_base stand-in goal tolerance", positive=True),
    Param("yaw_tolerance", 0.2, doc="rad, move_base stand-in goal tolerance", positive=True),
    Param("lookahead", 0.4, doc="m, pure pursuit", positive=True),
    Param("replan_period", 0.5, doc="s", positive=True),
    Param("blocked_timeout", 2.0, doc="s without a path before a goal aborts", positive=True),
    Param("cmd_vel_timeout", 0.5, doc="s a cmd_vel lasts (with the stand-in: used only while no "
          "goal is active)", positive=True),
    Param("navigation", "standin", str, "standin: the simulator serves move_base with perfect "
          "localisation (followme.ros.sim.move_base); external: a real move_base and AMCL "
          "(launch/navigation.launch) drive the base through cmd_vel, AMCL publishes map -> odom "
          "and starts from the scenario's pose (followme.ros.sim.external_navigation)",
          choices=("standin", "external")),
    Param("initial_pose_topic", "initialpose", str, "external navigation: AMCL's start pose"),
    Param("cmd_vel_period", 0.1, doc="s, external navigation in lock-step: move_base's control "
          "period (1 / controller_frequency), a multiple of ~dt", positive=True),
    Param("cmd_vel_wait", 0.3, doc="wall s the lock-step waits for a due cmd_vel of move_base "
          "(followme.sim.cmd_vel_gate; a tenth of it in the cycle that takes a new goal)",
          positive=True),
    Param("keypoints", "", str, "keypoint CSV of the scripted gestures' landmark rows ('': the "
          "package's data/gestures/keypoint.csv)", allow_empty=True),
    Param("map_frame", "map", str, "tf frame"),
    Param("odom_frame", "odom", str, "tf frame"),
    Param("base_frame", "base_link", str, "tf frame"),
    Param("camera_frame", "camera_link", str, "tf frame"),
    Param("optical_frame", "camera_color_optical_frame", str, "tf frame of the images"),
    Param("laser_frame", "laser", str, "tf frame of scan (the scenario's robot.laser)"),
    Param("wait_for_services", [], list, "the world does not start (no /clock, no camera) until "
          "these services exist, e.g. perception's calibrate: scenario time 0 = the "
          "pipeline is up"),
    Param("camera_outages", [], list,
          "[[start, end], ...] s: no camera topics while start <= t < end"),
    Param("abort_goals_at", [], list,
          "[t, ...] s: the stand-in aborts the first goal active at or after each"),
    Param("events_topic", "sim/events", str,
          "director announcements: gesture conditions ('' = none)", allow_empty=True),
    Param("state_topic", "state", str, "follower state: gesture conditions state:<S> ('' = none)",
          allow_empty=True),
    Param("hold_until", "", str, "a start gate: at ~hold_at the clock stops until this director "
          "announcement (e.g. calibrating: the calibration's first frame is the same in every "
          "run); '' = none", allow_empty=True),
    Param("hold_at", 0.0,
          doc="s of simulated time of the start gate (the step after the frame at or after it)",
          low=0.0),
    Param("hold_again_until", [], list, "a second gate (followme.ros.sim.gates): after "
          "~hold_again_frames frames past the start gate the clock stops until one of these "
          "announcements, e.g. [calibrated, calibration_failed]; [] = none"),
    Param("hold_again_frames", 0, int, "frames after the start gate of the second gate (the "
          "calibration's samples less one)", low=0),
    Param("hold_again_wait", 10.0,
          doc="wall s the second gate waits between two frames before it lets one through",
          positive=True),
    Param("hold_timeout", 30.0, doc="wall s a gate waits before the world goes on anyway",
          positive=True),
    Param("lockstep", False, bool,
          "hold the clock after each frame until ~lockstep_consumers answered it"),
    Param("lockstep_consumers", [], list,
          "answer topics (a Header first), e.g. [target_status, gestures/processed]"),
    Param("lockstep_timeout", 5.0, doc="wall s a live consumer has to answer one frame",
          positive=True),
    Param("lockstep_restart_timeout", 60.0, doc="wall s for a consumer's first answer, or its "
          "return after it went away (0: never wait for a restart)", low=0.0),
    Param("lockstep_resend_period", 1.0, doc="wall s between re-sends of the frame to a "
          "starting / respawning consumer", positive=True),
    Param("lockstep_goal_senders", [], list, "answer topics whose Header.seq counts their node's "
          "move_base goal and cancel messages: answered once the stand-in took them in "
          "(e.g. [follower/processed])"),
)


def _steps(name, period, dt):
    steps = period / dt
    if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
        raise ValueError(f"~{name} = {period!r} must be a whole multiple of ~dt = {dt!r}")
    return int(round(steps))


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_params(p):
    """``p`` with the list parameters checked and converted; ValueError naming a bad one."""
    if not p["scenario"]:
        raise ValueError("~scenario is required: the path of a scenario YAML (see test/scenarios)")
    if not all(_number(v) for v in p["abort_goals_at"]):
        raise ValueError(f"~abort_goals_at must be a list of times (s), "
                         f"got {p['abort_goals_at']!r}")
    if not all(isinstance(v, list) and len(v) == 2 and all(_number(x) for x in v) and v[0] < v[1]
               for v in p["camera_outages"]):
        raise ValueError("~camera_outages must be a list of [start, end] times (s) with "
                         f"start < end, got {p['camera_outages']!r}")
    for name in ("wait_for_services", "lockstep_consumers"):
        if not all(isinstance(v, str) and v for v in p[name]):
            raise ValueError(f"~{name} must be a list of names, got {p[name]!r}")
    return dict(p, abort_goals_at=sorted(float(v) for v in p["abort_goals_at"]),
                camera_outages=[(float(a), float(b)) for a, b in p["camera_outages"]])


class SimNode:
    """Owns the world, the camera, tf, the ground truth, the move_base stand-in
    and the handshake."""

    def __init__(self, params):
        p = self.params = check_params(params)
        try:
            self.scenario = load_scenario(p["scenario"])
        except ValueError as exc:
            raise ValueError(f"~scenario {p['scenario']}: {exc}") from exc
        self.sim_time = bool(rospy.get_param("/use_sim_time", False))
        self.dt, self.real_time_factor = p["dt"], p["real_time_factor"]
        if not self.sim_time and (self.real_time_factor != 1.0 or p["lockstep"]):
            raise ValueError("~real_time_factor != 1 and ~lockstep need /use_sim_time true "
                             "(set it before starting any node); without it the simulator runs "
                             "at real time")
        self.camera_every = _steps("camera_period", p["camera_period"], self.dt)
        self.truth_every = _steps("ground_truth_period", p["ground_truth_period"], self.dt)
        if p["lockstep"] and self.camera_every < 2:
            raise ValueError("~lockstep needs ~camera_period >= 2 ~dt (the clock waits one step "
                             f"past a frame), got {p['camera_period']!r} and {self.dt!r}")
        width, height = p["width"], p["height"]
        default = d415(width, height)
        self.intrinsics = PinholeCamera(fx=p["fx"] or default.fx, fy=p["fy"] or default.fy,
                                        cx=p["cx"] or default.cx, cy=p["cy"] or default.cy,
                                        width=width, height=height)
        self.renderer = Renderer(self.intrinsics, max_range=p["max_range"])
        self.mount = CameraMount(p["camera_x"], p["camera_y"], p["camera_z"], p["camera_yaw"])
        self.world = World(self.scenario, (p["odom_noise_v"], p["odom_noise_w"]), p["seed"])
        planner = GridPlanner(self.world.occupied, self.world.origin, self.world.resolution,
                              self.world.robot_radius, p["person_radius"])
        self.navigator = Navigator(planner, self.world.base.v_max, self.world.base.w_max,
                                   p["xy_tolerance"], p["yaw_tolerance"], p["lookahead"],
                                   p["replan_period"], p["blocked_timeout"])
        self.bank = None
        if any(person.gestures for person in self.scenario.people):
            try:
                self.bank = KeypointBank(
                    p["keypoints"] or share_path("data", "gestures", "keypoint.csv"), p["seed"])
            except ValueError as exc:
                raise ValueError(f"~keypoints (the scenario scripts gestures): {exc}") from exc
        self.frames = {name: p[name] for name in
                       ("map_frame", "odom_frame", "base_frame", "camera_frame", "optical_frame")}
        self.lock = threading.Lock()
        self.twist_arrived = threading.Condition(self.lock)
        self.external = p["navigation"] == "external"
        self.gate = (CmdVelGate(p["cmd_vel_period"], self.dt)
                     if self.external and p["lockstep"] else None)
        self.twist, self.twist_time = (0.0, 0.0), -math.inf
        self.last_visible = set()
        self.last_state = None
        self.wall_start = time.time()       # reset when spin() starts
        self.spin_start = None
        self.handshake = None
        self.gates = ClockGates(p)
        # tf sent at the last frame's step and at the last step
        self.frame_tf, self.last_tf = [], []
        self.nudged = 0.0                         # s the clock is past the world while waiting

    # -- time ------------------------------------------------------------------------------------
    def stamp(self):
        return rospy.Time.from_sec(self.world.t if self.sim_time
                                   else self.wall_start + self.world.t)

    # -- set-up ----------------------------------------------------------------------------------
    def advertise(self):
        p, f, m = self.params, self.frames, self.mount
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10) if self.sim_time else None
        self.camera = SimCamera(self.renderer, self.intrinsics, m, self.bank, f["optical_frame"])
        self.laser = SimLaser(self.scenario.robot.laser, self.world.static, f["base_frame"],
                              p["laser_frame"])
        self.map_pub = rospy.Publisher("map", OccupancyGrid, queue_size=1, latch=True)
        self.odom_pub = rospy.Publisher("odom", Odometry, queue_size=10)
        self.truth_pub = rospy.Publisher("sim/ground_truth", String, queue_size=10)
        self.people_pub = rospy.Publisher("sim/people", PoseArray, queue_size=10)
        self.markers_pub = rospy.Publisher("sim/markers", MarkerArray, queue_size=2)
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        rospy.Subscriber("cmd_vel", Twist, self.on_twist, queue_size=1)
        if p["events_topic"]:
            rospy.Subscriber(p["events_topic"], String, self.on_event, queue_size=10)
        if p["state_topic"]:
            rospy.Subscriber(p["state_topic"], String, self.on_state, queue_size=10)
        if p["lockstep"]:
            self.handshake = LockStepHandshake(p["lockstep_consumers"], p["camera_period"], self.dt,
                                               p["lockstep_timeout"], p["lockstep_restart_timeout"],
                                               p["lockstep_resend_period"],
                                               p["lockstep_goal_senders"],
                                               lambda caller: self.move_base.received(caller))
        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID("followme simulator")
        self.updater.add("followme sim: lock-step", self.diagnose)
        stamp = self.stamp()
        self.static_tf.sendTransform([
            msgs.transform(f["base_frame"], f["camera_frame"], stamp, m.x, m.y, m.z,
                           msgs.yaw_quaternion(m.yaw)),
            msgs.transform(f["camera_frame"], f["optical_frame"], stamp, 0.0, 0.0, 0.0,
                           msgs.OPTICAL_ROTATION),
            self.laser.mount(stamp)])
        self.map_pub.publish(msgs.occupancy_grid(self.world.occupied, self.world.origin,
                                                 self.world.resolution, stamp, f["map_frame"]))
        if self.external:
            self.move_base = ExternalNavigation(f["map_frame"], lambda: self.world.t,
                                                initial_pose_topic=p["initial_pose_topic"],
                                                on_goal=self.on_goal, on_idle=self.on_idle)
        else:
            self.move_base = MoveBaseStandIn(self.navigator, f["map_frame"],
                                             abort_at=p["abort_goals_at"])

    def on_twist(self, msg):
        with self.lock:
            self.twist, self.twist_time = (msg.linear.x, msg.angular.z), self.world.t
            if self.gate is not None:
                self.gate.command(self.world.t)
                self.twist_arrived.notify_all()

    def on_goal(self):
        if self.gate is not None:
            with self.lock:
                self.gate.goal()

    def on_idle(self):
        if self.gate is not None:
            with self.lock:
                self.gate.idle()

    def wait_for_command(self):
        """External navigation in lock-step: hold the clock until move_base's due cmd_vel came
        (followme.sim.cmd_vel_gate), at most ``~cmd_vel_wait`` wall s."""
        with self.lock:
            t = self.world.t
            kind = self.gate.wait_at(t) if self.move_base.goal is not None else None
            if kind is None:
                return
            timeout = self.params["cmd_vel_wait"] * (0.1 if kind == SHORT else 1.0)
            deadline = time.monotonic() + timeout
            while not self.gate.answered(t) and not rospy.is_shutdown():
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self.twist_arrived.wait(left)
            self.gate.done(t)

    def notify(self, condition):
        self.gates.notify(condition)
        with self.lock:
            self.world.notify(condition)
            t = self.world.t
        rospy.loginfo("sim_node: t %.2f s: condition %s", t, condition)

    def on_event(self, msg):
        condition = event_condition(msg.data)
        if condition in DIRECTOR_EVENTS:
            self.notify(condition)

    def on_state(self, msg):
        if msg.data != self.last_state:
            self.last_state = msg.data
            self.notify(state_condition(msg.data))

    # -- one step --------------------------------------------------------------------------------
    def step(self, index, intake=True):
        """One world step and what it publishes (``intake`` false: move_base takes no new goal,
        see MoveBaseStandIn); returns the stamp of the camera frame it published (None: no frame
        this step)."""
        world = self.world
        people = world.people()
        obstacles = [(person.x, person.y) for person in people]
        stamp = self.stamp()
        with self.lock:
            command = self.move_base.step(world.t, world.base.pose, obstacles, stamp, intake)
            if command is None:         # no stand-in goal, or external navigation: cmd_vel
                fresh = world.t - self.twist_time <= self.params["cmd_vel_timeout"]
                command = self.twist if fresh else (0.0, 0.0)
            people = world.step(self.dt, *command)
        stamp = self.stamp()
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=stamp))
        self.last_tf = self.publish_tf(stamp)
        self.laser.step(world, people, stamp)
        frame = None
        if (index % self.camera_every == 0
                and not any(a <= world.t < b for a, b in self.params["camera_outages"])):
            if self.handshake is not None:
                self.handshake.frame(stamp)
            self.last_visible = self.camera.publish(world, people, stamp)
            self.frame_tf, frame = self.last_tf, stamp
        if index % self.truth_every == 0:
            self.publish_truth(people, self.last_visible, stamp)
        if self.gate is not None:
            self.wait_for_command()
        return frame

    def publish_tf(self, stamp):
        """map -> odom (the stand-in's perfect localisation; AMCL's with external navigation)
        -> base_link and odom at ``stamp``; returns the transforms sent."""
        f = self.frames
        ox, oy, oyaw = self.world.odometry.pose
        transforms = [msgs.transform(f["odom_frame"], f["base_frame"], stamp, ox, oy, 0.0,
                                     msgs.yaw_quaternion(oyaw))]
        if not self.external:
            mx, my, myaw = self.world.map_to_odom()
            transforms.insert(0, msgs.transform(f["map_frame"], f["odom_frame"], stamp, mx, my,
                                                0.0, msgs.yaw_quaternion(myaw)))
        self.tf.sendTransform(transforms)
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = (
            stamp, f["odom_frame"], f["base_frame"])
        odom.pose.pose.position.x, odom.pose.pose.position.y = ox, oy
        odom.pose.pose.orientation = msgs.yaw_quaternion(oyaw)
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = self.world.base.v, self.world.base.w
        self.odom_pub.publish(odom)
        return transforms

    def nudge(self, seconds):
        """The clock ``seconds`` past the world's time (less than a step; the world stays put)."""
        self.nudged = seconds
        self.clock_pub.publish(Clock(clock=self.stamp() + rospy.Duration.from_sec(seconds)))

    def resend(self, respawning):
        """The frame being waited for again, for a consumer that starts or respawns: the clock
        (a new node's time is 0 until it hears it), with ``respawning`` tf at the frame and now
        (a new process looks the camera up at the image stamp; the other listeners warn of the
        repeated stamps, so only then), and the camera topics."""
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=self.stamp()
                                         + rospy.Duration.from_sec(self.nudged)))
        if respawning:
            self.tf.sendTransform(self.frame_tf + self.last_tf)
        self.camera.republish()

    def lockstep_summary(self):
        """The ground truth's ``lockstep``: the handshake's counts, wall time and achieved speed."""
        out = self.handshake.summary() if self.handshake is not None else {"mode": "free-run"}
        if self.gate is not None:
            out["cmd_vel"] = dict(self.gate.counts)
        wall = time.monotonic() - self.spin_start if self.spin_start is not None else 0.0
        out.update(wall_s=round(wall, 2),
                   real_time_factor=round(self.world.t / wall, 3) if wall > 0 else None)
        return out

    def publish_truth(self, people, visible, stamp):
        f = self.frames["map_frame"]
        extra = {"gestures_waiting": [{"person": spec.name, "index": i, "after": after}
                                      for spec, timeline in zip(self.scenario.people,
                                                                self.world.timelines)
                                      for i, after in timeline.unresolved()],
                 "lockstep": self.lockstep_summary(), "goal_taken_at": self.move_base.taken_at}
        self.truth_pub.publish(String(data=msgs.ground_truth_json(
            self.world.t, self.world, people, self.scenario.target_index, visible,
            self.move_base.goal, extra=extra)))
        self.people_pub.publish(msgs.people_poses(people, stamp, f))
        if self.markers_pub.get_num_connections() > 0:
            self.markers_pub.publish(msgs.markers(self.world, people, self.scenario.target_index,
                                                  stamp, f))
        self.updater.update()

    def diagnose(self, stat):
        summary = self.lockstep_summary()
        if self.handshake is None:
            stat.summary(DiagnosticStatus.OK,
                         "free-running: the clock does not wait for the pipeline")
        elif self.handshake.healthy():
            stat.summary(DiagnosticStatus.OK, "lock-step: every consumer answers every frame")
        else:
            bad = [f"{name} {c['state']} (timeouts {c['timeouts']}, lost {c['lost']})"
                   for name, c in summary["consumers"].items()
                   if c["state"] != "live" or c["timeouts"] or c["lost"]]
            stat.summary(DiagnosticStatus.WARN, "lock-step: " + "; ".join(bad))
        for key in ("frames", "wait_s", "wall_s", "real_time_factor"):
            if key in summary:
                stat.add(key, str(summary[key]))
        for name, counts in summary.get("consumers", {}).items():
            stat.add(name, ", ".join(f"{k} {v}" for k, v in counts.items()))
        return stat

    # -- main loop -------------------------------------------------------------------------------
    def spin(self):
        self.wall_start = time.time() - self.world.t
        self.spin_start = pace_start = time.monotonic()
        pace_t, index, awaiting, behind_warned = self.world.t, 0, None, False
        while not rospy.is_shutdown():
            index += 1
            # the frame's goals act after its answers
            frame = self.step(index, intake=awaiting is None)
            # the clock is one step past the frame: wait for its answers
            if awaiting is not None:
                self.nudged = 0.0
                self.handshake.wait(self.resend, self.nudge)
            awaiting = frame if self.handshake is not None else None
            if frame is not None:
                self.gates.frame()
            if awaiting is None:
                self.gates.between_frames(self.world.t)
            lag = time.monotonic() - (pace_start + (self.world.t - pace_t) / self.real_time_factor)
            if lag < 0:
                time.sleep(-lag)
            elif lag > REBASE_LAG_S:        # no sprint to catch up after a slow stretch
                pace_start, pace_t = time.monotonic(), self.world.t
                if self.handshake is None and not behind_warned:
                    behind_warned = True
                    rospy.logwarn("sim_node: %.1f s behind the requested real-time factor %.2f "
                                  "(rendering too slow for this size / period); the world still "
                                  "steps by %.3f s", lag, self.real_time_factor, self.dt)


def main():
    node = start_node("sim", lambda: SimNode(read_params(PARAMETERS)))
    node.advertise()
    if node.external:
        node.move_base.publish_initial_pose(node.world.base.pose, node.stamp())
    for name in node.params["wait_for_services"]:
        rospy.loginfo("sim_node: waiting for service %s before starting the world", name)
        rospy.wait_for_service(name)
    rospy.loginfo("sim_node: scenario %r, %d people, camera %dx%d every %.3f s, dt %.3f s, %s",
                  node.scenario.name, len(node.scenario.people), node.intrinsics.width,
                  node.intrinsics.height, node.camera_every * node.dt, node.dt,
                  (f"sim time at most x{node.real_time_factor:.2f}, "
                   + (f"lock-step with {', '.join(node.handshake.topics) or 'no consumer'}"
                      if node.handshake else "free-running")) if node.sim_time else "real time")
    node.spin()
