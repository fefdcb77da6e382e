"""perception_node: finds the calibrated person in each RGB-D frame and publishes their map pose.

Per frame: segmentation -> Re-ID -> identification (followme.core.perception.pipeline) -> the target's
masked centroid in the camera optical frame -> tf2 to the map frame at the image stamp ->
TargetFilter (Kalman, expires after t_exp) -> ``target_pose``. Frames it cannot keep up with are
dropped (the latest frame wins) and counted. Bad input (an unsupported encoding, depth of another
size than colour, no camera_info, no valid depth, a failed tf lookup) skips the frame with a
throttled warning and shows on diagnostics; no target is published from such a frame, and the
filter expires on its own if they persist, so the robot never moves on stale data.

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
    target_status (followme/TargetStatus): seen / tracking, distance d, lambda, gap to the runner-up, persons
    persons (visualization_msgs/MarkerArray): every person's position and d, target in green
    ~debug_image (sensor_msgs/Image rgb8): masks, boxes, d per person, lambda (only when subscribed)
    /diagnostics (diagnostic_msgs/DiagnosticArray): input, rates, stage times, profile, tf
Services:
    calibrate (followme/Calibrate): collect frames with the person alone in view, build and save
        the profile
    save_profile, load_profile (followme/Profile): empty path = ~profile_path; a failed load keeps
        the current profile
    reset_target (std_srvs/Trigger): forget the filtered position (the profile stays)
Parameters (config/perception.yaml; read once at start):
    ~segmenter (str, hog_selfie | yolo_onnx | ground_truth), ~segmenter_params (dict)
    ~extractor (str, mobilenetv2_imagenet | onnx | resnet50_ibn), ~extractor_params (dict)
    ~profile_path (str, ~/.ros/followme/target.npz): loaded at start if present
    ~map_frame (str, map), ~tf_timeout (float s, 0.1)
    ~sync_queue_size (int, 5), ~sync_slop (float s, 0.05)
    ~threshold_k (float, 2.0), ~calibration_samples (int, 60), ~calibration_timeout (float s, 60)
    ~calibration_plot (bool, true): PNG of the threshold-set distances next to the profile
    ~calibration_max_distance (float m, 3.5): people localised farther than this do not count
        against "alone in view" during calibration (bystanders in the background)
    ~t_exp (float s, 3.0), ~process_noise (float, 0.5), ~measurement_noise (float m, 0.1)
    ~min_depth, ~max_depth (float m, 0.3, 8.0), ~erode_px (int, 3), ~centroid_method (median)
    ~adapt (bool, false), ~adapt_params (dict): online adaptation of the target model
        (followme.core.target.adaptation.AdaptiveIdentifier: damped mu/sigma updates from clear frames,
        distractor guard, a discriminator trained on the other people in view); opt-in
Dynamic reconfigure (cfg/Perception.cfg): threshold_k, t_exp, and detection_score (the
    segmenter's minimum score; starts at the backend's own value from ~segmenter_params).
"""
import math
import os
import threading
import time

import diagnostic_updater
import numpy as np
import rospy
import tf2_ros
from cv_bridge import CvBridge
from diagnostic_msgs.msg import DiagnosticStatus
from dynamic_reconfigure.server import Server as ReconfigureServer
from geometry_msgs.msg import PoseStamped
from message_filters import ApproximateTimeSynchronizer, Subscriber
from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest
from std_srvs.srv import Trigger, TriggerResponse
from visualization_msgs.msg import MarkerArray

from followme.cfg import PerceptionConfig
from followme.core.perception.debug_view import debug_image
from followme.core.perception.pipeline import Frame, PerceptionPipeline
from followme.core.perception.reid import EXTRACTORS, make_extractor
from followme.core.perception.segmentation import BACKENDS, make_segmenter
from followme.core.target.adaptation import AdaptiveIdentifier
from followme.core.target.filter import TargetFilter, goal_from_position
from followme.core.target.model import CalibrationCollector, CalibrationError, ProfileError, TargetModel
from followme.msg import TargetStatus
from followme.ros import conversions
from followme.ros.node_start import start_node
from followme.ros.params import private_param
from followme.ros.perception_markers import person_markers
from followme.srv import Calibrate, CalibrateResponse, Profile, ProfileResponse

NAN = float("nan")


def read_params():
    """Every ~param once, validated; ValueError names the bad one."""
    p = {
        "segmenter": private_param("segmenter", "hog_selfie", str, choices=sorted(BACKENDS)),
        "segmenter_params": private_param("segmenter_params", {}, dict),
        "extractor": private_param("extractor", "mobilenetv2_imagenet", str, choices=sorted(EXTRACTORS)),
        "extractor_params": private_param("extractor_params", {}, dict),
        "profile_path": os.path.expanduser(private_param("profile_path", "~/.ros/followme/target.npz", str)),
        "map_frame": private_param("map_frame", "map", str),
        "tf_timeout": private_param("tf_timeout", 0.1, positive=True),
        "sync_queue_size": private_param("sync_queue_size", 5, int, low=1),
        "sync_slop": private_param("sync_slop", 0.05, positive=True),
        "threshold_k": private_param("threshold_k", 2.0, low=0.0),
        "calibration_samples": private_param("calibration_samples", 60, int, low=5),
        "calibration_timeout": private_param("calibration_timeout", 60.0, positive=True),
        "calibration_plot": private_param("calibration_plot", True, bool),
        "calibration_max_distance": private_param("calibration_max_distance", 3.5, positive=True),
        "t_exp": private_param("t_exp", 3.0, positive=True),
        "process_noise": private_param("process_noise", 0.5, low=0.0),
        "measurement_noise": private_param("measurement_noise", 0.1, positive=True),
        "min_depth": private_param("min_depth", 0.3, low=0.0),
        "max_depth": private_param("max_depth", 8.0, positive=True),
        "erode_px": private_param("erode_px", 3, int, low=0),
        "centroid_method": private_param("centroid_method", "median", str, choices=("median", "trimmed_mean")),
        "adapt": private_param("adapt", False, bool),
        "adapt_params": private_param("adapt_params", {}, dict),
    }
    if p["max_depth"] <= p["min_depth"]:
        raise ValueError("~max_depth ({!r}) must be > ~min_depth ({!r})".format(p["max_depth"], p["min_depth"]))
    return p


class FrameStats:
    """Counts and rates of frames received, processed, dropped and rejected, for diagnostics."""

    def __init__(self):
        self.received = self.processed = self.dropped = self.rejected = 0
        self.stage_ms = {}
        self.last_error = ""
        self.last_error_time = 0.0
        self._stamps = []

    def mark_processed(self, stage_ms):
        self.processed += 1
        self.stage_ms = dict(stage_ms)
        now = time.monotonic()
        self._stamps = [t for t in self._stamps if now - t < 5.0] + [now]

    def reject(self, message):
        self.rejected += 1
        self.last_error = message
        self.last_error_time = time.monotonic()

    def rate(self):
        """Processed frames per second over the last 5 s."""
        if len(self._stamps) < 2:
            return 0.0
        span = self._stamps[-1] - self._stamps[0]
        return (len(self._stamps) - 1) / span if span > 0 else 0.0

    def drop_rate(self):
        return self.dropped / float(self.received) if self.received else 0.0


class PerceptionNode:
    """Wires followme.core's perception pipeline, target model and filter into the ROS graph."""

    def __init__(self):
        self.params = read_params()
        p = self.params
        segmenter_params = dict(p["segmenter_params"])
        self.segmenter = make_segmenter(p["segmenter"], **segmenter_params)
        self.extractor = make_extractor(p["extractor"], **p["extractor_params"])
        self.ground_truth = p["segmenter"] == "ground_truth"
        self.pipeline = PerceptionPipeline(self.segmenter, self.extractor, None, localise_all=True,
                                           min_depth=p["min_depth"], max_depth=p["max_depth"],
                                           erode_px=p["erode_px"], centroid_method=p["centroid_method"])
        self.filter = TargetFilter(t_exp=p["t_exp"], process_noise=p["process_noise"],
                                   measurement_noise=p["measurement_noise"], dims=3)
        self.bridge = CvBridge()
        self.stats = FrameStats()
        self.lock = threading.Lock()          # guards model, filter, calibration
        self.frame_ready = threading.Condition()
        self.latest = None                    # the newest synchronised message tuple
        self.camera_info = None
        self.calibration = None               # a CalibrationCollector while calibrating
        self.calibration_goal = 0             # frames it wants (0: until its duration ends)
        self._model = None                    # the calibrated / loaded TargetModel, or None
        self.adapter = None                   # its AdaptiveIdentifier with ~adapt
        self.profile_message = "no profile"
        self.tf_ok = None
        self.last_result = None

        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(10.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)

        self.pub_pose = rospy.Publisher("target_pose", PoseStamped, queue_size=5)
        self.pub_roi = rospy.Publisher("target_roi", RegionOfInterest, queue_size=5)
        self.pub_status = rospy.Publisher("target_status", TargetStatus, queue_size=5)
        self.pub_persons = rospy.Publisher("persons", MarkerArray, queue_size=2)
        self.pub_debug = rospy.Publisher("~debug_image", Image, queue_size=1)

        self._load_profile_at_start()

        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID("followme perception")
        self.updater.add("input", self._diagnose_input)
        self.updater.add("target", self._diagnose_target)

        rospy.Service("calibrate", Calibrate, self._handle_calibrate)
        rospy.Service("save_profile", Profile, self._handle_save)
        rospy.Service("load_profile", Profile, self._handle_load)
        rospy.Service("reset_target", Trigger, self._handle_reset)
        self._reconfigured = False
        self.reconfigure = ReconfigureServer(PerceptionConfig, self._reconfigure)

        rospy.Subscriber("camera/color/camera_info", CameraInfo, self._on_camera_info, queue_size=1)
        subscribers = [Subscriber("camera/color/image_raw", Image, queue_size=2, buff_size=2 ** 24),
                       Subscriber("camera/aligned_depth_to_color/image_raw", Image, queue_size=2,
                                  buff_size=2 ** 24)]
        if self.ground_truth:
            subscribers.append(Subscriber("camera/instance_mask", Image, queue_size=2, buff_size=2 ** 24))
        self.sync = ApproximateTimeSynchronizer(subscribers, p["sync_queue_size"], p["sync_slop"])
        self.sync.registerCallback(self._on_frame)

        self.worker = threading.Thread(target=self._work, name="perception", daemon=True)
        self.worker.start()
        rospy.Timer(rospy.Duration(1.0), lambda _e: self.updater.update())
        rospy.loginfo("perception_node: %s + %s, %s", p["segmenter"], p["extractor"], self.profile_message)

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
        self._publish_status(rospy.Time.now(), None, calibrated=self.model is not None)

    def _frame_from(self, colour_msg, depth_msg, ids_msg=None):
        if self.camera_info is None:
            raise ValueError("no camera_info received on {}".format(rospy.resolve_name("camera/color/camera_info")))
        rgb = conversions.colour_image(self.bridge, colour_msg)
        depth = conversions.depth_image(self.bridge, depth_msg)
        if not np.isfinite(depth).any():
            raise ValueError("depth image has no valid pixel (all 0 / NaN)")
        if depth.shape != rgb.shape[:2]:
            raise ValueError("depth is %dx%d but colour is %dx%d: use depth aligned to colour"
                             % (depth.shape[1], depth.shape[0], rgb.shape[1], rgb.shape[0]))
        camera = conversions.camera_from_info(self.camera_info, rgb.shape[1], rgb.shape[0])
        ids = None
        if ids_msg is not None:
            ids = self.bridge.imgmsg_to_cv2(ids_msg, desired_encoding="passthrough")
            if ids.shape != rgb.shape[:2]:
                raise ValueError("instance mask is %dx%d but colour is %dx%d"
                                 % (ids.shape[1], ids.shape[0], rgb.shape[1], rgb.shape[0]))
        return Frame(rgb, depth, camera, colour_msg.header.stamp.to_sec(), instance_ids=ids)

    # -- per frame ----------------------------------------------------------------------------------
    def process(self, colour_msg, depth_msg, ids_msg=None):
        """Run the pipeline on one synchronised frame and publish what it gives."""
        frame = self._frame_from(colour_msg, depth_msg, ids_msg)
        stamp = colour_msg.header.stamp
        camera_frame = colour_msg.header.frame_id
        with self.lock:
            calibrating = self.calibration is not None
            # while calibrating nobody is identified: every frame is a calibration sample
            self.pipeline.target_model = None if calibrating else self.model
            result = self.pipeline.process(frame)
            if calibrating and not (self.calibration_goal and self.calibration.used >= self.calibration_goal):
                near = [p.feature for p in result.persons if self._counts_for_calibration(p)]
                self.calibration.add_frame(np.stack(near) if near else np.zeros((0, 1), np.float32))
        self.stats.mark_processed(result.stage_ms)
        self.last_result = result

        to_map = self._lookup_to_map(camera_frame, stamp)
        positions = [None if (to_map is None or person.centroid_camera is None)
                     else conversions.apply_transform(to_map, person.centroid_camera)
                     for person in result.persons]
        with self.lock:
            if self.adapter is not None and result.persons and not calibrating:
                self._identify_adaptively(result, positions, frame.stamp)
        target = result.target
        with self.lock:
            if target is not None and positions[result.target_index] is not None:
                self.filter.update(positions[result.target_index], frame.stamp)
            filtered = self.filter.predict(frame.stamp)
        if target is not None and target.centroid_camera is None:
            self.stats.reject("target seen but no valid depth in its mask")
        if filtered is not None and to_map is not None:
            x, y, theta = goal_from_position(filtered, robot_xy=to_map[:2, 3])
            self.pub_pose.publish(conversions.pose_stamped(x, y, theta, self.params["map_frame"], stamp))
        if target is not None:
            self.pub_roi.publish(conversions.roi_from_box(target.instance.box, frame.camera.width,
                                                          frame.camera.height))
        self._publish_status(stamp, result, calibrated=self.model is not None, tracking=filtered is not None)
        if self.pub_persons.get_num_connections() > 0:
            self.pub_persons.publish(person_markers(result, positions, self.params["map_frame"], stamp,
                                                    self.model.threshold if self.model else None))
        if self.pub_debug.get_num_connections() > 0:
            image = debug_image(frame.rgb, result, self.model.threshold if self.model else None,
                                calibrating=calibrating)
            msg = self.bridge.cv2_to_imgmsg(image, encoding="rgb8")
            msg.header = colour_msg.header
            self.pub_debug.publish(msg)

    @property
    def model(self):
        """The TargetModel in use: the adapted one with ~adapt, else the calibrated one."""
        return self.adapter.model if self.adapter is not None else self._model

    def _set_model(self, model, calibration_features=None):
        """Use ``model`` (None: none); with ~adapt, start a new AdaptiveIdentifier from it."""
        self._model = model
        self.adapter = None
        if model is not None and self.params["adapt"]:
            self.adapter = AdaptiveIdentifier(model, calibration_features=calibration_features,
                                              **self.params["adapt_params"])
        self.filter.reset()

    def _identify_adaptively(self, result, positions, stamp):
        """Replace the paper's identification of ``result`` by the adapter's (which also learns)."""
        features = np.stack([p.feature for p in result.persons])
        ident = self.adapter.identify(features, predicted_position=self.filter.predict(stamp),
                                      positions=positions, stamp=stamp)
        result.identification = ident
        result.target_index = ident.index
        for person, distance in zip(result.persons, ident.distances):
            person.distance = float(distance)

    def _counts_for_calibration(self, person):
        """A person counts for "alone in view" unless localised beyond ~calibration_max_distance."""
        centroid = person.centroid_camera
        return centroid is None or float(np.linalg.norm(centroid)) <= self.params["calibration_max_distance"]

    def _lookup_to_map(self, camera_frame, stamp):
        """4x4 camera -> map at the image stamp, or None (throttled warning) when tf fails."""
        try:
            transform = self.tf_buffer.lookup_transform(self.params["map_frame"], camera_frame, stamp,
                                                        rospy.Duration(self.params["tf_timeout"]))
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException,
                tf2_ros.ExtrapolationException, tf2_ros.TransformException) as exc:
            self.tf_ok = False
            self.stats.last_error = "tf {} -> {} failed: {}".format(camera_frame, self.params["map_frame"], exc)
            rospy.logwarn_throttle(5.0, f"perception_node: {self.stats.last_error}; frame not localised")
            return None
        self.tf_ok = True
        return conversions.transform_matrix(transform)

    def _publish_status(self, stamp, result, calibrated, tracking=False):
        msg = TargetStatus()
        msg.header.stamp = stamp
        msg.header.frame_id = self.params["map_frame"]
        msg.calibrated = bool(calibrated)
        msg.seen = bool(result is not None and result.target_index is not None)
        msg.tracking = bool(tracking)
        msg.persons = len(result.persons) if result is not None else 0
        msg.target_index = -1 if result is None or result.target_index is None else int(result.target_index)
        ident = result.identification if result is not None else None
        msg.threshold = self.model.threshold if self.model is not None else NAN
        if ident is not None and len(ident.distances):
            ordered = np.sort(ident.distances)
            msg.distance = float(ordered[0])
            msg.gap_to_next = float(ordered[1] - ordered[0]) if len(ordered) > 1 else NAN
        else:
            msg.distance = msg.gap_to_next = NAN
        self.pub_status.publish(msg)

    # -- profile and calibration ------------------------------------------------------------------
    def _load_profile_at_start(self):
        path = self.params["profile_path"]
        if not os.path.isfile(path):
            self.profile_message = f"no profile at {path}: call the calibrate service"
            rospy.logwarn("perception_node: %s", self.profile_message)
            return
        try:
            self._load(path)
        except ProfileError as exc:
            self.profile_message = f"profile not loaded: {exc}"
            rospy.logerr("perception_node: %s", self.profile_message)

    def _load(self, path):
        model = TargetModel.load(path, expected_extractor=self.extractor.name, expected_dim=self.extractor.dim)
        model = model.with_k(self.params["threshold_k"])
        with self.lock:
            self._set_model(model)
        self.profile_message = "profile %s (lambda %.3f, %d samples)" % (
            path, model.threshold, model.n_calibration + model.n_threshold)
        rospy.loginfo("perception_node: loaded %s", self.profile_message)

    def _handle_load(self, req):
        path = os.path.expanduser(req.path) if req.path else self.params["profile_path"]
        try:
            self._load(path)
        except (ProfileError, OSError) as exc:
            rospy.logerr("perception_node: load_profile failed, current profile kept: %s", exc)
            return ProfileResponse(success=False, message=str(exc), path=path)
        return ProfileResponse(success=True, message=self.profile_message, path=path)

    def _handle_save(self, req):
        path = os.path.expanduser(req.path) if req.path else self.params["profile_path"]
        model = self.model
        if model is None:
            return ProfileResponse(success=False, message="no profile to save: calibrate first", path=path)
        try:
            os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
            model.save(path)
        except (OSError, ValueError) as exc:
            return ProfileResponse(success=False, message=f"cannot write {path}: {exc}", path=path)
        return ProfileResponse(success=True, message=f"saved to {path}", path=path)

    def _handle_reset(self, _req):
        with self.lock:
            self.filter.reset()
            if self.adapter is not None:
                self.adapter.reset()
        return TriggerResponse(success=True, message="target position forgotten; profile kept"
                               + ("; adaptation restarted from the calibration" if self.adapter else ""))

    def _handle_calibrate(self, req):
        samples = int(req.samples) or (0 if req.duration > 0 else self.params["calibration_samples"])
        duration = float(req.duration) if not req.samples and req.duration > 0 else None
        with self.lock:
            if self.calibration is not None:
                return CalibrateResponse(success=False, message="a calibration is already running")
            self.calibration = CalibrationCollector(extractor_name=self.extractor.name)
            self.calibration_goal = samples
        collector = self.calibration
        goal = "%d frames" % samples if samples else f"{duration:.1f} s"
        rospy.loginfo("perception_node: calibrating (%s): the person must be alone in view", goal)
        start = time.monotonic()
        limit = duration if duration else self.params["calibration_timeout"]
        next_report = 0.1
        while not rospy.is_shutdown() and time.monotonic() - start < limit:
            done = collector.used / float(samples) if samples else (time.monotonic() - start) / limit
            if done >= next_report:
                rospy.loginfo("perception_node: calibration %3d%%: %s", int(min(done, 1.0) * 100),
                              collector.summary())
                next_report = math.floor(done * 10 + 1) / 10.0
            if samples and collector.used >= samples:
                break
            time.sleep(0.05)
        with self.lock:
            self.calibration = None
        skipped = collector.skipped_none + collector.skipped_many
        try:
            model = collector.build(k=self.params["threshold_k"])
        except CalibrationError as exc:
            rospy.logerr("perception_node: calibration failed: %s", exc)
            return CalibrateResponse(success=False, message=str(exc), threshold=NAN,
                                     samples=collector.used, skipped=skipped)
        message = f"calibrated on {collector.summary()}; lambda {model.threshold:.3f}"
        try:
            os.makedirs(os.path.dirname(self.params["profile_path"]) or ".", exist_ok=True)
            model.save(self.params["profile_path"])
            message += "; saved to {}".format(self.params["profile_path"])
            if self.params["calibration_plot"]:
                from followme.core.target.calibration_plot import write_calibration_plot
                plot = os.path.splitext(self.params["profile_path"])[0] + "_calibration.png"
                write_calibration_plot(model, collector.features, plot, split=collector.split)
                message += f" (plot {plot})"
        except (OSError, ValueError) as exc:
            message += f"; NOT saved: {exc}"
        with self.lock:
            self._set_model(model, calibration_features=collector.features)
        self.profile_message = "calibrated profile (lambda %.3f, %d samples)" % (model.threshold, collector.used)
        rospy.loginfo("perception_node: %s", message)
        return CalibrateResponse(success=True, message=message, threshold=model.threshold,
                                 samples=collector.used, skipped=skipped)

    # -- live parameters and diagnostics ----------------------------------------------------------
    def _reconfigure(self, config, _level):
        """threshold_k, t_exp and the segmenter's detection score, applied live.

        The first call (at start) reports the segmenter's own score threshold (from
        ~segmenter_params) instead of imposing the .cfg default on it.
        """
        with self.lock:
            self.params["threshold_k"] = config.threshold_k
            if self._model is not None and self._model.k != config.threshold_k:
                self._set_model(self._model.with_k(config.threshold_k))
            self.filter.t_exp = self.params["t_exp"] = config.t_exp
            current = self.segmenter.score_threshold_value
            if not self._reconfigured and current is not None:
                config.detection_score = current
            elif current is not None:
                self.segmenter.set_score_threshold(config.detection_score)
            self._reconfigured = True
        return config

    def _diagnose_input(self, stat):
        s = self.stats
        recent_error = s.last_error and time.monotonic() - s.last_error_time < 5.0
        if self.camera_info is None:
            stat.summary(DiagnosticStatus.ERROR, "no camera_info on {}".format(rospy.resolve_name("camera/color/camera_info")))
        elif s.received == 0:
            stat.summary(DiagnosticStatus.ERROR, "no synchronised colour + depth frames")
        elif recent_error:
            stat.summary(DiagnosticStatus.WARN, s.last_error)
        else:
            stat.summary(DiagnosticStatus.OK, f"{s.rate():.1f} Hz")
        stat.add("frames received", s.received)
        stat.add("frames processed", s.processed)
        stat.add("frames rejected", s.rejected)
        stat.add("drop rate", f"{s.drop_rate():.2f}")
        stat.add("rate (Hz)", f"{s.rate():.2f}")
        stat.add("last error", s.last_error or "none")
        for stage, ms in sorted(s.stage_ms.items()):
            stat.add(f"{stage} (ms)", f"{ms:.1f}")
        return stat

    def _diagnose_target(self, stat):
        if self.model is None:
            stat.summary(DiagnosticStatus.WARN, self.profile_message)
        elif self.tf_ok is False:
            stat.summary(DiagnosticStatus.ERROR, "tf to {} failing".format(self.params["map_frame"]))
        else:
            stat.summary(DiagnosticStatus.OK, self.profile_message)
        stat.add("profile", self.profile_message)
        stat.add("tf ok", str(self.tf_ok))
        stat.add("calibrating", str(self.calibration is not None))
        stat.add("tracking", str(self.filter.last_update is not None))
        return stat


def main():
    start_node("perception", PerceptionNode)
    rospy.spin()
