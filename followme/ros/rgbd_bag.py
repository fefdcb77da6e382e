"""Read RGB-D frames (colour, aligned depth, camera_info) from a ROS bag into numpy arrays.

No roscore is needed. Used by the tests (the real bags in test/data/rgbd), by
``scripts/benchmark_perception`` and by anyone calibrating or evaluating offline on a recording.
Each colour image is paired with the depth image nearest in time (within ``slop``) and the latest
camera_info before it.
"""
import bisect
import os
from dataclasses import dataclass
from typing import List, Optional

import numpy as np
import rosbag
from cv_bridge import CvBridge

from followme.ros import conversions


@dataclass
class RgbdFrame:
    """One frame: RGB uint8 HxWx3, depth float32 metres HxW (NaN = invalid), K 3x3, size, frame."""

    name: str
    rgb: np.ndarray
    depth: np.ndarray
    K: np.ndarray
    width: int
    height: int
    frame_id: str
    stamp: float


def _topics_of(bag, msg_type):
    return sorted(t for t, info in bag.get_type_and_topic_info().topics.items()
                  if info.msg_type == msg_type)


def _guess(topics, words, what, path, exclude=()):
    matches = [t for t in topics if any(w in t for w in words) and not any(x in t for x in exclude)]
    if len(matches) != 1:
        raise ValueError(f"{path}: cannot tell the {what} topic among {topics}: name it")
    return matches[0]


def read_rgbd_bag(path: str, color_topic: Optional[str] = None, depth_topic: Optional[str] = None,
                  info_topic: Optional[str] = None, slop: float = 0.1) -> List[RgbdFrame]:
    """All colour frames of ``path`` with their depth and intrinsics; topics guessed
    when omitted."""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"no bag at {path}")
    bridge = CvBridge()
    with rosbag.Bag(path) as bag:
        images = _topics_of(bag, "sensor_msgs/Image")
        infos = _topics_of(bag, "sensor_msgs/CameraInfo")
        color_topic = color_topic or _guess(images, ("rgb", "color", "colour"), "colour", path,
                                            exclude=("depth",))
        depth_topic = depth_topic or _guess(images, ("depth",), "depth", path)
        info_topic = info_topic or _guess(infos, ("rgb", "color", "colour"), "camera_info", path)
        colours, depths, cams = [], [], []
        for topic, msg, _ in bag.read_messages(topics=[color_topic, depth_topic, info_topic]):
            {color_topic: colours, depth_topic: depths, info_topic: cams}[topic].append(msg)
    depth_stamps = [m.header.stamp.to_sec() for m in depths]
    info_stamps = [m.header.stamp.to_sec() for m in cams]
    frames = []
    for i, colour in enumerate(colours):
        t = colour.header.stamp.to_sec()
        j = min(range(len(depths)), key=lambda k: abs(depth_stamps[k] - t), default=None)
        k = bisect.bisect_right(info_stamps, t) - 1 if cams else None
        if j is None or abs(depth_stamps[j] - t) > slop or k is None:
            continue
        info = cams[max(k, 0)]
        base = os.path.splitext(os.path.basename(path))[0]
        frames.append(RgbdFrame(
            name=base if len(colours) == 1 else f"{base}#{i}",
            rgb=conversions.colour_image(bridge, colour),
            depth=conversions.depth_image(bridge, depths[j]),
            K=np.asarray(info.K, dtype=np.float64).reshape(3, 3),
            width=int(info.width), height=int(info.height),
            frame_id=colour.header.frame_id, stamp=t))
    return frames
