"""The real RGB-D test bags (test/data/rgbd), read with :mod:`followme.ros.rgbd_bag`.

No roscore is needed; unit tests use :func:`load_frames` through the ``rgbd_frames`` fixture in
test/unit/conftest.py, rostests replay the same files (test/rostest/rgbd_replayer.py).
"""
import glob
import os
from typing import List

from followme.ros.rgbd_bag import RgbdFrame, read_rgbd_bag

BAG_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "rgbd")
RGB_TOPIC = "/hero/head_rgbd_sensor/rgb/image_raw"
DEPTH_TOPIC = "/hero/head_rgbd_sensor/depth_registered/image"
INFO_TOPIC = "/hero/head_rgbd_sensor/rgb/camera_info"


def bag_paths() -> List[str]:
    """The five bag files, sorted by name."""
    return sorted(glob.glob(os.path.join(BAG_DIR, "*.bag")))


def load_frame(path: str) -> RgbdFrame:
    """The one frame of a test bag."""
    # the registered depth of these recordings is stamped 0.2-0.35 s before the colour image
    (frame,) = read_rgbd_bag(path, RGB_TOPIC, DEPTH_TOPIC, INFO_TOPIC, slop=0.5)
    return frame


def load_frames() -> List[RgbdFrame]:
    """All five frames."""
    return [load_frame(p) for p in bag_paths()]
