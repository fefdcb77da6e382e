"""laser_node: 2D laser -> leg people tracks in the map -> the camera's target fused with them.

Each ``scan`` goes through the leg detector (:class:`followme.core.laser.detector.LegDetector`,
the shipped model by default); its person candidates are moved into ``~fixed_frame`` with tf2 at
the scan's stamp (a failed lookup skips the scan and says so), candidates on the map's
obstacles are dropped (with ``~map_topic``: :class:`followme.core.laser.static_filter.MapMask`),
and the rest are tracked (:class:`followme.core.laser.tracker.LaserPeopleTracker`; with
``~local_map``, candidates on static cells of a local occupancy grid in ``~fixed_frame``,
:class:`followme.core.laser.local_map.LocalMap`, only continue tracks). The camera's
target (perception's ``target_pose`` in a frame whose ``target_status`` says ``seen``) is
associated to a laser track and fused (:class:`followme.core.laser.fusion.TargetFusion`):
``fused_target_pose`` is

* the associated track's position, stamped with the scan, after each scan while the camera has
  confirmed the target within ``~camera_timeout`` s, or while the association is unambiguous
  after that (out of the camera's view, hidden), up to ``~max_hold`` s, and not for more than
  ``~view_timeout`` s where the camera should see it (within ``~camera_fov`` and ``~camera_range``,
  followme.ros.camera_view, and, with a map, no wall or box between the robot and the track)
  without confirming it;
  all of it only while perception is alive: a ``target_status`` (target seen or not) stamped
  within ``~perception_timeout`` s of the scan, and perception's own /diagnostics (hardware id
  ``~perception_hardware_id``) not in error; a silent or failing perception (killed, its camera
  out) ends the association and the fused target stops;
* perception's own ``target_pose``, passed through unchanged, while no track is associated (the
  system then behaves as without a laser).

Stamps of ``fused_target_pose`` never go back (a camera pose older than the last scan published
is not passed through), so the follower's out-of-order rule never fires on this node's output.
Launch files remap the follower's ``target_pose`` to ``fused_target_pose`` when a laser is used.

Bad input (README "What the nodes do with bad input"): a scan that is not a scan (empty, NaN
angles, more than one turn), a zero, future, stale or out-of-order stamp, a scan whose transform
is missing, a non-finite target_pose: skipped, counted per input, named on rosout (throttled) and
/diagnostics; the node keeps running. A jump back of the clock resets the tracks and the fusion.
BLAS should run single-threaded (scripts/laser_node sets it): threaded BLAS made tracking 5x
slower on a busy CPU.

ROS interface
-------------
Subscribed:
    scan (sensor_msgs/LaserScan): the laser (remap it; launch/laser.launch).
    target_pose (geometry_msgs/PoseStamped, ~fixed_frame), target_status (followme/TargetStatus):
        perception's target and whether it was re-identified in that frame.
    ``~map_topic`` (nav_msgs/OccupancyGrid, latched; '' = no map filter).
    /diagnostics (diagnostic_msgs/DiagnosticArray): perception's (``~perception_hardware_id``).
    camera/color/camera_info (sensor_msgs/CameraInfo): the camera's field of view when
        ``~camera_fov`` is 0 (followme.launch remaps it to its info_topic).
    tf: the scan's frame and ``~base_frame`` in ``~fixed_frame`` at the scan's stamp.
Published:
    fused_target_pose (geometry_msgs/PoseStamped, ~fixed_frame): the target for the follower.
    laser_people (geometry_msgs/PoseArray, ~fixed_frame): confirmed, non-static laser people.
    laser_persons (visualization_msgs/MarkerArray): candidates, tracks and the fused target
        (followme.ros.laser.markers).
    /diagnostics (diagnostic_msgs/DiagnosticArray): "followme: laser" with scans processed and
        skipped, tracks, the association, rejected inputs.
Parameters: :data:`PARAMETERS` below; config/laser.yaml overrides.
Dynamic reconfigure (cfg/Laser.cfg): leg_threshold, birth_confidence, fusion_gate,
    ambiguity_radius, max_hold, camera_timeout, view_timeout, camera_weight, camera_fov (0: from
    camera_info), perception_timeout, applied from the next scan.
"""
import dataclasses
import math
import threading
import time
from collections import OrderedDict

import diagnostic_updater
import numpy as np
import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from dynamic_reconfigure.server import Server as ReconfigureServer
from geometry_msgs.msg import PoseArray, PoseStamped
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import MarkerArray

from followme.cfg import LaserConfig
from followme.core.laser.classifier import LegClassifier
from followme.core.laser.detector import DetectorParams, LegDetector
from followme.core.laser.fusion import FusionParams, TargetFusion, in_camera_view
from followme.core.laser.local_map import LocalMap
from followme.core.laser.scan import Scan
from followme.core.laser.static_filter import MapMask, StaticTracks
from followme.core.laser.tracker import (
    LaserPeople,
    LaserPeopleTracker,
    LaserTrackerParams,
    to_frame,
)
from followme.core.time_sanity import FUTURE_TOLERANCE_DEFAULT, StampGuard
from followme.msg import TargetStatus
from followme.package_data import share_path
from followme.ros.bad_input import InputRejections, summarise
from followme.ros.camera_view import CAMERA_PARAMETERS, CameraViewSource
from followme.ros.conversions import finite_pose, pose_stamped, quaternion_yaw
from followme.ros.laser.markers import laser_markers, laser_people
from followme.ros.node_start import clock_catch_up, configured, start_node
from followme.ros.params import Param, read_params
from followme.ros.tf_wait import wait_for_transform

WARN_PERIOD = 5.0
PAIRING = 20            # camera frames kept for pairing target_pose with target_status

PARAMETERS = (
    Param("model", "", str, "leg model (ONNX; '' = the package's data/laser/leg_detector.onnx)",
          allow_empty=True),
    Param("leg_threshold", DetectorParams.leg_threshold, doc="least leg probability of a leg",
          low=0.0, high=1.0),
    Param("max_range", DetectorParams.max_range, doc="m, farther points are ignored",
          positive=True, high=100.0),
    Param("max_pair_distance", DetectorParams.max_pair_distance,
          doc="m, farthest two legs of one person", positive=True, high=2.0),
    Param("min_range", DetectorParams.min_range,
          doc="m, clusters nearer the scanner are never legs (the robot's own parts; 0 = none)",
          low=0.0, high=5.0),
    Param("track_gate", LaserTrackerParams.gate, doc="m, scan-to-scan association gate",
          positive=True, high=5.0),
    Param("min_hits", LaserTrackerParams.min_hits, int, "scans matched before a track is confirmed",
          low=1, high=100),
    Param("birth_confidence", LaserTrackerParams.birth_confidence,
          doc="least mean leg probability of a person candidate that starts a track (weaker ones "
          "only continue one)", low=0.0, high=1.0),
    Param("max_age", LaserTrackerParams.max_age, doc="s a track lives unmatched",
          positive=True, high=30.0),
    Param("fixed_frame", "map", str, "tracking frame (and of target_pose / fused_target_pose)"),
    Param("base_frame", "base_link", str, "robot base (the camera's view for ~view_timeout)"),
    Param("tf_timeout", 0.1, doc="s past the scan stamp (or now) to wait for its transform",
          positive=True, high=2.0),
    Param("scan_max_age", 1.0, doc="s, an older scan is stale and skipped",
          positive=True, high=30.0),
    Param("stamp_tolerance", FUTURE_TOLERANCE_DEFAULT,
          doc="s a stamp may be ahead of this node's clock", low=0.0, high=10.0),
    Param("map_topic", "", str, "occupancy grid for the map filter ('' = none)", allow_empty=True),
    Param("map_clearance", 0.15, doc="m, candidates nearer an occupied cell are dropped",
          low=0.0, high=2.0),
    Param("local_map", False, bool,
          "candidates on static cells of a local occupancy grid (followme.core.laser.local_map) "
          "only continue tracks, never start one (also people who stood still before their "
          "track began)"),
    Param("static_time", 5.0,
          doc="s a track must stand still from its start to be static (not in laser_people)",
          positive=True, high=600.0),
    Param("static_distance", 0.3,
          doc="m, a static track never moved farther from its first position",
          positive=True, high=5.0),
    Param("fusion", True, bool,
          "fuse perception's target with the laser tracks (false: only track)"),
    Param("fusion_gate", FusionParams.gate, doc="m, camera target to laser track association gate",
          positive=True, high=5.0),
    Param("ambiguity_radius", FusionParams.ambiguity_radius,
          doc="m, another track this near ends a laser-only hold", positive=True, high=5.0),
    Param("max_hold", FusionParams.max_hold,
          doc="s the laser alone keeps the target without the camera", positive=True, high=600.0),
    Param("camera_timeout", FusionParams.camera_timeout,
          doc="s after a confirmation the camera counts as seeing the target",
          positive=True, high=10.0),
    Param("view_timeout", FusionParams.view_timeout,
          doc="s a held track may stand in the camera's view unconfirmed",
          positive=True, high=60.0),
    Param("camera_weight", FusionParams.camera_weight,
          doc="weight of the camera's position in the fused one (0 = the laser's)",
          low=0.0, high=1.0),
    Param("perception_timeout", FusionParams.perception_timeout,
          doc="s without a target_status (perception silent) that end the fusion",
          positive=True, high=10.0),
    Param("perception_hardware_id", "followme perception", str,
          "hardware id of perception's /diagnostics: an error there ends the fusion "
          "('' = not watched)", allow_empty=True),
) + CAMERA_PARAMETERS


def _stamp(msg):
    return msg.header.stamp.to_sec()


class LaserNode:
    """Scans -> tracks -> fusion -> topics (see the module doc)."""

    def __init__(self, params):
        p = self.params = params
        model = p["model"] or share_path("data", "laser", "leg_detector.onnx")
        classifier = configured("model", LegClassifier.load, model)
        self.detector = configured("leg_threshold", LegDetector, classifier, DetectorParams(
            leg_threshold=p["leg_threshold"], max_range=p["max_range"],
            max_pair_distance=p["max_pair_distance"], min_range=p["min_range"]))
        self.local_map = LocalMap(max_range=p["max_range"]) if p["local_map"] else None
        self.tracker = LaserPeopleTracker(gate=p["track_gate"], min_hits=p["min_hits"],
                                          max_age=p["max_age"],
                                          birth_confidence=p["birth_confidence"])
        self.fusion = TargetFusion(gate=p["fusion_gate"], ambiguity_radius=p["ambiguity_radius"],
                                   max_hold=p["max_hold"], camera_timeout=p["camera_timeout"],
                                   view_timeout=p["view_timeout"], camera_weight=p["camera_weight"],
                                   perception_timeout=p["perception_timeout"])
        self.static = StaticTracks(p["static_time"], p["static_distance"])
        self.camera = CameraViewSource(p, what="laser")
        self.frame = p["fixed_frame"]
        self.lock = threading.Lock()
        self.mask = None
        self.poses = OrderedDict()       # camera stamp -> (x, y, yaw) of target_pose
        self.seen = OrderedDict()        # camera stamp -> True where the target was re-identified
        self.last_yaw = 0.0
        self.last_published = -math.inf
        self.last_source = None
        self.counts = {"scans": 0, "skipped": 0, "fused": 0, "laser": 0, "camera": 0}
        self.tracks, self.target, self.scan_ms = [], None, float("nan")
        self.rejections = InputRejections("laser", WARN_PERIOD)
        self.scan_stamps = StampGuard(p["stamp_tolerance"], max_age=p["scan_max_age"],
                                      what="scan stamp")
        self.clock_catch_up = clock_catch_up(p["stamp_tolerance"])
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.fused_pub = rospy.Publisher("fused_target_pose", PoseStamped, queue_size=5)
        self.people_pub = rospy.Publisher("laser_people", PoseArray, queue_size=5)
        self.markers_pub = rospy.Publisher("laser_persons", MarkerArray, queue_size=2)
        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID("followme")
        self.updater.add("followme: laser", self.diagnose)
        if p["map_topic"]:
            rospy.Subscriber(p["map_topic"], OccupancyGrid, self.on_map, queue_size=1)
        if p["fusion"]:
            rospy.Subscriber("target_pose", PoseStamped, self.on_target_pose, queue_size=10)
            rospy.Subscriber("target_status", TargetStatus, self.on_status, queue_size=10)
            if p["perception_hardware_id"]:
                rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics,
                                 queue_size=10)
        self.good_config = None
        self.reconfigure = ReconfigureServer(LaserConfig, self.on_reconfigure)
        rospy.Subscriber("scan", LaserScan, self.on_scan, queue_size=1, buff_size=2 ** 20)
        rospy.loginfo("laser: model %s, %s, fusion %s", model,
                      "map filter on " + p["map_topic"] if p["map_topic"] else "no map filter",
                      "on" if p["fusion"] else "off")

    def on_reconfigure(self, config, _level):
        """dynamic_reconfigure: the leg threshold and the fusion's parameters,
        from the next scan."""
        try:
            detector = dataclasses.replace(self.detector.params, leg_threshold=config.leg_threshold)
            tracker = dataclasses.replace(self.tracker.params,
                                          birth_confidence=config.birth_confidence)
            fusion = dataclasses.replace(
                self.fusion.params, gate=config.fusion_gate,
                ambiguity_radius=config.ambiguity_radius, max_hold=config.max_hold,
                camera_timeout=config.camera_timeout, view_timeout=config.view_timeout,
                camera_weight=config.camera_weight, perception_timeout=config.perception_timeout)
            self.camera.set_fov(config.camera_fov)         # last: a refused value changes nothing
        except ValueError as exc:  # a 0 where the value must be > 0: keep the last good values
            rospy.logwarn("laser: reconfigure refused: %s", exc)
            return self.good_config
        with self.lock:
            self.detector.params, self.fusion.params, self.tracker.params = (
                detector, fusion, tracker)
            self.params = dict(self.params, leg_threshold=config.leg_threshold,
                               birth_confidence=config.birth_confidence,
                               camera_fov=config.camera_fov)
        self.good_config = config
        return config

    # -- inputs ----------------------------------------------------------------------------------
    def on_map(self, msg):
        info = msg.info
        try:
            grid = np.asarray(msg.data, dtype=np.int16).reshape(info.height, info.width)
            mask = MapMask(grid >= 50, (info.origin.position.x, info.origin.position.y),
                           info.resolution)
        except ValueError as exc:
            self.rejections.reject(self.params["map_topic"], f"unusable map: {exc}")
            return
        with self.lock:
            self.mask = mask
        rospy.loginfo("laser: map filter: %d x %d cells of %.3f m", info.width, info.height,
                      info.resolution)

    def on_target_pose(self, msg):
        try:
            finite_pose(msg.pose)
            if msg.header.frame_id != self.frame:
                raise ValueError(f"in '{msg.header.frame_id}', not in ~fixed_frame '{self.frame}'")
            if msg.header.stamp.is_zero():
                raise ValueError("no stamp (0)")
        except ValueError as exc:
            self.rejections.reject("target_pose", str(exc))
            return
        stamp = _stamp(msg)
        with self.lock:
            self.poses[stamp] = (msg.pose.position.x, msg.pose.position.y,
                                 quaternion_yaw(msg.pose.orientation))
            self._pair(stamp)
            passthrough = self.fusion.track_id is None and stamp > self.last_published
            if passthrough:
                self.last_published = stamp
                self.counts["camera"] += 1
        if passthrough:
            self.fused_pub.publish(msg)

    def on_status(self, msg):
        stamp = _stamp(msg)
        if msg.header.stamp.is_zero() or not math.isfinite(stamp):
            self.rejections.reject("target_status", "no stamp (0)")
            return
        with self.lock:
            self.fusion.perception_alive(stamp)       # a frame processed, target seen or not
            if msg.seen:
                self.seen[stamp] = True
                self._pair(stamp)

    def on_diagnostics(self, msg):
        """Perception's own statuses: the first in error (or stale) ends the fusion
        while it lasts."""
        mine = [s for s in msg.status if s.hardware_id == self.params["perception_hardware_id"]]
        if not mine:
            return
        bad = next((s for s in mine if s.level >= DiagnosticStatus.ERROR), None)
        reason = f"{bad.name}: {bad.message}" if bad is not None else None
        with self.lock:
            if reason != self.fusion.fault:
                rospy.loginfo("laser: perception %s",
                              f"in error: {reason}" if reason else "no longer in error")
            self.fusion.perception_error(reason)

    def _pair(self, stamp):
        """A camera confirmation once both target_pose and a seen target_status
        of ``stamp`` arrived."""
        if stamp in self.poses and self.seen.pop(stamp, False):
            x, y, yaw = self.poses[stamp]
            self.fusion.confirm((x, y), stamp)
            self.last_yaw = yaw
        for table in (self.poses, self.seen):
            while len(table) > PAIRING:
                table.popitem(last=False)

    def _lookup(self, child, stamp):
        wait_for_transform(self.tf_buffer, self.frame, child, stamp, self.params["tf_timeout"])
        t = self.tf_buffer.lookup_transform(self.frame, child, stamp)
        q = t.transform.rotation
        return t.transform.translation.x, t.transform.translation.y, quaternion_yaw(q)

    def on_scan(self, msg):
        started = time.perf_counter()
        try:
            scan = Scan.from_message(msg)
            if not msg.header.frame_id:
                raise ValueError("no frame_id")
            jump = self.scan_stamps.check(scan.stamp, self.clock_catch_up.now_for(scan.stamp))
            if jump is not None:
                rospy.logwarn("laser: the clock jumped back %.1f s: tracks and fusion reset", jump)
                with self.lock:
                    self.reset()
            try:
                scan_pose = self._lookup(msg.header.frame_id, msg.header.stamp)
                robot = self._lookup(self.params["base_frame"], msg.header.stamp)
            except tf2_ros.TransformException as exc:
                raise ValueError(f"no transform {self.frame} -> {msg.header.frame_id} / "
                                 f"{self.params['base_frame']} at the scan's stamp: "
                                 f"{exc}") from None
        except ValueError as exc:       # StampError included
            self.counts["skipped"] += 1
            self.rejections.reject("scan", f"scan skipped: {exc}")
            return
        self.process(scan, scan_pose, robot, msg.header.stamp)
        self.scan_ms = (time.perf_counter() - started) * 1000.0

    # -- one scan --------------------------------------------------------------------------------
    def reset(self):
        self.tracker.reset()
        if self.local_map is not None:
            self.local_map = LocalMap(self.local_map.params)
        self.fusion.reset()
        self.static.reset()
        self.poses.clear()
        self.seen.clear()
        self.last_published = -math.inf

    def process(self, scan, scan_pose, robot, ros_stamp):
        detections = self.detector.detect(scan)
        candidates = to_frame(np.array([c.position for c in detections.people]).reshape(-1, 2),
                              scan_pose)
        confidences = np.array([c.confidence for c in detections.people])
        p = self.params
        with self.lock:
            if self.mask is not None and len(candidates):
                free = ~self.mask.near_obstacle(candidates, p["map_clearance"])
                candidates, confidences = candidates[free], confidences[free]
            startable = (None if self.local_map is None
                         else ~self.local_map.static(candidates))
            tracks = self.tracker.update(candidates, scan.stamp, confidences, startable)
            if self.local_map is not None:
                self.local_map.update(scan, scan_pose, [
                    t.position for t in tracks
                    if t.confirmed and math.hypot(*t.velocity) > LaserPeople.MOVING_SPEED])
            static = self.static.update(tracks, scan.stamp)
            target = None
            if p["fusion"]:
                target = self.fusion.update(tracks, scan.stamp, self.in_view(robot))
            publish = target is not None and scan.stamp > self.last_published
            if publish:
                self.last_published = scan.stamp
                self.counts[target.source] += 1
            self.counts["scans"] += 1
            self.tracks, self.target = tracks, target
            yaw = self.last_yaw
            change = self.source_change(target, scan.stamp)
        if change:
            rospy.loginfo("laser: %s", change)
        if publish:
            track = next(t for t in tracks if t.track_id == target.track_id)
            if math.hypot(*track.velocity) > 0.2:
                yaw = math.atan2(track.velocity[1], track.velocity[0])
            self.fused_pub.publish(pose_stamped(target.position[0], target.position[1], yaw,
                                                self.frame, ros_stamp))
        self.people_pub.publish(laser_people(tracks, static, self.frame, ros_stamp))
        if self.markers_pub.get_num_connections() > 0:
            self.markers_pub.publish(laser_markers(candidates, tracks, static, target, self.frame,
                                                   ros_stamp))
        self.updater.update()

    def source_change(self, target, stamp):
        """A line for rosout when the fused target's source changed (None: no change)."""
        now = (target.source, target.track_id) if target is not None else None
        if now == self.last_source:
            return None
        self.last_source = now
        if target is None:
            return (f"t {stamp:.2f}: target not associated "
                    f"({self.fusion.released or 'no confirmation yet'})")
        if target.source == "laser":
            return (f"t {stamp:.2f}: target L{target.track_id} held by the laser alone (camera "
                    f"{target.camera_age:.1f} s ago)")
        return f"t {stamp:.2f}: target L{target.track_id} confirmed by the camera"

    def in_view(self, robot):
        """``in_view(x, y)`` of the fusion: in the camera's fov and range
        and, with a map, in sight."""
        in_fov = in_camera_view(robot, self.camera.view())
        mask = self.mask
        if mask is None:
            return in_fov
        return lambda x, y: in_fov(x, y) and mask.line_of_sight(robot[:2], (x, y))

    def diagnose(self, stat):
        with self.lock:
            counts, tracks, target = dict(self.counts), list(self.tracks), self.target
            released, mask = self.fusion.released, self.mask
        problems = []
        if counts["scans"] == 0:
            problems.append("no scan processed yet")
        summarise(stat, problems, rejections=self.rejections,
                  ok_message=f"{sum(t.confirmed for t in tracks)} laser people; target "
                  + (f"L{target.track_id} ({target.source})" if target else "not associated"))
        for key, value in counts.items():
            stat.add(key, str(value))
        stat.add("scan ms", f"{self.scan_ms:.1f}")
        stat.add("map filter", "on" if mask is not None else "off")
        stat.add("camera view", self.camera.describe())
        stat.add("last release", released or "none")
        self.rejections.report(stat)
        return stat


def main():
    start_node("laser", lambda: LaserNode(read_params(PARAMETERS)))
    rospy.spin()

