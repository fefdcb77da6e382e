"""Conversions between ROS messages and the core's numpy types (images, intrinsics, poses, tf).

Every function raises ValueError with a message naming what is wrong (encoding, size, frame), so
the nodes can report bad input on rosout and diagnostics and carry on.
"""
import math

import numpy as np
from geometry_msgs.msg import PoseStamped, Quaternion
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import RegionOfInterest

from followme.core.perception.camera import PinholeCamera, depth_to_metres

COLOUR_ENCODINGS = ("rgb8", "bgr8")
DEPTH_ENCODINGS = {"16UC1": "16UC1", "mono16": "16UC1", "32FC1": "32FC1"}


def colour_image(bridge, msg):
    """sensor_msgs/Image (rgb8 or bgr8) -> HxWx3 uint8 RGB."""
    if msg.encoding not in COLOUR_ENCODINGS:
        raise ValueError(f"unsupported colour encoding {msg.encoding!r} "
                         f"(need one of {', '.join(COLOUR_ENCODINGS)})")
    try:
        return bridge.imgmsg_to_cv2(msg, desired_encoding="rgb8")
    except Exception as exc:  # cv_bridge raises CvBridgeError or TypeError on malformed data
        raise ValueError(f"malformed colour image ({msg.width}x{msg.height}, {msg.encoding}, "
                         f"{len(msg.data)} bytes): {exc}") from exc


def depth_image(bridge, msg):
    """sensor_msgs/Image 16UC1 (mm) or 32FC1 (m) -> HxW float32 metres, NaN where invalid."""
    encoding = DEPTH_ENCODINGS.get(msg.encoding)
    if encoding is None:
        raise ValueError(f"unsupported depth encoding {msg.encoding!r} "
                         "(need 16UC1 in mm or 32FC1 in m)")
    try:
        raw = bridge.imgmsg_to_cv2(msg, desired_encoding="passthrough")
    except Exception as exc:
        raise ValueError(f"malformed depth image ({msg.width}x{msg.height}, {msg.encoding}, "
                         f"{len(msg.data)} bytes): {exc}") from exc
    return depth_to_metres(raw, encoding)


def camera_from_info(msg, width=None, height=None):
    """sensor_msgs/CameraInfo -> PinholeCamera, scaled to (width, height) when given.

    The intrinsics come from K and the size from the message; an image of another size than the
    calibration (a resized stream) gets the intrinsics scaled to it.
    """
    if msg.width <= 0 or msg.height <= 0 or len(msg.K) != 9 or msg.K[0] <= 0 or msg.K[4] <= 0:
        raise ValueError(f"camera_info has no valid calibration (size {msg.width}x{msg.height}, "
                         f"K {list(msg.K)})")
    camera = PinholeCamera.from_intrinsics(np.asarray(msg.K, dtype=np.float64).reshape(3, 3),
                                           int(msg.width), int(msg.height))
    if width is not None and (width, height) != (camera.width, camera.height):
        camera = camera.scaled(int(width), int(height))
    return camera


def roi_from_box(box, width, height):
    """(x0, y0, x1, y1) float pixels -> sensor_msgs/RegionOfInterest clipped to the image."""
    x0 = int(max(0, math.floor(box[0])))
    y0 = int(max(0, math.floor(box[1])))
    x1 = int(min(width, math.ceil(box[2])))
    y1 = int(min(height, math.ceil(box[3])))
    return RegionOfInterest(x_offset=x0, y_offset=y0, width=max(0, x1 - x0), height=max(0, y1 - y0),
                            do_rectify=False)


def finite_pose(pose):
    """``(x, y, z)`` of a geometry_msgs/Pose whose seven numbers are all finite; ValueError
    naming the others."""
    numbers = {"position.x": pose.position.x, "position.y": pose.position.y,
               "position.z": pose.position.z,
               "orientation.x": pose.orientation.x, "orientation.y": pose.orientation.y,
               "orientation.z": pose.orientation.z, "orientation.w": pose.orientation.w}
    bad = [f"{name} = {value!r}" for name, value in numbers.items() if not math.isfinite(value)]
    if bad:
        raise ValueError(f"pose has non-finite numbers: {', '.join(bad)}")
    return pose.position.x, pose.position.y, pose.position.z


def yaw_quaternion(yaw):
    """A geometry_msgs/Quaternion of a rotation by ``yaw`` about z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def quaternion_yaw(q):
    """The yaw (rotation about z) of a geometry_msgs/Quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_stamped(x, y, yaw, frame_id, stamp, z=0.0):
    """geometry_msgs/PoseStamped at (x, y, z) with heading ``yaw``."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x), float(y), float(z)
    msg.pose.orientation = yaw_quaternion(yaw)
    return msg


def transform_matrix(transform):
    """geometry_msgs/TransformStamped -> 4x4 homogeneous matrix (child -> parent)."""
    t, q = transform.transform.translation, transform.transform.rotation
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    matrix[:3, 3] = (t.x, t.y, t.z)
    return matrix


def apply_transform(matrix, points):
    """Apply a 4x4 matrix to points [N, 3] (or one point [3])."""
    points = np.asarray(points, dtype=np.float64)
    return points @ matrix[:3, :3].T + matrix[:3, 3]
