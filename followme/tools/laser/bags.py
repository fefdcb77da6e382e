"""Scans and ground-truth positions read from ROS 1 bags.

Messages are deserialised by rosbag itself from the definitions stored in the bag, so any message
type reads (custom ones need no package). Ground truth: a message with ``pose.position`` (and
optionally an integer ``id``), a ``poses`` array (geometry_msgs/PoseArray: one position each), or
any array field whose items have ``pose.position`` (a custom person array), in the frame of its
``header`` (none: the scan's). Each ground-truth message is matched to the scan nearest to it in
bag time.

Transforms: :func:`read_transforms` fills a tf2 buffer with a bag's ``/tf`` and ``/tf_static``
(a moving robot's odometry), and :func:`pose_2d` looks a frame up in another at a stamp as
(x, y, yaw), the 2-d transform :mod:`followme.core.laser.tracker` takes.
"""
import bisect
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np
import rosbag
import rospy
import tf2_ros
from geometry_msgs.msg import Quaternion, TransformStamped, Vector3

from followme.core.laser.scan import Scan
from followme.ros.conversions import quaternion_yaw


@dataclass(frozen=True)
class GroundTruth:
    """The positions (n, 2) of one ground-truth message and their ids (None: no id), in ``frame``
    at ``stamp`` s (its header's; "" / 0.0: none, i.e. the scan's frame and stamp)."""

    positions: np.ndarray
    ids: Tuple[Optional[int], ...]
    frame: str = ""
    stamp: float = 0.0


@dataclass
class LabelledScans:
    """The scans of one topic of a bag, in bag order, with their bag times, and for each scan the
    ground-truth messages matched to it (empty list: none)."""

    bag: str
    topic: str
    scans: List[Scan]
    bag_times: np.ndarray
    truth: List[List[GroundTruth]]

    @property
    def gt_messages(self) -> int:
        return sum(len(t) for t in self.truth)


def _position(item):
    pose = getattr(item, "pose", item)
    pose = getattr(pose, "pose", pose)        # PoseWithCovariance / PoseStamped nest one more
    position = getattr(pose, "position", None)
    if position is None or not hasattr(position, "x"):
        return None
    return float(position.x), float(position.y)


def ground_truth_of(msg) -> GroundTruth:
    """The :class:`GroundTruth` in one message (see the module doc); ValueError when none
    is found."""
    entries = []
    if hasattr(msg, "pose") and _position(msg) is not None:
        entries.append((msg, getattr(msg, "id", None)))
    else:
        arrays = [getattr(msg, slot) for slot in getattr(msg, "__slots__", ())
                  if isinstance(getattr(msg, slot), (list, tuple))]
        for value in arrays:
            if value and _position(value[0]) is not None:
                entries.extend((item, getattr(item, "id", None)) for item in value)
        if not arrays:
            raise ValueError("ground truth message of type "
                             f"{getattr(msg, '_type', type(msg).__name__)} has no "
                             "pose.position, poses[] or array of items with pose.position")
    positions = np.array([_position(item) for item, _ in entries], dtype=np.float64).reshape(-1, 2)
    ids = tuple(None if i is None else int(i) for _, i in entries)
    header = getattr(msg, "header", None)
    frame = str(getattr(header, "frame_id", "") or "").lstrip("/")
    stamp = header.stamp.to_sec() if hasattr(header, "stamp") else 0.0
    return GroundTruth(positions, ids, frame, stamp)


def read_scans(path: str, scan_topic: str, gt_topic: Optional[str] = None) -> LabelledScans:
    """Every scan of ``scan_topic`` in the bag at ``path``, and the ``gt_topic`` messages matched to
    the scan nearest in bag time; ValueError when the bag has no such scan topic."""
    scans, times, truths = [], [], []
    topics = [scan_topic] + ([gt_topic] if gt_topic else [])
    with rosbag.Bag(path) as bag:
        found = bag.get_type_and_topic_info().topics
        for topic in topics:
            if topic not in found:
                raise ValueError(f"{path}: no topic {topic!r} (topics: {sorted(found)})")
        for topic, msg, stamp in bag.read_messages(topics=topics):
            if topic == scan_topic:
                scans.append(Scan.from_message(msg))
                times.append(stamp.to_sec())
            else:
                truths.append((stamp.to_sec(), ground_truth_of(msg)))
    bag_times = np.array(times)
    matched: List[List[GroundTruth]] = [[] for _ in scans]
    for stamp, truth in truths:
        if not scans:
            break
        k = bisect.bisect_left(times, stamp)
        candidates = [j for j in (k - 1, k) if 0 <= j < len(times)]
        nearest = min(candidates, key=lambda j: abs(times[j] - stamp))
        matched[nearest].append(truth)
    return LabelledScans(bag=path, topic=scan_topic, scans=scans, bag_times=bag_times,
                         truth=matched)


TF_TOPICS = ("/tf", "/tf_static")


def read_transforms(path: str) -> Optional[tf2_ros.Buffer]:
    """A tf2 buffer holding every transform of the bag's /tf and /tf_static (None: the bag has
    neither)."""
    with rosbag.Bag(path) as bag:
        found = bag.get_type_and_topic_info().topics
        topics = [t for t in TF_TOPICS if t in found]
        if not topics:
            return None
        start, end = bag.get_start_time(), bag.get_end_time()
        buffer = tf2_ros.Buffer(cache_time=rospy.Duration(end - start + 60.0), debug=False)
        for topic, msg, _ in bag.read_messages(topics=topics):
            for transform in msg.transforms:
                transform = _transform(transform)
                if topic == "/tf_static":
                    buffer.set_transform_static(transform, "bag")
                else:
                    buffer.set_transform(transform, "bag")
    return buffer


def _transform(stored) -> TransformStamped:
    """A bag's TransformStamped (of the bag's own message class) as geometry_msgs' (what tf2
    takes)."""
    t, r = stored.transform.translation, stored.transform.rotation
    out = TransformStamped(header=stored.header, child_frame_id=stored.child_frame_id)
    out.transform.translation = Vector3(t.x, t.y, t.z)
    out.transform.rotation = Quaternion(r.x, r.y, r.z, r.w)
    return out


def pose_2d(buffer: tf2_ros.Buffer, frame: str, child: str, stamp: float):
    """(x, y, yaw) of ``child`` in ``frame`` at ``stamp`` s (0: the latest); None when the buffer
    cannot say (no path, out of the recorded time)."""
    try:
        t = buffer.lookup_transform(frame, child, rospy.Time.from_sec(stamp)).transform
    except tf2_ros.TransformException:
        return None
    return float(t.translation.x), float(t.translation.y), quaternion_yaw(t.rotation)
