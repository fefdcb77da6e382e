"""The nodes' one camera description: ``~camera_fov`` / ``~camera_range``, camera_info's view.

:data:`CAMERA_PARAMETERS` is appended to the table of every node that needs the camera's view
(follower_node: the search; laser_node: the fusion's in-view test; status_node: the rviz wedge),
so the names, meaning, defaults and limits are the same in each; launch/followme.launch (and
scenario.launch) set them once, for all three, with their ``camera_fov`` / ``camera_range`` args.

``~camera_fov`` 0 (the default) means "from camera_info": the lens's field of view from
``K[0]`` (fx) and ``width`` less :data:`followme.core.camera_view.FOV_MARGIN`; until the first
camera_info arrives (and while only bad ones come) the view's fov is
:data:`followme.core.camera_view.FALLBACK_FOV`. :class:`CameraViewSource` keeps the current
:class:`followme.core.camera_view.CameraView`.
"""

import math
import threading

import rospy
from sensor_msgs.msg import CameraInfo

from followme.core.camera_view import DEFAULT_RANGE, FALLBACK_FOV, FOV_MARGIN, CameraView
from followme.ros.params import Param

#: the camera_info topic, relative to the node's namespace (launch files remap it)
INFO_TOPIC = "camera/color/camera_info"
#: rad, the largest ~camera_fov (a pinhole camera's horizontal view is under pi)
MAX_FOV = 3.0

CAMERA_PARAMETERS = (
    Param(
        "camera_fov",
        0.0,
        doc=f"rad, the camera's horizontal field of view (0 = from camera_info: the "
        f"lens's less {FOV_MARGIN} rad; {FALLBACK_FOV:.2f} until one arrives)",
        low=0.0,
        high=MAX_FOV,
    ),
    Param(
        "camera_range",
        DEFAULT_RANGE,
        doc="m, the camera identifies people up to this far",
        positive=True,
        high=20.0,
    ),
)


def view_from_params(params):
    """The :class:`CameraView` of ``~camera_fov`` / ``~camera_range`` before any camera_info
    (``~camera_fov`` 0: :data:`FALLBACK_FOV`)."""
    return CameraView(params["camera_fov"] or FALLBACK_FOV, params["camera_range"])


class CameraViewSource:
    """The current :class:`CameraView` of a node: ``~camera_fov`` when > 0, else from the latest
    good camera_info (:data:`FALLBACK_FOV` before one). ``topic``: the camera_info topic it
    subscribes to (None: the node feeds :meth:`on_camera_info` itself). Thread-safe."""

    def __init__(self, params, topic=INFO_TOPIC, what="node"):
        self.range = params["camera_range"]
        self.what = what
        self._lock = threading.Lock()
        self._fixed = None  # the CameraView of ~camera_fov > 0
        self._from_info = None  # the CameraView of the last good camera_info
        self._fallback = CameraView(FALLBACK_FOV, self.range)
        self.set_fov(params["camera_fov"])
        self.topic = topic and rospy.resolve_name(topic)
        if topic:
            rospy.Subscriber(topic, CameraInfo, self.on_camera_info, queue_size=1)

    def set_fov(self, fov):
        """``~camera_fov`` (0: from camera_info); ValueError for a negative one, or one >= pi."""
        if fov != 0 and not fov > 0:
            raise ValueError(f"camera_fov must be >= 0, got {fov!r}")
        fixed = CameraView(fov, self.range) if fov else None  # its own checks
        with self._lock:
            self._fixed = fixed

    def on_camera_info(self, msg):
        """A camera_info: its view (one without intrinsics is skipped, with a throttled warning)."""
        try:
            view = CameraView.from_camera_info(msg.K[0], msg.width, self.range)
        except (ValueError, IndexError, TypeError) as exc:
            rospy.logwarn_throttle(10.0, f"{self.what}: camera_info on {self.topic} skipped: {exc}")
            return
        with self._lock:
            self._from_info = view

    def view(self):
        """The :class:`CameraView` to use now."""
        with self._lock:
            view = self._fixed or self._from_info
        return view if view is not None else self._fallback

    def describe(self):
        """One line for /diagnostics: the view and where its fov comes from."""
        view = self.view()
        with self._lock:
            source = (
                "~camera_fov"
                if self._fixed is not None
                else "camera_info"
                if self._from_info is not None
                else f"fallback (no camera_info on {self.topic or 'the camera topic'} yet)"
            )
        return f"{math.degrees(view.fov):.1f} deg ({source}), {view.range:g} m"
