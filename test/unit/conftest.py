"""Shared pytest fixtures: the repository on sys.path and the real RGB-D frames."""
import os
import sys

import pytest

TEST_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REPO = os.path.dirname(TEST_DIR)
for path in (REPO, TEST_DIR):
    if path not in sys.path:
        sys.path.insert(0, path)

import rgbd_bags  # noqa: E402  (test/rgbd_bags.py)


@pytest.fixture(scope="session")
def rgbd_frames():
    """The five real RGB-D frames of test/data/rgbd as :class:`followme.ros.rgbd_bag.RgbdFrame`."""
    return rgbd_bags.load_frames()
