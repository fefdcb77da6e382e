"""Read the real RGB-D test bags (test/data/rgbd) into numpy arrays with the rosbag API.

No roscore is needed; unit tests use :func:`load_frames` through the ``rgbd_frames`` fixture in
test/unit/conftest.py, rostests can ``rosbag play`` the same files.
"""
import glob
import os
from dataclasses import dataclass

import numpy as np

BAG_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "rgbd")
RGB_TOPIC = "/hero/head_rgbd_sensor/rgb/image_raw"
DEPTH_TOPIC = "/hero/head_rgbd_sensor/depth_registered/image"
INFO_TOPIC = "/hero/head_rgbd_sensor/rgb/camera_info"


@dataclass
class RgbdFrame:
    """One recorded frame: RGB uint8 HxWx3, depth float32 metres HxW (NaN = invalid), intrinsics."""

    name: str
    rgb: np.ndarray
    depth: np.ndarray
    K: np.ndarray          # 3x3
    width: int
    height: int
    frame_id: str


def _image_to_array(msg):
    dtype = {"rgb8": np.uint8, "bgr8": np.uint8, "32FC1": np.float32, "16UC1": np.uint16}[msg.encoding]
    channels = 3 if msg.encoding in ("rgb8", "bgr8") else 1
    row = np.frombuffer(msg.data, dtype=np.uint8).reshape(msg.height, msg.step)
    flat = row[:, : msg.width * channels * np.dtype(dtype).itemsize].copy().view(dtype)
    array = flat.reshape(msg.height, msg.width, channels) if channels == 3 else flat.reshape(msg.height, msg.width)
    if msg.encoding == "bgr8":
        array = array[..., ::-1].copy()
    return array


def bag_paths():
    """The five bag files, sorted by name."""
    return sorted(glob.glob(os.path.join(BAG_DIR, "*.bag")))


def load_frame(path):
    """Read one bag into an :class:`RgbdFrame`."""
    import rosbag  # Debian's python3-rosbag / ros-noetic-rosbag, from the system site-packages

    msgs = {}
    with rosbag.Bag(path) as bag:
        for topic, msg, _ in bag.read_messages(topics=[RGB_TOPIC, DEPTH_TOPIC, INFO_TOPIC]):
            msgs[topic] = msg
    info = msgs[INFO_TOPIC]
    return RgbdFrame(
        name=os.path.splitext(os.path.basename(path))[0],
        rgb=_image_to_array(msgs[RGB_TOPIC]),
        depth=_image_to_array(msgs[DEPTH_TOPIC]).astype(np.float32),
        K=np.array(info.K, dtype=np.float64).reshape(3, 3),
        width=int(info.width),
        height=int(info.height),
        frame_id=info.header.frame_id,
    )


def load_frames():
    """All five frames."""
    return [load_frame(p) for p in bag_paths()]
