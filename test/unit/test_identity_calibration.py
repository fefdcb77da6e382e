"""followme.core.tracking.calibration: the calibration follows one track in a crowd (real tracker,
real TargetModel calibrated on what it collects)."""
import math

import numpy as np
import pytest
import test_identity as scene

from followme.core.target.model import TargetModel
from followme.core.tracking.calibration import CLOSE, LOST, NONE, USED, CalibrationTrack
from followme.core.tracking.tracker import PeopleTracker

P, at, look = scene.Person, scene.standing, scene.constant


def camera_centroids(frame):
    """Camera optical frame (x right, z forward) of each localised detection of a test frame."""
    return [None if d.position is None else (-d.position[1], 0.0, d.position[0])
            for d in frame.detections]


def calibrate_in(people, duration, seed=0, **params):
    rng = np.random.default_rng(seed)
    tracker, chooser = PeopleTracker(), CalibrationTrack(**params)
    samples, decisions = [], []
    for k in range(int(duration * scene.FPS)):
        frame = scene.render(people, k / scene.FPS, rng)
        tracks = tracker.update(frame.detections, k / scene.FPS)
        decision = chooser.update(tracks, camera_centroids(frame))
        decisions.append((decision, frame))
        if decision.outcome == USED:
            samples.append((frame.names[decision.detection], frame.features[decision.detection]))
    return chooser, samples, decisions


def test_bystanders_at_any_distance_neither_spoil_nor_block_the_calibration():
    others = scene.looks(21, 4)
    people = [P("target", at(2.0, 0.1), look(scene.TARGET_LOOK)),
              P("far_left", at(9.5, 3.0), look(others[0])),  # beyond depth: unlocalised
              P("far_right", at(10.5, -3.5), look(others[1])),  # beyond depth: unlocalised
              P("side", at(5.0, -2.6), look(others[2])),  # localised, 5.6 m away
              P("walker", scene.walking((7.0, 3.5), (7.0, -3.5), 0.0, 8.0), look(others[3]))]
    chooser, samples, decisions = calibrate_in(people, 8.0)
    assert {name for name, _ in samples} == {"target"}
    assert chooser.counts[USED] >= 0.9 * len(decisions)
    assert any(sum(d.position is None for d in f.detections) >= 2 for _, f in decisions)
    model = TargetModel.calibrate(np.stack([x for _, x in samples]), extractor="synthetic")
    rng = np.random.default_rng(5)
    assert np.mean(model.distance(scene.TARGET_LOOK + rng.normal(0, 1, (50, scene.DIM)))
                   <= model.threshold) > 0.8
    for other in others:
        assert np.mean(model.distance(other + rng.normal(0, 1, (50, scene.DIM)))
                       <= model.threshold) == 0.0


def test_the_person_nearest_in_front_is_chosen_not_a_nearer_one_to_the_side():
    people = [P("beside", at(1.2, 1.1), look(scene.OTHER_LOOK)),  # 47 deg to the left
              P("target", at(2.5, -0.3), look(scene.TARGET_LOOK)),
              P("behind", at(3.2, 0.9), look(scene.THIRD_LOOK))]
    chooser, samples, _ = calibrate_in(people, 3.0)
    assert samples and {name for name, _ in samples} == {"target"}
    assert "track" in chooser.summary()


def test_a_second_person_close_to_the_target_pauses_the_collection():
    """Someone walks up to 0.5 m beside the target and away again: those frames are skipped."""
    def visitor(t):
        if t < 3.0 or t > 9.0:
            return (6.0, -3.0)
        if t < 5.0:
            f = (t - 3.0) / 2.0
            return (6.0 - 3.5 * f, -3.0 + 2.5 * f)
        if t < 7.0:
            return (2.5, -0.5)
        f = (t - 7.0) / 2.0
        return (2.5 + 3.5 * f, -0.5 - 2.5 * f)
    people = [P("target", at(2.5, 0.0), look(scene.TARGET_LOOK)),
              P("visitor", visitor, look(scene.OTHER_LOOK))]
    chooser, samples, decisions = calibrate_in(people, 11.0)
    assert {name for name, _ in samples} == {"target"}
    close = [i for i, (d, _) in enumerate(decisions) if d.outcome == CLOSE]
    assert close and all(3.0 * scene.FPS <= i <= 9.0 * scene.FPS for i in close)
    assert all(decisions[i][0].outcome == CLOSE
               for i in range(int(5.0 * scene.FPS), int(7.0 * scene.FPS)))
    assert chooser.counts[USED] > 0.4 * len(decisions)


def test_nobody_in_front_and_a_lost_target_are_counted():
    def target(t):
        return (2.5, 0.0) if 1.0 <= t < 4.0 else None
    people = [P("target", target, look(scene.TARGET_LOOK)),
              P("far", at(9.5, 2.0), look(scene.OTHER_LOOK))]
    chooser, samples, decisions = calibrate_in(people, 6.0)
    outcomes = [d.outcome for d, _ in decisions]
    assert outcomes[0] == NONE and set(outcomes[:10]) == {NONE}
    assert outcomes[-1] == LOST and chooser.counts[LOST] >= 15
    assert {name for name, _ in samples} == {"target"}


def test_bad_parameters_are_value_errors():
    with pytest.raises(ValueError, match="max_distance"):
        CalibrationTrack(max_distance=0.0)
    with pytest.raises(ValueError, match="max_bearing"):
        CalibrationTrack(max_bearing=-1.0)
    assert CalibrationTrack(max_bearing=math.pi).max_bearing == pytest.approx(math.pi)
