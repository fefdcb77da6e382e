"""followme.ros.laser.markers: laser_node's markers and laser_people, built without a roscore."""
import math

import numpy as np
import pytest
import rospy
from visualization_msgs.msg import Marker

from followme.core.laser.fusion import FusedTarget
from followme.core.laser.tracker import LaserTrack
from followme.ros.laser.markers import laser_markers, laser_people

pytestmark = pytest.mark.ros   # imports ROS packages


def track(track_id, x, y, vx=0.0, confirmed=True):
    return LaserTrack(track_id, (x, y), (vx, 0.0), 0, confirmed, 5, 0.0, 1.0)


def test_markers_of_candidates_tracks_and_the_target():
    tracks = [track(1, 1.0, 0.0, vx=0.5), track(2, 2.0, 1.0), track(3, 0.0, 3.0, confirmed=False)]
    target = FusedTarget((1.0, 0.0), 1.0, "laser", 1, 2.0)
    msg = laser_markers(np.array([[1.0, 0.0], [5.0, 5.0]]), tracks, {1: False, 2: True}, target,
                        "map", rospy.Time(1.0))
    assert msg.markers[0].action == Marker.DELETEALL
    by_ns = {}
    for m in msg.markers[1:]:
        by_ns.setdefault(m.ns, []).append(m)
        assert m.header.frame_id == "map"
    assert len(by_ns["laser_candidates"]) == 2
    assert sorted(m.id for m in by_ns["laser_tracks"]) == [1, 2, 3]
    assert sorted(m.text for m in by_ns["laser_track_labels"]) == ["L1", "L2 static"]
    assert any(m.text == "TARGET (laser)" for m in by_ns["laser_target"])
    assert laser_markers(np.zeros((0, 2)), [], {}, None, "map",
                         rospy.Time(1.0)).markers[0].action == Marker.DELETEALL


def test_laser_people_are_the_confirmed_moving_or_young_tracks():
    tracks = [track(1, 1.0, 0.0, vx=0.5), track(2, 2.0, 1.0), track(3, 0.0, 3.0, confirmed=False)]
    msg = laser_people(tracks, {1: False, 2: True}, "map", rospy.Time(2.0))
    assert msg.header.frame_id == "map" and len(msg.poses) == 1
    pose = msg.poses[0]
    assert (pose.position.x, pose.position.y) == (1.0, 0.0)
    assert math.isclose(pose.orientation.w, 1.0)            # heading 0: walking along +x
