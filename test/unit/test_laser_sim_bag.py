"""followme.tools.laser.sim_bag: a bag of the simulator's laser with ground truth, scored by
evaluate_leg_tracking."""
import math
import os

import numpy as np
import pytest

from followme.tools.laser import evaluation
from followme.tools.laser.bags import pose_2d, read_scans, read_transforms
from followme.tools.laser.evaluation import evaluate
from followme.tools.laser.sim_bag import follow_command, record, to_laser_frame

pytestmark = pytest.mark.ros   # imports ROS packages

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_gt_in_the_laser_frame_and_the_follow_command():
    assert (to_laser_frame([[1.0, 2.0]], (1.0, 1.0, math.pi / 2))[0].tolist()
            == pytest.approx([1.0, 0.0]))
    v, w = follow_command((0.0, 0.0, 0.0), (3.0, 0.0), 0.5, 1.0)
    assert v == pytest.approx(0.5) and w == 0.0
    v, w = follow_command((0.0, 0.0, 0.0), (0.0, 2.0), 0.5, 1.0)
    assert v == 0.0 and w == pytest.approx(1.0)                   # turn first


def test_a_recorded_walk_past_is_tracked(tmp_path):
    bag = str(tmp_path / "walk_past.bag")
    summary = record(os.path.join(REPO, "test", "scenarios", "walk_past.yaml"), bag, follow=False,
                     duration=14.0)
    assert summary["scans"] == pytest.approx(14.0 * 15, abs=2)
    data = read_scans(bag, "/scan", "/people_gt")
    assert len(data.scans) == summary["scans"] and data.gt_messages == summary["scans"]
    first = data.truth[0][0].positions
    # the target, scanner at x 0.15
    assert first[0].tolist() == pytest.approx([2.3 - 0.15, 0.0], abs=1e-6)
    scores = evaluate(bag, "/scan", "/people_gt", gt_complete=True)
    assert scores["matched_fraction"] > 0.9 and scores["mean_error_m"] < 0.15
    assert scores["false_tracks_per_scan"] < 0.1


def test_a_following_robot_is_scored_in_odom_from_the_bags_tf(tmp_path):
    """The robot drives after the target: the bag's tf moves the scans and the scan-frame gt into
    odom (the world's frame), where the target's gt is where the scenario puts her."""
    bag = str(tmp_path / "follow_l.bag")
    record(os.path.join(REPO, "test", "scenarios", "follow_l.yaml"), bag, follow=True,
           duration=12.0)
    buffer = read_transforms(bag)
    data = read_scans(bag, "/scan", "/people_gt")
    first, last = (pose_2d(buffer, "odom", "laser", data.scans[k].stamp) for k in (0, -1))
    assert first == pytest.approx((0.15, 0.0, 0.0), abs=0.02)      # the mount, x 0.15
    assert math.hypot(last[0] - first[0], last[1] - first[1]) > 0.5      # the robot moved
    for scan, truth in zip(data.scans, data.truth):       # the target's loop, 1.7-2.3 m ahead
        if scan.stamp > 8.0:
            break
        pose = pose_2d(buffer, "odom", "laser", scan.stamp)
        odom = evaluation.truth_in_frame(truth, "laser", "odom", pose, buffer, scan.stamp)
        target = odom[np.argmin(np.linalg.norm(odom - (2.0, 0.0), axis=1))]
        assert 1.6 < target[0] < 2.4 and abs(target[1]) < 0.5
    assert pose[0] > 0.6              # the robot drove toward her: in the scan frame she came near
    scores = evaluation.evaluate(bag, "/scan", "/people_gt", gt_complete=True)
    assert scores["frame"] == "odom" and scores["tf_skipped_scans"] == 0
    assert scores["mean_error_m"] < 0.15
    bands = scores["by_range"]
    assert list(bands) == ["0-3", "3-5", "5-8"]
    assert sum(b["gt"] for b in bands.values()) == scores["gt"]       # gt within 8 m
    assert bands["0-3"]["matched_fraction"] > 0.9 and bands["0-3"]["detection_recall"] > 0.9
    assert bands["5-8"]["gt"] > 0
    assert scores["false_tracks_per_scan"] < 0.1
    in_scan = evaluation.evaluate(bag, "/scan", "/people_gt", gt_complete=True,
                                  fixed_frame="none")
    assert in_scan["frame"] is None and in_scan["gt"] == scores["gt"]
    with pytest.raises(ValueError, match="does not link 'laser' to --fixed-frame 'map'"):
        evaluation.evaluate(bag, "/scan", "/people_gt", fixed_frame="map")
