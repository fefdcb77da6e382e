"""followme.ros.tf_wait on a real tf2_ros.Buffer: a lagging, held simulated clock does not cut the wait short."""
import threading
import time

import pytest
import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped

from followme.ros import tf_wait


def transform(stamp):
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = "map", "camera"
    t.header.stamp = rospy.Time.from_sec(stamp)
    t.transform.rotation.w = 1.0
    return t


@pytest.fixture
def clock(monkeypatch):
    """The node's ROS clock, held at a value the test sets (a simulator waiting for an answer)."""
    now = {"t": 20.52}
    monkeypatch.setattr(rospy, "get_time", lambda: now["t"])
    return now


@pytest.fixture
def buffer():
    b = tf2_ros.Buffer(debug=False)
    for k in range(27):             # tf up to 20.52, one world step (0.02 s) apart
        b.set_transform(transform(20.0 + 0.02 * k), "test")
    return b


def test_the_wait_ends_when_the_transform_comes_though_the_clock_passed_now_plus_timeout(clock, buffer):
    # the clock lags the image (20.6) by 0.08 s and is then held at 20.62 = now + tf2's 0.1 s
    clock["t"] = 20.62
    later = threading.Timer(0.2, lambda: buffer.set_transform(transform(20.6), "test"))
    later.start()
    assert tf_wait.wait_for_transform(buffer, "map", "camera", rospy.Time.from_sec(20.6), 0.1, wall_cap=5.0)
    later.join()


def test_the_wait_gives_up_once_the_clock_is_timeout_past_the_stamp(clock, buffer):
    clock["t"] = 20.62
    later = threading.Timer(0.1, lambda: clock.update(t=20.75))      # the clock runs on, no transform
    later.start()
    started = time.monotonic()
    assert not tf_wait.wait_for_transform(buffer, "map", "camera", rospy.Time.from_sec(20.6), 0.1, wall_cap=5.0)
    assert time.monotonic() - started < 1.0
    later.join()


def test_a_held_clock_is_given_up_on_after_the_wall_cap(clock, buffer):
    started = time.monotonic()
    assert not tf_wait.wait_for_transform(buffer, "map", "camera", rospy.Time.from_sec(20.6), 0.1, wall_cap=0.1)
    assert time.monotonic() - started >= 0.1


def test_a_transform_already_there_returns_at_once(clock, buffer):
    assert tf_wait.wait_for_transform(buffer, "map", "camera", rospy.Time.from_sec(20.5), 0.1, wall_cap=0.0)
