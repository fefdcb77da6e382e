"""ROS messages of the simulator: images, camera_info, the map, tf, ground truth, landmarks.

Pure conversions from followme.sim values to std / sensor / nav / geometry / visualization
messages (no cv_bridge: the images are built directly from the numpy arrays).
"""
import json

import numpy as np
from geometry_msgs.msg import Pose, PoseArray, Quaternion, TransformStamped
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest
from std_msgs.msg import ColorRGBA, Float32MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray

from followme.ros.conversions import yaw_quaternion  # noqa: F401 (part of this module's API)

# camera_link (x forward, y left, z up) -> optical frame (z forward, x right, y down), REP-103.
OPTICAL_ROTATION = Quaternion(-0.5, 0.5, -0.5, 0.5)
_ENCODINGS = {"rgb8": (np.uint8, 3), "16UC1": (np.uint16, 1), "mono16": (np.uint16, 1)}


def transform(parent, child, stamp, x, y, z, rotation):
    """A TransformStamped parent -> child."""
    msg = TransformStamped()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp, parent, child
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = x, y, z
    msg.transform.rotation = rotation
    return msg


def image(array, encoding, stamp, frame_id):
    """A sensor_msgs/Image of ``array`` (rgb8 H x W x 3 uint8, or 16UC1 / mono16 H x W uint16)."""
    dtype, channels = _ENCODINGS[encoding]
    array = np.ascontiguousarray(array, dtype=dtype)
    msg = Image(height=array.shape[0], width=array.shape[1], encoding=encoding, is_bigendian=0,
                step=array.shape[1] * channels * array.itemsize, data=array.tobytes())
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    return msg


def depth_mm(depth_m):
    """Metres (0 = none) as 16UC1 millimetres, saturated at 65.535 m."""
    return np.clip(np.round(depth_m * 1000.0), 0, 65535).astype(np.uint16)


def camera_info(intrinsics, stamp, frame_id):
    """camera_info of a distortion-free pinhole camera (plumb_bob with D = 0)."""
    k = intrinsics
    msg = CameraInfo(height=k.height, width=k.width, distortion_model="plumb_bob", D=[0.0] * 5,
                     K=[k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
                     R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                     P=[k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0])
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    return msg


def occupancy_grid(occupied, origin, resolution, stamp, frame_id):
    """The map as an OccupancyGrid: 100 occupied, 0 free, row-major from the lower-left cell."""
    msg = OccupancyGrid()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.info.map_load_time = stamp
    msg.info.resolution = resolution
    msg.info.height, msg.info.width = occupied.shape
    msg.info.origin.position.x, msg.info.origin.position.y = float(origin[0]), float(origin[1])
    msg.info.origin.orientation.w = 1.0
    msg.data = np.where(occupied, 100, 0).astype(np.int8).ravel().tolist()
    return msg


def box_of(mask):
    """(x, y, width, height) of a boolean mask's bounding box, or None when it is empty."""
    rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    if rows.size == 0:
        return None
    return int(cols[0]), int(rows[0]), int(cols[-1] - cols[0] + 1), int(rows[-1] - rows[0] + 1)


def roi(box):
    """A RegionOfInterest of box (x, y, w, h); all zero when box is None."""
    if box is None:
        return RegionOfInterest()
    return RegionOfInterest(x_offset=box[0], y_offset=box[1], width=box[2], height=box[3])


def landmarks(hands):
    """Float32MultiArray [hands][21][2] of pixel (x, y) landmarks; an empty one for no hand."""
    msg = Float32MultiArray()
    n = len(hands)
    msg.layout.dim = [MultiArrayDimension("hands", n, n * 42),
                      MultiArrayDimension("landmarks", 21, 42),
                      MultiArrayDimension("xy", 2, 2)]
    msg.data = np.asarray(hands, np.float32).ravel().tolist() if n else []
    return msg


def people_poses(people, stamp, frame_id):
    """A PoseArray of the people (position on the floor, heading), in scenario order."""
    msg = PoseArray()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    for p in people:
        pose = Pose()
        pose.position.x, pose.position.y = p.x, p.y
        pose.orientation = yaw_quaternion(p.yaw)
        msg.poses.append(pose)
    return msg


def ground_truth_json(t, world, people, target_index, visible_ids, goal, extra=None):
    """The ground-truth JSON document (see sim_node's docstring for its keys), with
    ``extra``'s keys."""
    x, y, yaw = world.base.pose
    return json.dumps(dict(extra or {}, **{
        "scenario": world.scenario.name,
        "duration": world.scenario.duration,
        "t": round(t, 4),
        "robot": {"x": x, "y": y, "yaw": yaw, "v": world.base.v, "w": world.base.w},
        "target_id": target_index + 1,
        "people": [{"id": k, "name": spec.name, "x": p.x, "y": p.y, "yaw": p.yaw,
                    "moving": p.moving, "gesture": p.gesture, "visible": k in visible_ids}
                   for k, (spec, p) in enumerate(zip(world.scenario.people, people), start=1)],
        "collisions": world.collisions,
        "in_contact": world.in_contact,
        "goal": None if goal is None else {"x": goal[0], "y": goal[1], "yaw": goal[2]},
    }))


def markers(world, people, target_index, stamp, frame_id):
    """rviz markers: a cylinder and a name per person (the target red), the robot's footprint."""
    out = MarkerArray()
    for k, (spec, p) in enumerate(zip(world.scenario.people, people), start=1):
        target = k == target_index + 1
        body = Marker(type=Marker.CYLINDER, action=Marker.ADD, ns="sim_people", id=k)
        body.header.stamp, body.header.frame_id = stamp, frame_id
        body.pose.position.x, body.pose.position.y, body.pose.position.z = p.x, p.y, spec.height / 2
        body.pose.orientation.w = 1.0
        body.scale.x = body.scale.y = 0.5
        body.scale.z = spec.height
        body.color = ColorRGBA(1.0, 0.2, 0.2, 0.6) if target else ColorRGBA(0.3, 0.5, 1.0, 0.5)
        label = Marker(type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, ns="sim_names", id=k,
                       text=spec.name)
        label.header = body.header
        label.pose.position.x, label.pose.position.y, label.pose.position.z = (
            p.x, p.y, spec.height + 0.25)
        label.pose.orientation.w = 1.0
        label.scale.z = 0.25
        label.color = ColorRGBA(1.0, 1.0, 1.0, 1.0)
        out.markers += [body, label]
    robot = Marker(type=Marker.CYLINDER, action=Marker.ADD, ns="sim_robot", id=0)
    robot.header.stamp, robot.header.frame_id = stamp, frame_id
    robot.pose.position.x, robot.pose.position.y = world.base.pose[:2]
    robot.pose.position.z = 0.15
    robot.pose.orientation = yaw_quaternion(world.base.pose[2])
    robot.scale.x = robot.scale.y = 2 * world.robot_radius
    robot.scale.z = 0.3
    robot.color = ColorRGBA(0.2, 0.9, 0.3, 0.8)
    out.markers.append(robot)
    return out
