"""perception_node: finds the calibrated person in each RGB-D frame and publishes their map pose.

Per frame: segmentation -> masked centroids -> tf2 to the map frame at the image stamp -> people
tracker -> Re-ID only where the identity needs it (pipeline with TargetState.plan as selector) ->
track-level identity (~identity paper: the per-frame rule), TargetFilter update (fed only by the
target track while unambiguous) and prediction (followme.core.target.state) -> ``target_pose``.
The node does the I/O: messages, tf, publishing, services, diagnostics, reconfigure, the worker.
Frames it cannot keep up with are dropped (the latest frame wins) and counted. Bad input (an
unsupported encoding, depth of another size than colour, no camera_info, no valid depth, a failed
tf lookup) skips the frame with a throttled warning and shows on diagnostics; no target is
published from such a frame, and the filter expires on its own if they persist, so the robot never
moves on stale data.

ROS interface
-------------
Subscribed:
    camera/color/image_raw (sensor_msgs/Image, rgb8 / bgr8)
    camera/aligned_depth_to_color/image_raw (sensor_msgs/Image, 16UC1 mm or 32FC1 m, colour size)
        both time-synchronised by message_filters.ApproximateTimeSynchronizer
    camera/color/camera_info (sensor_msgs/CameraInfo): intrinsics and size (latest one used)
    camera/instance_mask (sensor_msgs/Image, 16UC1 ids): only with ~segmenter = ground_truth
Published:
    target_pose (geometry_msgs/PoseStamped, ~map_frame): the filtered target position on the
        floor plane, heading = bearing from the camera; only while the filter is valid
    target_roi (sensor_msgs/RegionOfInterest): the target's box in the colour image, when seen
    target_status (followme/TargetStatus): seen / tracking, d, lambda, gap to the runner-up,
        persons, identity state (searching / confirming / tracking / held), track id, evidence,
        Re-ID calls
    persons (visualization_msgs/MarkerArray): every person's position, track id and d, target
        in green
    ~debug_image (sensor_msgs/Image rgb8): masks, boxes, track id, d, lambda, identity
        (when subscribed)
    /diagnostics (diagnostic_msgs/DiagnosticArray): input, rates, stage times, profile, tf
Services:
    calibrate (followme/Calibrate): frames of the person nearest in front (one track; frames with
        someone close to them skipped) -> the profile, saved
    save_profile, load_profile (followme/Profile): empty path = ~profile_path; a failed load keeps
        the current profile
    reset_target (std_srvs/Trigger): forget the filtered position (the profile stays)
Parameters: :data:`PARAMETERS` below (name, default, type, limits, meaning), the single source of
    the defaults; config/perception.yaml and launch files only override. Read once at start.
Dynamic reconfigure (cfg/Perception.cfg): threshold_k, t_exp, detection_score (the segmenter's
    minimum score; starts at the backend's own value from ~segmenter_params), and the identity's
    confirm_evidence, ambiguity_radius, max_overlap, reid_period.
"""
import os
import threading

import diagnostic_updater
import numpy as np
import rospy
import tf2_ros
from cv_bridge import CvBridge
from dynamic_reconfigure.server import Server as ReconfigureServer
from geometry_msgs.msg import PoseStamped
from message_filters import ApproximateTimeSynchronizer, Subscriber
from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest
from visualization_msgs.msg import MarkerArray

from followme.cfg import PerceptionConfig
from followme.core.perception import defaults
from followme.core.perception.debug_view import debug_image
from followme.core.perception.pipeline import Frame, PerceptionPipeline
from followme.core.perception.reid import EXTRACTORS, make_extractor
from followme.core.perception.segmentation import BACKENDS, make_segmenter
from followme.core.target.filter import T_EXP_DEFAULT, goal_from_position
from followme.core.target.metric import METRICS
from followme.core.target.state import TargetState
from followme.core.time_sanity import FUTURE_TOLERANCE_DEFAULT, StampGuard
from followme.msg import TargetStatus
from followme.ros import conversions, tf_wait
from followme.ros.node_start import clock_catch_up, configured, start_node
from followme.ros.params import Param, read_params
from followme.ros.perception import identity_params
from followme.ros.perception.diagnostics import FrameStats, diagnose_input, diagnose_target
from followme.ros.perception.markers import person_markers
from followme.ros.perception.services import ProfileServices
from followme.ros.perception.target_status import target_status

NAN = float("nan")
INFO_TOPIC = "camera/color/camera_info"

#: Every ~param of perception_node: the single source of its defaults (cfg/Perception.cfg agrees
#: for the live ones: threshold_k, t_exp, detection_score).
PARAMETERS = (
    Param("segmenter", defaults.SEGMENTER, str, choices=tuple(sorted(BACKENDS)),
          doc="person segmentation: yolox (YOLOX-nano, shipped), hog_selfie (CPU fallback), "
              "yolo_onnx (your YOLOv8-seg export), ground_truth (simulator)"),
    Param("segmenter_params", {}, dict,
          doc="the segmenter's arguments, e.g. {model_path: /path/yolov8n-seg.onnx}"),
    Param("extractor", defaults.EXTRACTOR, str, choices=tuple(sorted(EXTRACTORS)),
          doc="Re-ID feature extractor: openvino (Open Model Zoo person Re-ID, shipped), "
              "mobilenetv2_imagenet (ImageNet features), onnx, resnet50_ibn"),
    Param("extractor_params", {}, dict,
          doc="the extractor's arguments, e.g. {weights: /path/osnet.onnx}"),
    Param("profile_path", "~/.ros/followme/target.npz", str,
          doc="target profile: loaded at start when present, written by calibrate"),
    Param("map_frame", "map", str, doc="fixed frame of target_pose, persons and the filter"),
    Param("tf_timeout", 0.1, positive=True, high=1.0,
          doc="s past the image stamp (or now) camera -> map waits"),
    Param("sync_queue_size", 5, int, low=1, high=100, doc="colour / depth synchroniser queue"),
    Param("sync_slop", 0.05, positive=True, high=1.0,
          doc="s allowed between colour and depth stamps"),
    Param("stamp_tolerance", FUTURE_TOLERANCE_DEFAULT, low=0.0, high=10.0,
          doc="s, a frame stamped further ahead of this node's clock is skipped (clock skew)"),
    Param("max_frame_age", 2.0, positive=True, high=60.0,
          doc="s, a frame older than this (vs this node's clock) when its turn comes is "
              "skipped: stale"),
    Param("threshold_k", 2.0, low=0.0, high=10.0, doc="lambda = mu_d + k sigma_d (paper: 2); live"),
    Param("detection_score", 0.6, low=0.0, high=0.999,
          doc="live only (dynamic_reconfigure): the segmenter's minimum score; starts at the "
              "backend's own (score_threshold in ~segmenter_params), not at this value"),
    Param("calibration_samples", 60, int, low=5, high=1000,
          doc="frames with the person alone that calibrate asks for"),
    Param("calibration_timeout", 60.0, positive=True, high=600.0,
          doc="s, the longest a calibrate call runs (a longer duration is refused)"),
    Param("calibration_plot", True, bool,
          doc="write <profile>_calibration.png next to the profile"),
    Param("calibration_max_distance", 3.5, positive=True, high=20.0,
          doc="m: people farther from the camera do not spoil 'alone in view' while calibrating"),
    Param("t_exp", T_EXP_DEFAULT, low=0.1, high=30.0,
          doc="s without re-identification before the target expires (paper); live"),
    Param("process_noise", 0.5, low=0.0, high=100.0,
          doc="Kalman white-acceleration density (m^2/s^3)"),
    Param("measurement_noise", 0.1, positive=True, high=10.0, doc="centroid std (m)"),
    Param("min_depth", 0.3, low=0.0, high=10.0, doc="m, nearer depth is ignored for centroids"),
    Param("max_depth", 8.0, positive=True, high=50.0,
          doc="m, farther depth is ignored for centroids (> min_depth)"),
    Param("erode_px", 3, int, low=0, high=50,
          doc="mask erosion before the centroid (background edges)"),
    Param("centroid_method", "median", str, choices=("median", "trimmed_mean"),
          doc="robust 3D centroid"),
    Param("adapt", False, bool, doc="online adaptation of the target model (opt-in)"),
    Param("adapt_params", {}, dict,
          doc="followme.core.target.adaptation.AdaptiveIdentifier arguments, e.g. {damping: 0.05}"),
    Param("metric", defaults.METRIC, str, choices=METRICS,
          doc="target metric: paper (d, mu_d + k sigma_d) or cosine "
              "(Re-ID embeddings, e.g. openvino)"),
    Param("metric_params", {}, dict,
          doc="the metric's arguments (cosine: {spread: 0.7, margin: 0.7})"),
) + identity_params.IDENTITY_PARAMETERS


def read_parameters():
    """:data:`PARAMETERS` from the private namespace, checked; ValueError names a bad one."""
    p = read_params(PARAMETERS)
    if p["max_depth"] <= p["min_depth"]:
        raise ValueError(f"~max_depth ({p['max_depth']!r}) must be > "
                         f"~min_depth ({p['min_depth']!r})")
    p["profile_path"] = os.path.expanduser(p["profile_path"])
    for name in ("segmenter_params", "extractor_params", "adapt_params", "metric_params"):
        p[name] = dict(p[name])   # never the table's shared default
    return p


class PerceptionNode:
    """Wires followme.core's perception pipeline and TargetState into the ROS graph."""

    def __init__(self):
        self.params = p = read_parameters()
        self.segmenter = configured("segmenter_params", make_segmenter, p["segmenter"],
                                    **p["segmenter_params"])
        self.extractor = configured("extractor_params", make_extractor, p["extractor"],
                                    **p["extractor_params"])
        self.stamps = StampGuard(p["stamp_tolerance"], max_age=p["max_frame_age"],
                                 what="frame stamp")
        self.clock_catch_up, self.status_stamp = clock_catch_up(p["stamp_tolerance"]), rospy.Time(0)
        self.ground_truth = p["segmenter"] == "ground_truth"
        # no target model in the pipeline: TargetState identifies (the paper's rule or the adapter)
        self.pipeline = PerceptionPipeline(self.segmenter, self.extractor, None, localise_all=True,
                                           min_depth=p["min_depth"], max_depth=p["max_depth"],
                                           erode_px=p["erode_px"],
                                           centroid_method=p["centroid_method"])
        self.target = TargetState(self.extractor.name, self.extractor.dim,
                                  threshold_k=p["threshold_k"], t_exp=p["t_exp"],
                                  process_noise=p["process_noise"],
                                  measurement_noise=p["measurement_noise"], dims=3,
                                  adapt=p["adapt"], adapt_params=p["adapt_params"],
                                  calibration_max_distance=p["calibration_max_distance"],
                                  identity=p["identity"], metric=p["metric"],
                                  metric_params=p["metric_params"],
                                  **identity_params.track_identity_kwargs(p))
        self.bridge = CvBridge()
        self.stats = FrameStats()
        self.frame_ready = threading.Condition()
        self.latest = None                    # the newest synchronised message tuple
        self.camera_info = None
        self.tf_ok = None
        self.last_result = None

        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(10.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)

        self.pub_pose = rospy.Publisher("target_pose", PoseStamped, queue_size=5)
        self.pub_roi = rospy.Publisher("target_roi", RegionOfInterest, queue_size=5)
        self.pub_status = rospy.Publisher("target_status", TargetStatus, queue_size=5)
        self.pub_persons = rospy.Publisher("persons", MarkerArray, queue_size=2)
        self.pub_debug = rospy.Publisher("~debug_image", Image, queue_size=1)

        self.services = ProfileServices(self.target, p)
        self.services.load_at_start()

        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID("followme perception")
        self.updater.add("input", self._diagnose_input)
        self.updater.add("target", self._diagnose_target)

        self.services.advertise()
        self._reconfigured = False
        self.reconfigure = ReconfigureServer(PerceptionConfig, self._reconfigure)

        rospy.Subscriber(INFO_TOPIC, CameraInfo, self._on_camera_info, queue_size=1)
        subscribers = [Subscriber("camera/color/image_raw", Image, queue_size=2, buff_size=2 ** 24),
                       Subscriber("camera/aligned_depth_to_color/image_raw", Image, queue_size=2,
                                  buff_size=2 ** 24)]
        if self.ground_truth:
            subscribers.append(Subscriber("camera/instance_mask", Image, queue_size=2,
                                          buff_size=2 ** 24))
        self.sync = ApproximateTimeSynchronizer(subscribers, p["sync_queue_size"], p["sync_slop"])
        self.sync.registerCallback(self._on_frame)

        self.worker = threading.Thread(target=self._work, name="perception", daemon=True)
        self.worker.start()
        # reset=True: survives a clock jump
        rospy.Timer(rospy.Duration(1.0), lambda _e: self.updater.update(), reset=True)
        rospy.loginfo("perception_node: %s + %s, %s", p["segmenter"], p["extractor"],
                      self.services.profile_message)

    # -- input ------------------------------------------------------------------------------------
    def _on_camera_info(self, msg):
        self.camera_info = msg

    def _on_frame(self, *msgs):
        with self.frame_ready:
            self.stats.received += 1
            if self.latest is not None:
                self.stats.dropped += 1      # the worker did not get to it: latest frame wins
            self.latest = msgs
            self.frame_ready.notify()

    def _work(self):
        while not rospy.is_shutdown():
            with self.frame_ready:
                while self.latest is None and not rospy.is_shutdown():
                    self.frame_ready.wait(0.5)
                msgs, self.latest = self.latest, None
            if msgs is None:
                continue
            try:
                self.process(*msgs)
            except ValueError as exc:
                self._reject(str(exc))
            except Exception as exc:  # keep the node alive, say what happened
                rospy.logerr_throttle(5.0, f"perception_node: frame failed: {exc!r}")
                self._reject(f"internal error: {exc!r}")

    def _reject(self, message):
        self.stats.reject(message)
        rospy.logwarn_throttle(5.0, f"perception_node: frame skipped: {message}")
        # never before the last status (a lagging sim clock): the follower drops those
        now = rospy.Time.now()
        late = (now < self.status_stamp
                <= now + rospy.Duration.from_sec(self.params["stamp_tolerance"]))
        self._publish_status(self.status_stamp if late else now, None, self.target.model)

    def _frame_from(self, colour_msg, depth_msg, ids_msg=None):
        if self.camera_info is None:
            raise ValueError(f"no camera_info received on {rospy.resolve_name(INFO_TOPIC)}")
        rgb = conversions.colour_image(self.bridge, colour_msg)
        depth = conversions.depth_image(self.bridge, depth_msg)
        if not np.isfinite(depth).any():
            raise ValueError("depth image has no valid pixel (all 0 / NaN)")
        size = f"colour is {rgb.shape[1]}x{rgb.shape[0]}"
        if depth.shape != rgb.shape[:2]:
            raise ValueError(f"depth is {depth.shape[1]}x{depth.shape[0]} but {size}: "
                             "use depth aligned to colour")
        camera = conversions.camera_from_info(self.camera_info, rgb.shape[1], rgb.shape[0])
        ids = None
        if ids_msg is not None:
            ids = self.bridge.imgmsg_to_cv2(ids_msg, desired_encoding="passthrough")
            if ids.shape != rgb.shape[:2]:
                raise ValueError(f"instance mask is {ids.shape[1]}x{ids.shape[0]} but {size}")
        return Frame(rgb, depth, camera, colour_msg.header.stamp.to_sec(), instance_ids=ids)

    # -- per frame --------------------------------------------------------------------------------
    def process(self, colour_msg, depth_msg, ids_msg=None):
        """Run the pipeline and the target state on one synchronised frame and publish what
        they give."""
        frame = self._frame_from(colour_msg, depth_msg, ids_msg)
        # StampError: the frame is skipped
        jump = self.stamps.check(frame.stamp, self.clock_catch_up.now_for(frame.stamp))
        if jump is not None:
            self._on_clock_jump(jump)
        stamp = colour_msg.header.stamp
        to_map = self._lookup_to_map(colour_msg.header.frame_id, stamp)
        positions = []

        # after localisation, before Re-ID: track, say who needs a feature
        def select(persons):
            positions[:] = [None if (to_map is None or person.centroid_camera is None)
                            else conversions.apply_transform(to_map, person.centroid_camera)
                            for person in persons]
            return self.target.plan(persons, positions, frame.stamp)

        result = self.pipeline.process(frame, select=select)
        update = self.target.step(result, positions, frame.stamp)
        result = self.last_result = update.result
        self.stats.mark_processed(result.stage_ms)
        target = result.target
        if target is not None and target.centroid_camera is None:
            self.stats.reject("target seen but no valid depth in its mask")
        if update.position is not None and to_map is not None:
            x, y, theta = goal_from_position(update.position, robot_xy=to_map[:2, 3])
            self.pub_pose.publish(
                conversions.pose_stamped(x, y, theta, self.params["map_frame"], stamp))
        if target is not None:
            self.pub_roi.publish(conversions.roi_from_box(target.instance.box, frame.camera.width,
                                                          frame.camera.height))
        self._publish_status(stamp, result, update.model, tracking=update.position is not None,
                             update=update)
        if self.pub_persons.get_num_connections() > 0:
            self.pub_persons.publish(person_markers(result, positions, self.params["map_frame"],
                                                    stamp, update.threshold,
                                                    track_ids=update.track_ids))
        if self.pub_debug.get_num_connections() > 0:
            image = debug_image(frame.rgb, result, update.threshold, calibrating=update.calibrating,
                                track_ids=update.track_ids,
                                identity=None if update.identity is None else update.identity.state)
            msg = self.bridge.cv2_to_imgmsg(image, encoding="rgb8")
            msg.header = colour_msg.header
            self.pub_debug.publish(msg)

    def _on_clock_jump(self, jump):
        """The ROS clock went back (sim restarted, bag looped): forget the target,
        as tf2 its buffer."""
        self.target.reset()
        self.updater.force_update()   # its next-update time lies in the future now
        rospy.logwarn("perception_node: the ROS clock jumped back by %.3f s: "
                      "target position forgotten", jump)

    def _lookup_to_map(self, camera_frame, stamp):
        """4x4 camera -> map at the image stamp, or None (throttled warning) when tf fails."""
        map_frame = self.params["map_frame"]
        try:
            tf_wait.wait_for_transform(self.tf_buffer, map_frame, camera_frame, stamp,
                                       self.params["tf_timeout"])
            # raises with the reason if the transform is not there
            transform = self.tf_buffer.lookup_transform(map_frame, camera_frame, stamp)
        except tf2_ros.TransformException as exc:   # Lookup, Connectivity, Extrapolation
            self.tf_ok = False
            self.stats.last_error = f"tf {camera_frame} -> {map_frame} failed: {exc}"
            rospy.logwarn_throttle(5.0, f"perception_node: {self.stats.last_error}; "
                                        "frame not localised")
            return None
        self.tf_ok = True
        return conversions.transform_matrix(transform)

    def _publish_status(self, stamp, result, model, tracking=False, update=None):
        self.status_stamp = stamp
        self.pub_status.publish(target_status(
            stamp, self.params["map_frame"], result, model, tracking,
            self.target.tracked is not None, update))

    # -- live parameters and diagnostics ----------------------------------------------------------
    def _reconfigure(self, config, _level):
        """threshold_k, t_exp, the segmenter's score (the first call reports the backend's own,
        from ~segmenter_params, instead of imposing the .cfg default) and the live identity
        parameters."""
        self.target.set_threshold_k(config.threshold_k)
        self.target.set_t_exp(config.t_exp)
        identity_params.apply_live_identity(self.target.tracked, config)
        current = self.segmenter.score_threshold_value
        if not self._reconfigured and current is not None:
            config.detection_score = current
        elif current is not None:
            self.segmenter.set_score_threshold(config.detection_score)
        self._reconfigured = True
        return config

    def _diagnose_input(self, stat):
        return diagnose_input(stat, self.stats, rospy.resolve_name(INFO_TOPIC),
                              self.camera_info is not None)

    def _diagnose_target(self, stat):
        return diagnose_target(stat, self.target, self.services.profile_message, self.tf_ok,
                               self.params["map_frame"])


def main():
    start_node("perception", PerceptionNode)
    rospy.spin()
