"""sim_node: the simulated RGB-D world of a scenario file, with a move_base stand-in.

Runs :class:`followme.sim.world.World` with a fixed step ``~dt`` (the world never reads a wall
clock), renders the robot's level RGB-D camera every ``~camera_period`` of simulated time, and
serves ``move_base`` through :class:`followme.ros.sim.move_base.MoveBaseStandIn`, a test double
for move_base + AMCL (perfect localisation, the scenario map inflated by the robot radius, people
as obstacles). The scenario YAML (:mod:`followme.sim.scenario`) drives everything, its
appearance and lighting changes (:mod:`followme.sim.appearance`) included.

Time: with ``/use_sim_time`` true (set it globally, ``<param name="/use_sim_time" value="true"/>``
before any node starts, so every node follows the simulator) this node publishes ``/clock`` =
scenario time and paces steps at ``~real_time_factor`` x real time (a slow render lowers the
achieved factor, never the step). Without sim time it runs at real time (factor 1), stamps =
start wall time + scenario time.

ROS interface
-------------
Subscribed:
    cmd_vel (geometry_msgs/Twist): used while no move_base goal is active, for ``~cmd_vel_timeout``.
Published:
    /clock (rosgraph_msgs/Clock): only with /use_sim_time.
    camera/color/image_raw (sensor_msgs/Image rgb8), camera/aligned_depth_to_color/image_raw (16UC1 mm,
        0 = no depth), camera/color/camera_info, camera/instance_mask (16UC1: 0 background, k =
        person k of the scenario, 1-based): all in ``~optical_frame``, same stamp.
    map (nav_msgs/OccupancyGrid, latched), odom (nav_msgs/Odometry: the noisy wheel odometry).
    sim/ground_truth (std_msgs/String, JSON, map frame): {scenario, duration, t, robot {x, y, yaw,
        v, w}, target_id, people [{id, name, x, y, yaw, moving, gesture, visible}], collisions (count
        of contacts begun), in_contact, goal {x, y, yaw} or null}.
    sim/people (geometry_msgs/PoseArray, scenario order), sim/markers (visualization_msgs/MarkerArray).
    sim/target_roi (sensor_msgs/RegionOfInterest): the target's box in the image (all 0 if unseen).
    hand_landmarks (std_msgs/Float32MultiArray [hands][21][2]): pixel landmarks of every visible
        hand showing a scripted gesture (real keypoint rows), one message per camera frame.
    tf: map -> odom -> base_link (dynamic), base_link -> camera_link -> optical frame (static).
Actions:
    move_base (move_base_msgs/MoveBaseAction): see followme.ros.sim.move_base.
Parameters:
    ~scenario (str, required): the scenario YAML.
    ~dt (0.02 s), ~real_time_factor (1.0; > 1 needs /use_sim_time), ~camera_period (0.1 s, a multiple
        of dt), ~ground_truth_period (0.1 s), ~width / ~height (640 x 480), ~fx ~fy ~cx ~cy (RealSense
        D415 scaled to the size when absent), ~max_range (10 m), ~camera_x ~camera_y ~camera_z ~camera_yaw
        (0.1, 0, 1.2 m, 0 rad in base_link), ~odom_noise_v / ~odom_noise_w (0: relative std of the
        executed v / w), ~seed (0), ~person_radius (0.25 m), ~xy_tolerance (0.15 m), ~yaw_tolerance
        (0.2 rad), ~lookahead (0.4 m), ~replan_period (0.5 s), ~blocked_timeout (2 s),
        ~cmd_vel_timeout (0.5 s), ~keypoints (data/gestures/keypoint.csv of this package),
        ~map_frame ~odom_frame ~base_frame ~camera_frame ~optical_frame (map, odom, base_link,
        camera_link, camera_color_optical_frame).
    Scenario tests (fault injection and a deterministic start):
    ~wait_for_services (list of str, []): the world does not start (no /clock, no camera) until
        these services exist, e.g. perception's calibrate: scenario time 0 = the pipeline is up.
    ~camera_outages (list of [start, end] s, []): no camera topics (colour, depth, info, mask,
        target_roi, hand_landmarks) while start <= t < end: a camera that stops publishing.
    ~abort_goals_at (list of s, []): for each time, the move_base stand-in aborts the first goal
        active at or after it (an injected navigation failure).
"""
import math
import os
import threading
import time

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PoseArray, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest
from std_msgs.msg import Float32MultiArray, String
from visualization_msgs.msg import MarkerArray

from followme.core.perception.camera import PinholeCamera
from followme.package_data import package_root
from followme.ros.node_start import start_node
from followme.ros.params import private_param
from followme.ros.sim import messages as msgs
from followme.ros.sim.move_base import MoveBaseStandIn
from followme.sim.appearance import apply_lighting
from followme.sim.gestures import KeypointBank, place_landmarks
from followme.sim.navigator import Navigator
from followme.sim.people import BODY_RADIUS, hand_wrist
from followme.sim.planner import GridPlanner
from followme.sim.render import Renderer, d415
from followme.sim.scenario import load_scenario
from followme.sim.world import CameraMount, World

MIN_VISIBLE_PIXELS = 20      # ground truth "visible": at least this many pixels in the instance mask
PACKAGE_DIR = package_root()


def _param(name, default, low=None, high=None, positive=False):
    """A numeric ``~name`` within [low, high] (> 0 with ``positive``), as float."""
    return private_param(name, default, float, low=low, high=high, positive=positive)


def _steps(name, period, dt):
    steps = period / dt
    if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
        raise ValueError(f"~{name} = {period!r} must be a whole multiple of ~dt = {dt!r}")
    return int(round(steps))


def _times(name):
    values = rospy.get_param("~" + name, [])
    if not isinstance(values, list) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                               for v in values):
        raise ValueError(f"~{name} must be a list of times (s), got {values!r}")
    return sorted(float(v) for v in values)


def _intervals(name):
    values = rospy.get_param("~" + name, [])
    if not isinstance(values, list) or not all(
            isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v) and v[0] < v[1]
            for v in values):
        raise ValueError(f"~{name} must be a list of [start, end] times (s) with start < end, got {values!r}")
    return [(float(a), float(b)) for a, b in values]


class SimNode:
    """Owns the world, the camera, tf, the ground truth and the move_base stand-in."""

    def __init__(self):
        path = rospy.get_param("~scenario", "")
        if not path:
            raise ValueError("~scenario is required: the path of a scenario YAML (see test/scenarios)")
        try:
            self.scenario = load_scenario(path)
        except ValueError as exc:
            raise ValueError(f"~scenario {path}: {exc}") from exc
        self.sim_time = bool(rospy.get_param("/use_sim_time", False))
        self.dt = _param("dt", 0.02, 0.001, 0.1)
        self.real_time_factor = _param("real_time_factor", 1.0, positive=True)
        if not self.sim_time and self.real_time_factor != 1.0:
            raise ValueError(f"~real_time_factor = {self.real_time_factor!r} needs /use_sim_time true (set it before starting any "
                             "node); without it the simulator runs at real time")
        self.camera_every = _steps("camera_period", _param("camera_period", 0.1, positive=True), self.dt)
        self.truth_every = _steps("ground_truth_period", _param("ground_truth_period", 0.1, positive=True), self.dt)
        width, height = int(_param("width", 640, 8, 4096)), int(_param("height", 480, 8, 4096))
        default = d415(width, height)
        self.intrinsics = PinholeCamera(fx=_param("fx", default.fx, positive=True),
                                        fy=_param("fy", default.fy, positive=True),
                                        cx=_param("cx", default.cx, 0, width), cy=_param("cy", default.cy, 0, height),
                                        width=width, height=height)
        self.renderer = Renderer(self.intrinsics, max_range=_param("max_range", 10.0, positive=True))
        self.mount = CameraMount(_param("camera_x", 0.1), _param("camera_y", 0.0),
                                 _param("camera_z", 1.2, positive=True), _param("camera_yaw", 0.0))
        seed = int(_param("seed", 0))
        self.world = World(self.scenario, (_param("odom_noise_v", 0.0, 0.0), _param("odom_noise_w", 0.0, 0.0)), seed)
        planner = GridPlanner(self.world.occupied, self.world.origin, self.world.resolution,
                              self.world.robot_radius, _param("person_radius", BODY_RADIUS, 0.0))
        self.navigator = Navigator(planner, self.world.base.v_max, self.world.base.w_max,
                                   _param("xy_tolerance", 0.15, positive=True), _param("yaw_tolerance", 0.2, positive=True),
                                   _param("lookahead", 0.4, positive=True), _param("replan_period", 0.5, positive=True),
                                   _param("blocked_timeout", 2.0, positive=True))
        self.cmd_vel_timeout = _param("cmd_vel_timeout", 0.5, positive=True)
        keypoints = rospy.get_param("~keypoints", os.path.join(PACKAGE_DIR, "data", "gestures", "keypoint.csv"))
        self.bank = None
        if any(p.gestures for p in self.scenario.people):
            try:
                self.bank = KeypointBank(keypoints, seed)
            except ValueError as exc:
                raise ValueError(f"~keypoints (the scenario scripts gestures): {exc}") from exc
        self.frames = {name: str(rospy.get_param("~" + name, default)) for name, default in (
            ("map_frame", "map"), ("odom_frame", "odom"), ("base_frame", "base_link"),
            ("camera_frame", "camera_link"), ("optical_frame", "camera_color_optical_frame"))}
        self.lock = threading.Lock()
        self.twist, self.twist_time = (0.0, 0.0), -math.inf
        self.last_visible = set()
        self.wall_start = time.time()       # reset when spin() starts
        self.wait_for_services = [str(name) for name in rospy.get_param("~wait_for_services", [])]
        self.camera_outages = _intervals("camera_outages")
        self.abort_goals_at = _times("abort_goals_at")

    # -- time ------------------------------------------------------------------------------------
    def stamp(self):
        return rospy.Time.from_sec(self.world.t if self.sim_time else self.wall_start + self.world.t)

    # -- set-up ----------------------------------------------------------------------------------
    def advertise(self):
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10) if self.sim_time else None
        self.color_pub = rospy.Publisher("camera/color/image_raw", Image, queue_size=2)
        self.depth_pub = rospy.Publisher("camera/aligned_depth_to_color/image_raw", Image, queue_size=2)
        self.info_pub = rospy.Publisher("camera/color/camera_info", CameraInfo, queue_size=2)
        self.mask_pub = rospy.Publisher("camera/instance_mask", Image, queue_size=2)
        self.map_pub = rospy.Publisher("map", OccupancyGrid, queue_size=1, latch=True)
        self.odom_pub = rospy.Publisher("odom", Odometry, queue_size=10)
        self.truth_pub = rospy.Publisher("sim/ground_truth", String, queue_size=10)
        self.people_pub = rospy.Publisher("sim/people", PoseArray, queue_size=10)
        self.markers_pub = rospy.Publisher("sim/markers", MarkerArray, queue_size=2)
        self.roi_pub = rospy.Publisher("sim/target_roi", RegionOfInterest, queue_size=2)
        self.hands_pub = rospy.Publisher("hand_landmarks", Float32MultiArray, queue_size=2)
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        rospy.Subscriber("cmd_vel", Twist, self.on_twist, queue_size=1)
        f, m = self.frames, self.mount
        stamp = self.stamp()
        self.static_tf.sendTransform([
            msgs.transform(f["base_frame"], f["camera_frame"], stamp, m.x, m.y, m.z, msgs.yaw_quaternion(m.yaw)),
            msgs.transform(f["camera_frame"], f["optical_frame"], stamp, 0.0, 0.0, 0.0, msgs.OPTICAL_ROTATION)])
        self.map_pub.publish(msgs.occupancy_grid(self.world.occupied, self.world.origin, self.world.resolution,
                                                 stamp, f["map_frame"]))
        self.move_base = MoveBaseStandIn(self.navigator, f["map_frame"], abort_at=self.abort_goals_at)

    def on_twist(self, msg):
        with self.lock:
            self.twist, self.twist_time = (msg.linear.x, msg.angular.z), self.world.t

    # -- one step --------------------------------------------------------------------------------
    def step(self, index):
        world = self.world
        people = world.people()
        obstacles = [(p.x, p.y) for p in people]
        stamp = self.stamp()
        with self.lock:
            command = self.move_base.step(world.t, world.base.pose, obstacles, stamp)
            if command is None:
                fresh = world.t - self.twist_time <= self.cmd_vel_timeout
                command = self.twist if fresh else (0.0, 0.0)
            people = world.step(self.dt, *command)
        stamp = self.stamp()
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=stamp))
        self.publish_tf(stamp)
        visible = None
        if index % self.camera_every == 0 and not any(a <= world.t < b for a, b in self.camera_outages):
            visible = self.publish_camera(people, stamp)
        if index % self.truth_every == 0:
            if visible is None:
                visible = self.last_visible
            self.publish_truth(people, visible, stamp)

    def publish_tf(self, stamp):
        f = self.frames
        mx, my, myaw = self.world.map_to_odom()
        ox, oy, oyaw = self.world.odometry.pose
        self.tf.sendTransform([
            msgs.transform(f["map_frame"], f["odom_frame"], stamp, mx, my, 0.0, msgs.yaw_quaternion(myaw)),
            msgs.transform(f["odom_frame"], f["base_frame"], stamp, ox, oy, 0.0, msgs.yaw_quaternion(oyaw))])
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = stamp, f["odom_frame"], f["base_frame"]
        odom.pose.pose.position.x, odom.pose.pose.position.y = ox, oy
        odom.pose.pose.orientation = msgs.yaw_quaternion(oyaw)
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = self.world.base.v, self.world.base.w
        self.odom_pub.publish(odom)

    def publish_camera(self, people, stamp):
        """Render and publish one RGB-D frame, the target box and the gesture landmarks; visible ids."""
        frame_id = self.frames["optical_frame"]
        camera_pose = self.world.camera_pose(self.mount)
        primitives, hands = self.world.primitives(people)
        frame = self.renderer.render(camera_pose, primitives)
        rgb = apply_lighting(frame.rgb, self.world.light())
        self.color_pub.publish(msgs.image(rgb, "rgb8", stamp, frame_id))
        self.depth_pub.publish(msgs.image(msgs.depth_mm(frame.depth), "16UC1", stamp, frame_id))
        self.mask_pub.publish(msgs.image(frame.instance, "16UC1", stamp, frame_id))
        self.info_pub.publish(msgs.camera_info(self.intrinsics, stamp, frame_id))
        target_id = self.scenario.target_index + 1
        self.roi_pub.publish(msgs.roi(msgs.box_of(frame.instance == target_id)))
        self.hands_pub.publish(msgs.landmarks(self.visible_hands(people, hands, frame, camera_pose)))
        counts = np.bincount(frame.instance.ravel(), minlength=len(self.scenario.people) + 1)
        self.last_visible = {int(k) for k in np.nonzero(counts[1:] >= MIN_VISIBLE_PIXELS)[0] + 1}
        return self.last_visible

    def visible_hands(self, people, hands, frame, camera_pose):
        out = []
        k = self.intrinsics
        for pid, (spec, state, hand) in enumerate(zip(self.scenario.people, people, hands), start=1):
            if hand is None:
                continue
            seen = self.renderer.project(camera_pose, hand)
            wrist = self.renderer.project(camera_pose, hand_wrist(spec, hand))
            if seen is None or wrist is None:
                continue
            u, v = int(round(seen[0])), int(round(seen[1]))
            if not (0 <= u < k.width and 0 <= v < k.height) or frame.instance[v, u] != pid:
                continue                                  # outside the image, or hidden
            out.append(place_landmarks(self.bank.draw(state.gesture), wrist[:2], wrist[2], k.fx))
        return out

    def publish_truth(self, people, visible, stamp):
        f = self.frames["map_frame"]
        goal = self.move_base.goal
        self.truth_pub.publish(String(data=msgs.ground_truth_json(
            self.world.t, self.world, people, self.scenario.target_index, visible, goal)))
        self.people_pub.publish(msgs.people_poses(people, stamp, f))
        self.markers_pub.publish(msgs.markers(self.world, people, self.scenario.target_index, stamp, f))

    # -- main loop -------------------------------------------------------------------------------
    def spin(self):
        self.wall_start = time.time() - self.world.t
        wall_start, index, behind_warned = time.monotonic(), 0, False
        while not rospy.is_shutdown():
            index += 1
            self.step(index)
            lag = time.monotonic() - (wall_start + self.world.t / self.real_time_factor)
            if lag < 0:
                time.sleep(-lag)
            elif lag > 1.0 and not behind_warned:
                behind_warned = True
                rospy.logwarn("sim_node: %.1f s behind the requested real-time factor %.2f (rendering too "
                              "slow for this size / period); the world still steps by %.3f s",
                              lag, self.real_time_factor, self.dt)


def main():
    node = start_node("sim", SimNode)
    node.advertise()
    for name in node.wait_for_services:
        rospy.loginfo("sim_node: waiting for service %s before starting the world", name)
        rospy.wait_for_service(name)
    rospy.loginfo("sim_node: scenario %r, %d people, camera %dx%d every %.3f s, dt %.3f s, %s",
                  node.scenario.name, len(node.scenario.people), node.intrinsics.width, node.intrinsics.height,
                  node.camera_every * node.dt, node.dt,
                  f"sim time x{node.real_time_factor:.2f}" if node.sim_time else "real time")
    node.spin()
