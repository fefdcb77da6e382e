"""followme.core.laser: scans -> points -> clusters -> features -> legs -> people -> tracks.

Scans are built geometrically (rays cast at leg circles and wall segments, with range noise);
the classifier is a real scikit-learn model, trained here on such scans or the shipped one.
"""

import math
import os

import numpy as np
import pytest

from followme.core.laser.classifier import (
    KINDS,
    PROBABILITY_TOLERANCE,
    LegClassifier,
    LegModelError,
)
from followme.core.laser.detector import DetectorParams, LegDetector, pair_legs
from followme.core.laser.features import (
    FEATURE_NAMES,
    MAX_GAP,
    MAX_RADIUS,
    cluster_features,
    scan_features,
)
from followme.core.laser.local_map import LocalMap, LocalMapParams
from followme.core.laser.scan import Scan, cluster_points
from followme.core.laser.tracker import LaserPeople, LaserPeopleTracker, to_frame
from followme.core.model_file import agreement, metadata_path
from followme.tools.laser.scan_odometry import relative

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SHIPPED = os.path.join(REPO, "data", "laser", "leg_detector.onnx")
BEAMS, ANGLE_MIN, INCREMENT = 768, -2.356194, 0.0061359  # the training scanner (0.35 deg, 270 deg)
LEG_RADIUS = 0.06


def cast(
    circles=(), segments=(), noise=0.005, seed=0, range_max=11.0, beams=BEAMS, stamp=0.0
) -> Scan:
    """A scan of ``circles`` ((x, y, r), ...) and ``segments`` ((x0, y0, x1, y1), ...) seen from
    the origin, with gaussian range noise."""
    angles = ANGLE_MIN + INCREMENT * np.arange(beams)
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    ranges = np.full(beams, np.inf)
    for x, y, r in circles:
        b = d @ np.array([x, y])
        disc = b**2 - (x * x + y * y - r * r)
        hit = (disc >= 0) & (b > 0)
        ranges = np.where(hit, np.minimum(ranges, b - np.sqrt(np.where(hit, disc, 0))), ranges)
    for x0, y0, x1, y1 in segments:
        e = np.array([x1 - x0, y1 - y0])
        denom = d[:, 0] * (-e[1]) - d[:, 1] * (-e[0])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (x0 * (-e[1]) - y0 * (-e[0])) / denom
            u = (d[:, 0] * y0 - d[:, 1] * x0) / denom
        hit = (np.abs(denom) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
        ranges = np.where(hit, np.minimum(ranges, t), ranges)
    rng = np.random.default_rng(seed)
    ranges = np.where(np.isfinite(ranges), ranges + rng.normal(0, noise, beams), ranges)
    ranges[ranges >= range_max] = np.inf
    return Scan(ranges, ANGLE_MIN, INCREMENT, 0.03, range_max, stamp=stamp)


def person(x, y, phase=0.0, gap=0.22):
    """Two leg circles of a person at (x, y), spread along x by a walking phase."""
    stride = 0.15 * math.sin(phase)
    return [(x + stride, y + gap / 2, LEG_RADIUS), (x - stride, y - gap / 2, LEG_RADIUS)]


ROOM = [
    (-1.0, 4.0, 6.0, 4.0),
    (6.0, 4.0, 6.0, -4.0),
    (6.0, -4.0, -1.0, -4.0),
    (3.0, -2.5, 4.0, -2.0),
    (4.0, -2.0, 4.2, -2.6),
]


def synthetic_clusters(seed):
    """(features, is_leg) of geometric scans: legs of people around the room vs walls and boxes."""
    rng = np.random.default_rng(seed)
    rows, labels = [], []
    for k in range(40):
        x, y = rng.uniform(0.8, 4.5), rng.uniform(-3.0, 3.0)
        legs = person(x, y, rng.uniform(0, 2 * math.pi))
        box = (rng.uniform(1, 5), rng.uniform(-3, 3))
        walls = ROOM + [(box[0], box[1], box[0] + 0.5, box[1] + 0.3)]
        scan = cast(legs, walls, seed=k)
        points = scan.points()
        clusters = [c for c in cluster_points(points) if np.ptp(points.xy[c], axis=0).max() <= 0.5]
        means = np.array([points.xy[c].mean(axis=0) for c in clusters]).reshape(-1, 2)
        centres = np.array([leg[:2] for leg in legs])
        rows.append(scan_features(points, clusters, scan.ranges))
        labels.extend(np.linalg.norm(means[:, None] - centres[None], axis=2).min(axis=1) < 0.1)
    return np.concatenate(rows), np.array(labels)


@pytest.fixture(scope="module")
def classifier():
    features, is_leg = synthetic_clusters(0)
    return LegClassifier("gradient_boosting", trees=30).fit(features, is_leg)


# --- scan -> points -> clusters ------------------------------------------------------------------


def test_points_drop_invalid_ranges_and_keep_geometry():
    ranges = np.array([1.0, np.nan, np.inf, -np.inf, 0.0, 0.01, 12.0, 2.0])
    scan = Scan(
        ranges, angle_min=0.0, angle_increment=math.pi / 2 / 7, range_min=0.02, range_max=11.0
    )
    points = scan.points()
    assert points.index.tolist() == [0, 7]
    np.testing.assert_allclose(points.xy, [[1.0, 0.0], [0.0, 2.0]], atol=1e-12)
    assert scan.points(max_range=1.5).index.tolist() == [0]


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(ranges=[]),
        dict(ranges=[[1.0, 2.0]]),
        dict(angle_increment=0.0),
        dict(angle_increment=0.1, ranges=np.ones(100)),
        dict(range_max=0.01),
        dict(angle_min=float("nan")),
    ],
)
def test_bad_scans_are_refused(kwargs):
    args = dict(
        ranges=np.ones(5), angle_min=0.0, angle_increment=0.01, range_min=0.02, range_max=5.0
    )
    args.update(kwargs)
    with pytest.raises(ValueError):
        Scan(**args)


def test_from_message_reads_a_laser_scan_by_attribute():
    class Stamp:
        def to_sec(self):
            return 12.5

    class Header:
        stamp, frame_id = Stamp(), "laser"

    class Msg:
        header, ranges, angle_min, angle_increment, range_min, range_max = (
            Header(),
            (1.0, 2.0),
            -0.1,
            0.1,
            0.05,
            5.0,
        )

    scan = Scan.from_message(Msg())
    assert (scan.stamp, scan.frame_id, scan.ranges.tolist()) == (12.5, "laser", [1.0, 2.0])


def test_two_legs_and_a_wall_make_four_clusters_in_beam_order():
    scan = cast(person(2.0, 0.0), [(4.0, -3.0, 4.0, 3.0)], noise=0.0)
    clusters = cluster_points(scan.points())
    assert len(clusters) == 4  # the wall, cut in two by the legs' shadow
    first_beams = [int(scan.points().index[c[0]]) for c in clusters]
    assert first_beams == sorted(first_beams)
    sizes = sorted(len(c) for c in clusters)
    assert sizes[0] >= 5 and sizes[-1] > 50  # the legs at 2 m, the wall's pieces
    # at 0.5 m the legs (0.22 m apart) are one cluster and the wall bridges their shadow
    assert len(cluster_points(scan.points(), distance=0.5)) == 2


def test_one_spurious_beam_does_not_split_a_cluster_and_small_clusters_go():
    scan = cast([], [(2.0, -1.0, 2.0, 1.0)], noise=0.0)
    ranges = scan.ranges.copy()
    middle = int(np.flatnonzero(np.isfinite(ranges)).mean())
    ranges[middle] = 0.5  # a speck in front of the wall
    broken = Scan(ranges, scan.angle_min, scan.angle_increment, scan.range_min, scan.range_max)
    assert len(cluster_points(broken.points())) == 1
    assert len(cluster_points(broken.points(), min_points=1)) == 2


# --- features -----------------------------------------------------------------------------------


def test_features_of_an_arc_and_of_a_line():
    theta = np.linspace(math.pi * 0.6, math.pi * 1.4, 15)
    arc = np.stack([2.0 + 0.06 * np.cos(theta), 0.06 * np.sin(theta)], axis=1)
    f = dict(zip(FEATURE_NAMES, cluster_features(arc)))
    assert f["points"] == 15 and f["radius"] == pytest.approx(0.06, rel=1e-6)
    assert f["circularity"] < 1e-12 and f["distance"] == pytest.approx(1.955, abs=0.005)
    assert f["mean_curvature"] == pytest.approx(-13 / 15 / 0.06) and f["boundary_regularity"] < 1e-3
    line = np.stack([np.full(20, 3.0), np.linspace(-0.2, 0.2, 20)], axis=1)
    g = dict(zip(FEATURE_NAMES, cluster_features(line)))
    assert g["radius"] == MAX_RADIUS and g["linearity"] < 1e-20
    assert g["width"] == pytest.approx(0.4) and g["length"] == pytest.approx(0.4)
    assert abs(g["mean_curvature"]) < 1e-9
    assert np.all(np.isfinite(cluster_features(np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]]))))
    with pytest.raises(ValueError):
        cluster_features(line[:2])


def test_occlusion_features_say_which_neighbour_is_nearer():
    # a leg half hidden by a nearer leg on its right (lower beam index = more to the right)
    scan = cast([(2.0, 0.0, LEG_RADIUS), (1.5, -0.07, LEG_RADIUS)], noise=0.0)
    points = scan.points()
    clusters = cluster_points(points)
    far = max(
        range(len(clusters)), key=lambda k: np.linalg.norm(points.xy[clusters[k]].mean(axis=0))
    )
    f = dict(zip(FEATURE_NAMES, scan_features(points, clusters, scan.ranges)[far]))
    assert (f["occluded_before"], f["occluded_after"]) == (1.0, 0.0)


def test_nearest_cluster_is_the_distance_to_the_nearest_other_candidate():
    # a person's two legs 0.25 m apart and a lone leg 2 m away from them, nothing behind them
    legs = [(2.0, 0.125, LEG_RADIUS), (2.0, -0.125, LEG_RADIUS), (2.0, -2.0, LEG_RADIUS)]
    scan = cast(legs, noise=0.0)
    points = scan.points()
    clusters = cluster_points(points)
    rows = {
        round(float(points.xy[c].mean(axis=0)[1]), 1): dict(zip(FEATURE_NAMES, row))
        for c, row in zip(clusters, scan_features(points, clusters, scan.ranges))
    }
    assert sorted(rows) == [-2.0, -0.1, 0.1]
    assert rows[0.1]["nearest_cluster"] == pytest.approx(0.25, abs=0.02)
    assert rows[-2.0]["nearest_cluster"] == pytest.approx(1.87, abs=0.03)
    assert (
        scan_features(points, clusters[:1], scan.ranges)[0][FEATURE_NAMES.index("nearest_cluster")]
        == MAX_GAP
    )


# --- classifier ---------------------------------------------------------------------------------


def test_classifier_separates_held_out_geometric_legs(classifier):
    features, is_leg = synthetic_clusters(1)
    said = classifier.leg_probability(features) >= 0.5
    assert (said & is_leg).sum() / is_leg.sum() > 0.9
    assert (said & ~is_leg).sum() / max(1, said.sum()) < 0.1
    with pytest.raises(ValueError):
        classifier.leg_probability(np.zeros((2, 3)))
    with pytest.raises(ValueError):
        LegClassifier().fit(features, np.ones(len(features), bool))


def test_saved_model_loads_and_refuses_a_changed_file(classifier, tmp_path):
    path = str(tmp_path / "legs.onnx")
    classifier.save(path, training_command="test")
    loaded = LegClassifier.load(path)
    assert loaded.metadata["export_check"]["rows"] == len(classifier.fitted_features)
    features, _ = synthetic_clusters(2)
    np.testing.assert_allclose(
        loaded.leg_probability(features),
        classifier.leg_probability(features),
        rtol=0,
        atol=PROBABILITY_TOLERANCE,
    )
    with open(path, "ab") as handle:
        handle.write(b"x")
    with pytest.raises(LegModelError, match="checksum"):
        LegClassifier.load(path)
    with pytest.raises(LegModelError, match="no file"):
        LegClassifier.load(str(tmp_path / "none.onnx"))
    with pytest.raises(LegModelError, match="scikit-learn pickle"):
        LegClassifier.load(str(tmp_path / "leg_detector.joblib"))


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_is_exported_with_the_same_labels_and_probabilities(kind, tmp_path):
    """Forests compare float32 features (as scikit-learn does); histogram gradient boosting float64
    thresholds, which the export keeps (skl2onnx alone writes float32 ones: leaves flip). 21 trees:
    an even forest can tie at exactly 0.5, which float32 rounding in the file then breaks."""
    features, is_leg = synthetic_clusters(0)
    trained = LegClassifier(kind, trees=21).fit(features, is_leg)
    trained.save(str(tmp_path / "m.onnx"))
    test, _ = synthetic_clusters(3)
    loaded = LegClassifier.load(str(tmp_path / "m.onnx"))
    agreement(*loaded._decide(test), *trained._decide(test), PROBABILITY_TOLERANCE)
    assert (
        loaded.kind == kind
        and loaded.metadata["export_check"]["max_difference"] <= PROBABILITY_TOLERANCE
    )


def test_a_model_made_by_another_scikit_learn_loads(classifier, tmp_path):
    """The point of ONNX files: the versions that made one are recorded, never required."""
    import json

    path = str(tmp_path / "legs.onnx")
    classifier.save(path)
    with open(metadata_path(path)) as handle:
        meta = json.load(handle)
    meta["made_with"]["sklearn"] = "0.1.0"
    with open(metadata_path(path), "w") as handle:
        json.dump(meta, handle)
    features, _ = synthetic_clusters(2)
    np.testing.assert_allclose(
        LegClassifier.load(path).leg_probability(features),
        classifier.leg_probability(features),
        rtol=0,
        atol=PROBABILITY_TOLERANCE,
    )
    meta["features"] = meta["features"][:-1]
    with open(metadata_path(path), "w") as handle:
        json.dump(meta, handle)
    with pytest.raises(LegModelError, match="other features"):
        LegClassifier.load(path)


def test_the_shipped_model_agrees_with_scikit_learn_on_its_check_set():
    """The shipped file against the probabilities of the scikit-learn model it was exported from,
    on 2,757 of its training clusters (every one within 0.25 of leg_threshold 0.5, 600 random legs
    and non-legs): the same leg / not-leg everywhere, at 0.5 and at birth_confidence 0.7 too."""
    check = np.load(os.path.splitext(SHIPPED)[0] + ".check.npz")
    shipped = LegClassifier.load(SHIPPED)
    labels, probability = shipped._decide(check["features"])
    agreement(
        labels, probability, check["probability"] > 0.5, check["probability"], PROBABILITY_TOLERANCE
    )
    for threshold in (DetectorParams().leg_threshold, 0.7):
        assert np.array_equal(probability >= threshold, check["probability"] >= threshold)
    assert len(probability) > 2000 and check["is_leg"].sum() > 600


# --- pairing, detection ------------------------------------------------------------------------


def test_pairing_takes_nearest_pairs_first_and_leaves_lone_legs():
    legs = np.array([[1.0, 0.0], [1.0, 0.3], [1.0, 0.5], [3.0, 0.0]])
    people = pair_legs(legs, np.array([0.9, 0.8, 0.7, 0.6]), max_distance=0.7)
    assert [p.legs for p in people] == [(1, 2), (0,), (3,)]
    assert people[0].position == pytest.approx((1.0, 0.4)) and people[
        0
    ].confidence == pytest.approx(0.75)


def test_detector_finds_the_person_in_front_of_walls(classifier):
    detector = LegDetector(classifier, DetectorParams())
    detections = detector.detect(cast(person(2.5, 1.0, 0.5), ROOM, seed=7))
    assert len(detections.people) == 1 and len(detections.legs) == 2
    assert detections.people[0].position == pytest.approx((2.5, 1.0), abs=0.08)
    with pytest.raises(ValueError):
        DetectorParams(leg_threshold=1.5)



def test_clusters_nearer_than_min_range_are_never_legs(classifier):
    """The robot's own parts seen by its scanner: a person at 2.5 m stays, one at 0.3 m goes."""
    scan = cast(person(2.5, 1.0, 0.5) + person(0.3, -0.05, 0.0, gap=0.16), ROOM, seed=7)
    near = LegDetector(classifier, DetectorParams(min_range=0.35)).detect(scan)
    assert len(near.people) == 1 and near.people[0].position == pytest.approx((2.5, 1.0), abs=0.08)
    everything = LegDetector(classifier, DetectorParams()).candidates(scan)[1]
    assert len(everything) > len(LegDetector(classifier, min_range=0.35).candidates(scan)[1])
    with pytest.raises(ValueError, match="min_range"):
        DetectorParams(min_range=-0.1)


# --- tracking -----------------------------------------------------------------------------------


def test_tracker_confirms_follows_and_drops_a_walker():
    tracker = LaserPeopleTracker(min_hits=3, max_age=0.5)
    for k in range(20):
        tracks = tracker.update([[1.0 + 0.1 * k, 0.5]], stamp=0.1 * k)
        if k < 2:
            assert not any(t.confirmed for t in tracks)
    (track,) = tracks
    assert track.confirmed and track.hits == 20 and track.candidate == 0
    assert track.position == pytest.approx((2.9, 0.5), abs=0.02)
    assert track.velocity == pytest.approx((1.0, 0.0), abs=0.1)
    assert len(tracker.update([], stamp=2.2)) == 1  # missed, still alive
    assert tracker.update([], stamp=2.5) == []  # > max_age unmatched
    with pytest.raises(ValueError):
        tracker.update([], stamp=1.0)


def test_a_weak_candidate_continues_a_track_but_never_starts_one():
    tracker = LaserPeopleTracker(min_hits=2, birth_confidence=0.6)
    for k in range(5):  # clutter that scores low: never a track
        assert tracker.update([[3.0, 1.0]], stamp=0.1 * k, confidences=[0.4]) == []
    tracks = tracker.update([[1.0, 0.0], [3.0, 1.0]], stamp=0.5, confidences=[0.8, 0.4])
    assert [t.position for t in tracks] == [(1.0, 0.0)] and not tracks[0].confirmed
    for k in range(6, 12):  # the person's legs score lower for a while: still tracked
        (track,) = tracker.update([[1.0, 0.0]], stamp=0.1 * k, confidences=[0.35])
        assert track.confirmed and track.candidate == 0
    assert track.hits == 7
    with pytest.raises(ValueError, match="confidences"):
        tracker.update([[1.0, 0.0]], stamp=1.3, confidences=[0.5, 0.5])


def test_weak_births_start_tentative_tracks_that_a_strong_match_confirms():
    tracker = LaserPeopleTracker(min_hits=2, birth_confidence=0.6, weak_births=True)
    for k in range(5):  # clutter that scores low: a tentative track, never confirmed
        (clutter,) = tracker.update([[3.0, 1.0]], stamp=0.1 * k, confidences=[0.4])
        assert not clutter.confirmed
    for k in range(5, 8):  # a person first seen with one weak leg: tentative
        tracks = tracker.update([[1.0 + 0.05 * k, 0.0], [3.0, 1.0]], stamp=0.1 * k,
                                confidences=[0.45, 0.4])
        assert not any(t.confirmed for t in tracks)
    tracks = tracker.update([[1.4, 0.0], [3.0, 1.0]], stamp=0.8, confidences=[0.9, 0.4])
    person_track = next(t for t in tracks if t.position[0] < 2.0)
    assert person_track.confirmed and person_track.hits == 4      # its weak history kept
    assert person_track.velocity[0] == pytest.approx(0.5, abs=0.2)
    assert not next(t for t in tracks if t.position[0] > 2.0).confirmed
    (track,) = [t for t in tracker.update([[1.45, 0.0]], stamp=0.9, confidences=[0.45])
                if t.confirmed]
    assert track.track_id == person_track.track_id                 # stays confirmed
    with pytest.raises(ValueError, match="weak_births"):
        LaserPeopleTracker(weak_births=1)


def test_local_map_marks_what_stays_and_not_who_walks_through():
    """A chair leg seen from a driving scanner becomes static in the fixed frame after a few
    scans; cells a walker left are crossed by beams again; a tracked walker adds nothing."""
    local = LocalMap(size=10.0)
    chair = (3.0, 1.0)
    for k in range(12):
        pose = (0.05 * k, 0.0, 0.02 * k)                    # the scanner in the fixed frame
        walker = (2.0, -1.5 + 0.4 * max(k - 3, 0))          # stands 4 scans, then walks off
        inverse = relative(pose, (0.0, 0.0, 0.0))
        circles = [(*to_frame([chair], inverse)[0], 0.03),
                   *person(*to_frame([walker], inverse)[0], 0.6 * k)]
        walls = [tuple(to_frame([[x0, y0], [x1, y1]], inverse).ravel())
                 for x0, y0, x1, y1 in ROOM]
        local.update(cast(circles, walls, seed=k), pose)
        if k == 3:
            assert local.static([(2.0, -1.5)]).tolist() == [True]     # like a chair, for now
    assert local.static([chair]).tolist() == [True]
    assert local.static([(2.0, -1.5), (2.0, 0.5), (1.0, 3.0)]).tolist() == [False] * 3
    tracked = LocalMap(size=10.0)
    for k in range(8):
        tracked.update(cast(person(2.0, 0.0), seed=k), None, people=[(2.0, 0.0)])
    assert not tracked.static([(2.0, 0.0)]).any()
    origin = local.origin.copy()
    local.update(cast([(3.0 - 4.0, 1.0, 0.03)], seed=9), (4.0, 0.0, 0.0))   # moved: recentred
    assert local.origin[0] > origin[0] and local.static([chair]).tolist() == [True]
    with pytest.raises(ValueError, match="occupied"):
        LocalMapParams(occupied=5.0)


def test_a_static_candidate_only_continues_a_track():
    tracker = LaserPeopleTracker(min_hits=1)
    assert tracker.update([[1.0, 0.0]], stamp=0.0, startable=[False]) == []
    (track,) = tracker.update([[1.0, 0.0]], stamp=0.1)
    (same,) = tracker.update([[1.02, 0.0]], stamp=0.2, startable=[False])
    assert same.track_id == track.track_id and same.candidate == 0
    with pytest.raises(ValueError, match="startable"):
        tracker.update([[1.0, 0.0]], stamp=0.3, startable=[True, False])


def test_to_frame_applies_the_callers_transform():
    np.testing.assert_allclose(
        to_frame([[1.0, 0.0]], (1.0, 2.0, math.pi / 2)), [[1.0, 3.0]], atol=1e-12
    )
    with pytest.raises(ValueError):
        to_frame([[1.0, 0.0]], (1.0, 2.0))


def test_laser_people_track_a_walker_in_a_fixed_frame(classifier):
    people = LaserPeople(LegDetector(classifier))
    robot = (10.0, 5.0, math.pi)  # the scanner's pose in the fixed frame
    errors = []
    for k in range(30):
        x, y = 1.5 + 0.05 * k, -1.0 + 0.06 * k  # in the scan frame
        tracks = [
            t
            for t in people.update(cast(person(x, y, 0.6 * k), ROOM, seed=k, stamp=0.1 * k), robot)
            if t.confirmed
        ]
        if k >= 5:
            assert len(tracks) == 1
            truth = to_frame([[x, y]], robot)[0]
            errors.append(np.linalg.norm(np.array(tracks[0].position) - truth))
    assert np.mean(errors) < 0.08


@pytest.mark.skipif(not os.path.isfile(SHIPPED), reason="no shipped leg model")
def test_the_shipped_model_finds_geometric_legs_and_no_walls():
    detector = LegDetector(LegClassifier.load(SHIPPED))
    found = 0
    for k in range(10):
        detections = detector.detect(
            cast(person(1.5 + 0.3 * k, 0.2 * k - 1.0, k), ROOM[:3], seed=k)
        )
        found += any(
            np.linalg.norm(np.array(p.position) - (1.5 + 0.3 * k, 0.2 * k - 1.0)) < 0.15
            for p in detections.people
        )
    assert found >= 8
    assert not detector.detect(
        cast([], [(1.0, -3.0, 4.0, -0.5), (4.0, -0.5, 4.0, 3.0)], seed=3)
    ).legs
