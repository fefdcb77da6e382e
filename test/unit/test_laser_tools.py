"""followme.tools.laser on real bags written here (rosbag) from geometric scans: labelling,
deterministic training, and evaluate_leg_tracking's scores."""

import json
import math

import numpy as np
import pytest
import rosbag
import rospy
from geometry_msgs.msg import Pose, PoseArray, PoseStamped
from sensor_msgs.msg import LaserScan
from test_laser import ROOM, cast, person

from followme.core.laser.classifier import PROBABILITY_TOLERANCE, LegClassifier
from followme.core.laser.detector import DetectorParams
from followme.core.laser.tracker import to_frame
from followme.core.model_file import agreement, metadata_path
from followme.tools.laser import evaluation, training
from followme.tools.laser.bags import ground_truth_of, read_scans
from followme.tools.laser.dataset import load_negative, load_positive, load_sets
from followme.tools.laser.scan_odometry import compose, relative, scan_poses

pytestmark = pytest.mark.ros  # imports ROS packages


def _scan_msg(scan, stamp):
    msg = LaserScan()
    msg.header.stamp = rospy.Time.from_sec(stamp)
    msg.header.frame_id = "laser"
    msg.angle_min, msg.angle_increment = scan.angle_min, scan.angle_increment
    msg.angle_max = scan.angle_min + scan.angle_increment * (len(scan.ranges) - 1)
    msg.range_min, msg.range_max = scan.range_min, scan.range_max
    msg.ranges = scan.ranges.astype(np.float32).tolist()
    return msg


def write_walk(path, scans=40, label_legs=False, with_room=True):
    """A bag of a person walking diagonally (gt: PoseStamped of the person, or a PoseArray of leg
    positions at the leg clusters' means when ``label_legs``)."""
    truth = []
    with rosbag.Bag(path, "w") as bag:
        for k in range(scans):
            stamp = 100.0 + k / 15.0
            x, y = 1.2 + 0.06 * k, -1.5 + 0.07 * k
            legs = person(x, y, 0.5 * k)
            scan = cast(legs, ROOM if with_room else [], seed=k, stamp=stamp)
            t = rospy.Time.from_sec(stamp)
            if label_legs:
                points = scan.points()
                from followme.core.laser.scan import cluster_points

                means = np.array([points.xy[c].mean(axis=0) for c in cluster_points(points)])
                labels = PoseArray()
                for cx, cy, _ in legs:
                    mx, my = means[np.argmin(np.linalg.norm(means - (cx, cy), axis=1))]
                    pose = Pose()
                    pose.position.x, pose.position.y = float(mx), float(my)
                    labels.poses.append(pose)
                bag.write("/leg_cluster_positions", labels, t)
            else:
                gt = PoseStamped()
                gt.header.stamp = t
                gt.pose.position.x, gt.pose.position.y = x, y
                bag.write("/gt", gt, t)
            bag.write("/scan", _scan_msg(scan, stamp), t + rospy.Duration(0.001))
            truth.append((x, y))
    return truth


def write_room(path, scans=30):
    with rosbag.Bag(path, "w") as bag:
        for k in range(scans):
            rng = np.random.default_rng(k)
            box = (rng.uniform(1, 5), rng.uniform(-3, 3))
            scan = cast([], ROOM + [(box[0], box[1], box[0] + 0.4, box[1] + 0.3)], seed=k)
            bag.write(
                "/scan", _scan_msg(scan, 50.0 + k / 15.0), rospy.Time.from_sec(50.0 + k / 15.0)
            )


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    folder = tmp_path_factory.mktemp("laser_bags")
    paths = {
        name: str(folder / f"{name}.bag") for name in ("pos1", "pos2", "room", "room2", "walk")
    }
    write_walk(paths["pos1"], label_legs=True)
    write_walk(paths["pos2"], scans=30, label_legs=True)
    write_room(paths["room"])
    write_room(paths["room2"], scans=10)
    write_walk(paths["walk"])
    return paths


def test_ground_truth_of_any_message_with_positions():
    stamped = PoseStamped()
    stamped.pose.position.x, stamped.pose.position.y = 1.0, 2.0
    assert ground_truth_of(stamped).positions.tolist() == [[1.0, 2.0]]
    array = PoseArray(poses=[Pose(), Pose()])
    assert ground_truth_of(array).positions.shape == (2, 2)
    assert ground_truth_of(PoseArray()).positions.shape == (0, 2)


def test_read_scans_matches_gt_to_the_nearest_scan_and_names_missing_topics(bags):
    data = read_scans(bags["walk"], "/scan", "/gt")
    assert len(data.scans) == 40 and all(len(t) == 1 for t in data.truth)
    assert data.scans[3].stamp == pytest.approx(100.2, abs=1e-6)
    with pytest.raises(ValueError, match="no topic '/nope'"):
        read_scans(bags["walk"], "/nope")


def test_labelled_legs_become_positives_and_room_clusters_negatives(bags):
    params = DetectorParams()
    positives = load_positive(bags["pos1"], "/scan", params)
    assert positives.labels == 80 and positives.labels_matched >= 70 and positives.is_leg.all()
    negatives = load_negative(bags["room"], "/scan", params)
    assert len(negatives) > 20 and not negatives.is_leg.any()
    assert set(negatives.group) == {"room:/scan"}


def test_training_is_deterministic_and_records_its_command(bags, tmp_path, capsys):
    """Two trainings give the same model: the same leg / not-leg and leg probabilities within the
    export tolerance on every training cluster (never compared as bytes or hashes: another CPU may
    round differently in the last bits); each file agrees with its scikit-learn model's check
    set."""
    args = [
        "--pos",
        bags["pos1"],
        "/scan",
        "--pos",
        bags["pos2"],
        "/scan",
        "--neg",
        bags["room"],
        "/scan",
        "--trees",
        "20",
    ]
    models = []
    for name in ("a", "b"):
        model = str(tmp_path / f"{name}.onnx")
        assert training.main(args + ["--output", model]) == 0
        models.append(LegClassifier.load(model))
        check = np.load(training.check_set_path(model))
        agreement(
            *models[-1]._decide(check["features"]),
            check["probability"] > 0.5,
            check["probability"],
            PROBABILITY_TOLERANCE,
        )
    features = load_sets(
        [(bags["pos1"], "/scan"), (bags["pos2"], "/scan")],
        [(bags["room"], "/scan")],
        DetectorParams(),
    ).features
    check = agreement(
        *models[1]._decide(features), *models[0]._decide(features), PROBABILITY_TOLERANCE
    )
    assert check["rows"] == models[0].metadata["legs"] + models[0].metadata["non_legs"]
    with open(metadata_path(model)) as handle:
        meta = json.load(handle)
    assert meta["training_command"].startswith("scripts/train_leg_detector --pos")
    assert (
        meta["groups"] == ["pos1:/scan", "pos2:/scan", "room:/scan"]
        and meta["kind"] == "hist_gradient_boosting"
    )
    assert meta["export_check"]["rows"] == check["rows"] and meta["format"] == "onnx"
    assert training.main(args + ["--cv"]) == 2
    assert "needs at least two groups of negative clusters" in capsys.readouterr().err
    assert training.main(args + ["--neg", bags["room2"], "/scan", "--cv"]) == 0
    assert "cv hist_gradient_boosting threshold 0.50: precision" in capsys.readouterr().out


def test_evaluate_leg_tracking_scores_a_walk(bags, tmp_path, capsys):
    model = str(tmp_path / "legs.onnx")
    assert (
        training.main(
            [
                "--pos",
                bags["pos1"],
                "/scan",
                "--neg",
                bags["room"],
                "/scan",
                "--trees",
                "30",
                "--output",
                model,
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert (
        evaluation.main(
            [
                bags["walk"],
                "--scan-topic",
                "/scan",
                "--gt-topic",
                "/gt",
                "--json",
                "--model",
                model,
                "--gt-complete",
            ]
        )
        == 0
    )
    result = json.loads(capsys.readouterr().out)
    assert set(result) >= {
        "scans",
        "gt",
        "matched_fraction",
        "mean_error_m",
        "false_tracks_per_scan",
        "hz",
    }
    assert result["scans"] == 40 and result["gt"] == 40
    assert result["matched_fraction"] >= 0.9  # all but the first min_hits - 1 scans
    assert result["mean_error_m"] < 0.1 and result["false_tracks_per_scan"] == 0.0
    no_gt = evaluation.evaluate(bags["walk"], "/scan", model=model)
    assert no_gt["matched_fraction"] is None and no_gt["false_tracks_per_scan"] is None
    assert no_gt["tracks_per_scan"] == pytest.approx(
        39 / 40
    )  # all but the first min_hits - 1 = 1 scan
    assert evaluation.main([bags["walk"], "--scan-topic", "/missing", "--model", model]) == 2


def test_gt_merge_turns_leg_labels_into_people():
    merged = evaluation.merge_close(np.array([[1.0, 0.0], [1.0, 0.2], [3.0, 0.0]]), 0.5)
    np.testing.assert_allclose(merged, [[1.0, 0.1], [3.0, 0.0]])
    assert math.isclose(evaluation.merge_close(np.array([[1.0, 0.0]]), 0.5)[0, 1], 0.0)


def test_scan_odometry_recovers_a_scanner_driving_through_a_room():
    """Scans of ROOM from a scanner driving 1 m and turning 0.3 rad: the poses scan matching
    finds are the true ones within 3 cm / 0.01 rad."""
    truth = [(0.04 * k, 0.01 * k, 0.012 * k) for k in range(26)]
    scans = []
    for k, pose in enumerate(truth):
        segments = [tuple(to_frame([[x0, y0], [x1, y1]], relative(pose, (0.0, 0.0, 0.0))).ravel())
                    for x0, y0, x1, y1 in ROOM + [(-1.0, -4.0, -1.0, 4.0)]]
        scans.append(cast([], segments, seed=k, stamp=k / 15.0))
    poses = scan_poses(scans)
    assert poses[0] == (0.0, 0.0, 0.0)
    for found, true in zip(poses, truth):
        assert found[:2] == pytest.approx(true[:2], abs=0.03)
        assert found[2] == pytest.approx(true[2], abs=0.01)
    step = compose((1.0, 2.0, math.pi / 2), (1.0, 0.0, 0.1))
    assert step == pytest.approx((1.0, 3.0, math.pi / 2 + 0.1))
    assert relative((1.0, 2.0, math.pi / 2), step) == pytest.approx((1.0, 0.0, 0.1))
