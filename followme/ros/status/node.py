"""status_node: what rviz shows to debug following, from what the other nodes already publish.

It only aggregates: the follower's state, perception's target_status and calibration progress
(its rosout lines), the last gesture, the followme statuses of /diagnostics at WARN or worse,
camera_info and tf, into one multi-line text (``status``) and a few markers for
config/followme.rviz. An input that stops (``~input_timeout`` wall seconds, so a held simulated
clock does not hide it) or never came is named in the text ("no camera_info ...", "no tf ...");
the node never crashes on a bad message (it is skipped with a throttled warning).

ROS interface
-------------
Subscribed:
    state (std_msgs/String, latched): the follower's state
    target_status (followme/TargetStatus): perception's identity per frame
    target_pose (geometry_msgs/PoseStamped, ~map_frame): the filtered target, for its track
    gesture (std_msgs/String): the last command
    camera/color/camera_info (sensor_msgs/CameraInfo): the field of view
    /diagnostics (diagnostic_msgs/DiagnosticArray): statuses named "<namespace>/..." (its own)
    /rosout (rosgraph_msgs/Log): perception_node's calibration progress lines
        (straight from the node)
Published (every ~period and on a state change):
    status (std_msgs/String, latched): the text (FSM state, identity, calibration, gesture, missing)
    status_text (visualization_msgs/Marker, ~base_frame): the same text beside the robot (at the
        ~map_frame origin while tf ~map_frame -> ~base_frame fails, so rviz can still show it)
    footprint (visualization_msgs/Marker, ~base_frame):
        the robot's outline (~robot_radius) and heading
    target_track (visualization_msgs/MarkerArray, ~map_frame): ns "history" the target's last
        ~history_s of positions, ns "prediction" its constant-velocity extrapolation
        ~prediction_s ahead
    camera_fov (visualization_msgs/Marker, ~base_frame): the camera's horizontal field of view
        on the floor as the follower and laser nodes use it (~camera_fov; 0: camera_info's, the
        lens's less a margin), ~camera_range long, placed by tf base -> camera
        (followme.ros.camera_view)
Services: none.
Parameters: :data:`PARAMETERS` below (name, default, type, limits, meaning).
"""
import math
import threading
import time

import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, PoseStamped
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from followme.msg import TargetStatus
from followme.ros import conversions
from followme.ros.camera_view import CAMERA_PARAMETERS, CameraViewSource
from followme.ros.node_start import start_node
from followme.ros.params import Param, read_params
from followme.ros.status.text import (
    CalibrationWatch,
    TrackHistory,
    compose,
    fov_on_floor,
    problems_from_diagnostics,
)

PARAMETERS = (
    Param("map_frame", "map", str, "fixed frame of target_pose and the target track"),
    Param("base_frame", "base_link", str,
          "robot frame: the status text, footprint and field of view"),
    Param("period", 0.5, positive=True, high=10.0, doc="s between publications (wall time)"),
    Param("input_timeout", 3.0, positive=True, high=60.0,
          doc="wall s without a message before an input is reported missing"),
    Param("robot_radius", 0.3, positive=True, high=5.0, doc="m, the footprint circle"),
    Param("history_s", 20.0, positive=True, high=600.0,
          doc="s of target positions drawn as its track"),
    Param("prediction_s", 2.0, positive=True, high=30.0,
          doc="s ahead the target's prediction is drawn"),
    Param("text_height", 0.16, positive=True, high=2.0, doc="m, status text size in rviz"),
    Param("text_offset", 1.3, low=-20.0, high=20.0,
          doc="m to the robot's left (base y) of the status text's centre"),
) + CAMERA_PARAMETERS

FOOTPRINT, CYAN, WHITE = (ColorRGBA(0.9, 0.9, 1.0, 1.0), ColorRGBA(0.2, 0.8, 1.0, 1.0),
                          ColorRGBA(1.0, 1.0, 1.0, 1.0))


class StatusNode:
    """Aggregates the followme topics into the status text and the debugging markers
    (module docstring)."""

    def __init__(self):
        self.params = p = read_params(PARAMETERS)
        self.lock = threading.Lock()
        self.prefix = (rospy.get_namespace().strip("/") + "/" if rospy.get_namespace().strip("/")
                       else "")
        self.state = self.target_status = self.camera_info = self.gesture = None
        self.seen = {}                     # input name -> monotonic time of its last message
        self.diagnostics = {}              # status name -> (level, message)
        self.calibration = CalibrationWatch()
        self.history = TrackHistory(p["history_s"])
        self.camera = CameraViewSource(p, topic=None, what="status_node")   # fed by on_camera_info
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.tf_problem = ""
        self.localised = True              # tf map -> base works: the text rides on the robot
        self.started = time.monotonic()
        self.pub_status = rospy.Publisher("status", String, queue_size=1, latch=True)
        self.pub_text = rospy.Publisher("status_text", Marker, queue_size=1, latch=True)
        self.pub_footprint = rospy.Publisher("footprint", Marker, queue_size=1, latch=True)
        self.pub_track = rospy.Publisher("target_track", MarkerArray, queue_size=1)
        self.pub_fov = rospy.Publisher("camera_fov", Marker, queue_size=1, latch=True)
        self.info_topic = rospy.resolve_name("camera/color/camera_info")
        rospy.Subscriber("state", String, self._guard("state", self.on_state), queue_size=5)
        rospy.Subscriber("target_status", TargetStatus,
                         self._guard("target_status", self.on_target_status), queue_size=5)
        rospy.Subscriber("target_pose", PoseStamped,
                         self._guard("target_pose", self.on_target_pose), queue_size=20)
        rospy.Subscriber("gesture", String, self._guard("gesture", self.on_gesture), queue_size=5)
        rospy.Subscriber("camera/color/camera_info", CameraInfo,
                         self._guard("camera_info", self.on_camera_info), queue_size=1)
        rospy.Subscriber("/diagnostics", DiagnosticArray,
                         self._guard("diagnostics", self.on_diagnostics), queue_size=20)
        # /rosout, not /rosout_agg: the nodes' own lines, with or without a rosout node
        rospy.Subscriber("/rosout", Log, self._guard("rosout", self.on_log), queue_size=50)
        self.pub_footprint.publish(self.footprint_marker())
        # wall time: a held clock is visible
        self._timer = threading.Thread(target=self._loop, daemon=True)
        self._timer.start()

    def _guard(self, name, callback):
        def wrapped(msg):
            try:
                with self.lock:
                    self.seen[name] = time.monotonic()
                    callback(msg)
            except Exception as exc:  # noqa: BLE001 - a bad message must never take the node down
                rospy.logwarn_throttle(5.0, f"status_node: {name} message skipped: {exc!r}")
        return wrapped

    # -- inputs ---------------------------------------------------------------------------------
    def on_state(self, msg):
        changed = msg.data != self.state
        self.state = msg.data
        if changed:
            self._publish_text_locked()

    def on_target_status(self, msg):
        self.target_status = msg

    def on_target_pose(self, msg):
        if msg.header.frame_id.lstrip("/") != self.params["map_frame"]:
            raise ValueError(f"target_pose in {msg.header.frame_id!r}, "
                             f"not {self.params['map_frame']!r}")
        self.history.add(msg.header.stamp.to_sec(), msg.pose.position.x, msg.pose.position.y)

    def on_gesture(self, msg):
        self.gesture = (msg.data, time.monotonic())

    def on_camera_info(self, msg):
        if not (msg.K[0] > 0 and msg.width > 0):
            raise ValueError(f"camera_info without intrinsics (fx {msg.K[0]}, width {msg.width})")
        self.camera_info = msg
        self.camera.on_camera_info(msg)

    def on_diagnostics(self, msg):
        for status in msg.status:
            self.diagnostics[status.name] = (
                int(ord(status.level) if isinstance(status.level, bytes) else status.level),
                status.message)

    def on_log(self, msg):
        if msg.name.rstrip("/").endswith("perception") and self.calibration.on_log(msg.msg):
            self._publish_text_locked()

    # -- outputs --------------------------------------------------------------------------------
    def missing(self):
        """One line per input that is absent or stale, then the WARN / ERROR diagnostics."""
        now, timeout = time.monotonic(), self.params["input_timeout"]
        if now - self.started < timeout:
            return ["(starting)"]

        def stale(name):
            return now - self.seen.get(name, -1e9) > timeout
        out = []
        if stale("camera_info"):
            out.append(f"no camera: no camera_info on {self.info_topic}")
        if stale("target_status"):
            out.append(f"no target_status for {timeout:.0f} s (perception down, or no frames)")
        if self.state is None:
            out.append("no follower: no state")
        if not self.localised:
            out.append(f"no tf {self.params['map_frame']} -> {self.params['base_frame']} "
                       "(no localisation?)")
        if self.tf_problem:
            out.append(self.tf_problem)
        if stale("diagnostics"):
            out.append("no /diagnostics")
        out.extend(problems_from_diagnostics(self.diagnostics, self.prefix))
        return out

    def text(self):
        gesture = (None if self.gesture is None
                   else (self.gesture[0], time.monotonic() - self.gesture[1]))
        return compose(self.state, self.target_status, gesture, self.calibration.text,
                       self.missing())

    def _marker(self, frame, ns, kind, colour, width=0.04):
        m = Marker(type=kind, action=Marker.ADD, ns=ns, id=0)
        m.header.frame_id = frame            # stamp 0: rviz uses the latest transform
        m.frame_locked = frame == self.params["base_frame"]
        m.pose.orientation.w = 1.0
        m.scale.x = width
        m.color = colour
        return m

    def footprint_marker(self):
        r = self.params["robot_radius"]
        m = self._marker(self.params["base_frame"], "footprint", Marker.LINE_STRIP, FOOTPRINT, 0.03)
        m.points = [Point(r * math.cos(a), r * math.sin(a), 0.02)
                    for a in (2 * math.pi * k / 36 for k in range(37))]
        m.points += [Point(0.0, 0.0, 0.02), Point(r, 0.0, 0.02)]     # heading
        return m

    def _publish_text_locked(self):
        text = self.text()
        self.pub_status.publish(String(data=text))
        # without tf map -> base rviz cannot place a base-frame marker:
        # the text goes to the map origin
        frame = self.params["base_frame"] if self.localised else self.params["map_frame"]
        m = self._marker(frame, "status", Marker.TEXT_VIEW_FACING, WHITE)
        m.scale.z = self.params["text_height"]
        # beside the robot (its left), clear of the field of view and the target ahead
        m.pose.position.z = 0.6 + 0.6 * self.params["text_height"] * (text.count("\n") + 1)
        m.pose.position.y = self.params["text_offset"] if self.localised else 0.0
        m.pose.position.x = 0.0 if self.localised else 3.0     # ahead of the view's default focus
        if self.missing():
            m.color = ColorRGBA(1.0, 0.7, 0.3, 1.0)
        m.text = text
        self.pub_text.publish(m)

    def track_markers(self):
        out = MarkerArray()
        history = self._marker(self.params["map_frame"], "history", Marker.LINE_STRIP, CYAN, 0.05)
        history.points = [Point(x, y, 0.05) for x, y in self.history.positions()]
        prediction = self._marker(self.params["map_frame"], "prediction", Marker.LINE_LIST,
                                  ColorRGBA(1.0, 0.9, 0.2, 1.0), 0.06)
        segment = self.history.prediction(self.params["prediction_s"])
        if segment:                           # dashed: ten pieces
            (x0, y0), (x1, y1) = segment
            for k in range(10):
                a, b = k / 10.0, (k + 0.5) / 10.0
                prediction.points += [Point(x0 + a * (x1 - x0), y0 + a * (y1 - y0), 0.06),
                                      Point(x0 + b * (x1 - x0), y0 + b * (y1 - y0), 0.06)]
        for m in (history, prediction):
            if len(m.points) < 2:
                m.action = Marker.DELETE
                m.points = []
            out.markers.append(m)
        return out

    def fov_marker(self):
        """The wedge, or None (with self.tf_problem set) when tf or camera_info is missing."""
        info = self.camera_info
        if info is None:
            return None
        base = self.params["base_frame"]
        try:
            transform = self.tf_buffer.lookup_transform(base, info.header.frame_id, rospy.Time(0))
        except tf2_ros.TransformException as exc:
            self.tf_problem = f"no tf {base} -> {info.header.frame_id}: {str(exc)[:60]}"
            return None
        self.tf_problem = ""
        # the view the nodes use: its fov centred on the optical axis (a pinhole of that fov)
        view = self.camera.view()
        fx = info.width / (2.0 * math.tan(view.fov / 2.0))
        base_from_optical = conversions.transform_matrix(transform)
        wedge = fov_on_floor(base_from_optical, fx, info.width / 2.0, info.width, view.range)
        m = self._marker(base, "camera_fov", Marker.LINE_STRIP, ColorRGBA(0.9, 0.9, 0.3, 0.8), 0.03)
        m.points = [Point(*p) for p in wedge]
        return m

    def publish(self):
        """One round: text, track, FOV (and the footprint again for late rviz subscribers
        of no latch)."""
        localised = self.tf_buffer.can_transform(self.params["map_frame"],
                                                 self.params["base_frame"], rospy.Time(0))
        with self.lock:
            self.localised = localised
            fov = self.fov_marker()
            self._publish_text_locked()
            track = self.track_markers()
        if fov is not None:
            self.pub_fov.publish(fov)
        self.pub_track.publish(track)

    def _loop(self):
        while not rospy.is_shutdown():
            try:
                self.publish()
            except Exception as exc:  # noqa: BLE001 - keep publishing whatever one round did
                rospy.logerr_throttle(10.0, f"status_node: publishing failed: {exc!r}")
            time.sleep(self.params["period"])


def main():
    start_node("status", StatusNode)
    rospy.spin()
