"""followme.tools.laser.sim_bag: a bag of the simulator's laser with ground truth, scored by
evaluate_leg_tracking."""
import math
import os

import pytest

from followme.tools.laser.bags import read_scans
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
