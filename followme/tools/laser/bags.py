"""Scans and ground-truth positions read from ROS 1 bags.

Messages are deserialised by rosbag itself from the definitions stored in the bag, so any message
type reads (custom ones need no package). Ground truth: a message with ``pose.position`` (and
optionally an integer ``id``), a ``poses`` array (geometry_msgs/PoseArray: one position each), or
any array field whose items have ``pose.position`` (a custom person array). Each ground-truth
message is matched to the scan nearest to it in bag time.
"""
import bisect
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np
import rosbag

from followme.core.laser.scan import Scan


@dataclass(frozen=True)
class GroundTruth:
    """The positions (n, 2) of one ground-truth message (scan frame) and their ids (None: no id)."""

    positions: np.ndarray
    ids: Tuple[Optional[int], ...]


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
    return GroundTruth(positions, ids)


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
