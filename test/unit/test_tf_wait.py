"""followme.ros.tf_wait on a real tf2_ros.Buffer: a lagging, held sim clock cuts no wait short."""
import threading
import time

import pytest
import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped

from followme.ros import tf_wait

pytestmark = pytest.mark.ros   # imports ROS packages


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


def test_the_wait_ends_when_the_transform_comes_though_the_clock_passed_now_plus_timeout(
        clock, buffer):
    # the clock lags the image (20.6) by 0.08 s and is then held at 20.62 = now + tf2's 0.1 s
    clock["t"] = 20.62
    later = threading.Timer(0.2, lambda: buffer.set_transform(transform(20.6), "test"))
    later.start()
    assert tf_wait.wait_for_transform(buffer, "map", "camera", rospy.Time.from_sec(20.6), 0.1,
                                      wall_cap=5.0)
    later.join()


def test_the_wait_gives_up_once_the_clock_is_timeout_past_the_stamp(clock, buffer, monkeypatch):
    # wall time stands still (the wall cap can never end the wait); each poll the ROS clock
    # runs on 10 ms
    polls = []

    def poll(_seconds):
        polls.append(clock["t"])
        assert len(polls) < 1000, "the wait did not end on the ROS clock"
        clock["t"] += 0.01

    monkeypatch.setattr(tf_wait.time, "monotonic", lambda: 0.0)
    monkeypatch.setattr(tf_wait.time, "sleep", poll)
    clock["t"] = 20.52   # 0.08 s behind the image, then it runs past 20.6 + 0.1; no transform
    assert not tf_wait.wait_for_transform(buffer, "map", "camera", rospy.Time.from_sec(20.6), 0.1,
                                          wall_cap=5.0)
    # stamp + timeout, not tf2's now + timeout (20.62)
    assert clock["t"] == pytest.approx(20.70, abs=0.015)


def test_a_held_clock_is_given_up_on_after_the_wall_cap(clock, buffer):
    started = time.monotonic()
    assert not tf_wait.wait_for_transform(buffer, "map", "camera", rospy.Time.from_sec(20.6), 0.1,
                                          wall_cap=0.1)
    assert time.monotonic() - started >= 0.1


def test_a_transform_already_there_returns_at_once(clock, buffer):
    assert tf_wait.wait_for_transform(buffer, "map", "camera", rospy.Time.from_sec(20.5), 0.1,
                                      wall_cap=0.0)
