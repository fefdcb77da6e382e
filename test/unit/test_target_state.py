"""followme.core.target.state.TargetState with the real model, filter and adapter:
calibration (counts, "alone in view"), identify -> update -> predict, a target without depth,
model swap and profiles, reset, live threshold_k / t_exp, adaptation on and off, and the
pipeline + state = pipeline with a model."""
import dataclasses
import threading

import numpy as np
import pytest

from followme.core.perception.camera import PinholeCamera
from followme.core.perception.pipeline import (
    Frame,
    FrameResult,
    PerceptionPipeline,
    PersonObservation,
)
from followme.core.perception.reid.torch_extractors import MobileNetV2ImageNetExtractor
from followme.core.perception.segmentation.base import PersonInstance
from followme.core.perception.segmentation.ground_truth import GroundTruthSegmenter
from followme.core.target.adaptation import AdaptiveIdentifier
from followme.core.target.filter import T_EXP_DEFAULT
from followme.core.target.model import ProfileError, TargetModel
from followme.core.target.state import TargetState

D = 16
EXTRACTOR = "synthetic"
RNG = np.random.default_rng(0)
TARGET_MU = RNG.normal(size=D)
OTHER_MU = TARGET_MU + 6.0                # another person: far from the target in feature space
INSTANCE = PersonInstance(mask=np.ones((2, 2), bool), box=(0.0, 0.0, 2.0, 2.0), score=1.0)


def person(feature, centroid=(0.0, 0.0, 2.0)):
    """One PersonObservation as the pipeline gives it (no distance: the pipeline has no model)."""
    return PersonObservation(INSTANCE, np.asarray(feature, np.float32), None,
                                 None if centroid is None else np.asarray(centroid, float))


def frame(*persons, stamp=0.0):
    return FrameResult(stamp, list(persons), None, None,
                       {"segmentation": 1.0, "identification": 0.0})


def target_feature(rng, scale=0.3):
    return TARGET_MU + rng.normal(scale=scale, size=D)


def calibrated_model(k=2.0, seed=1, n=30):
    rng = np.random.default_rng(seed)
    return TargetModel.calibrate(np.stack([target_feature(rng) for _ in range(n)]), k=k,
                                 extractor=EXTRACTOR)


def state_with_model(**kwargs):
    state = TargetState(EXTRACTOR, D, **kwargs)
    state.set_model(calibrated_model(k=state.threshold_k))
    return state


def test_defaults_and_bad_arguments():
    state = TargetState(EXTRACTOR, D)
    assert state.model is None and state.adapter is None and not state.calibrating
    assert state.t_exp == T_EXP_DEFAULT == 3.0 and state.threshold_k == 2.0
    for kwargs, message in (({"threshold_k": -1.0}, "threshold_k"), ({"t_exp": 0.0}, "t_exp"),
                            ({"calibration_max_distance": 0.0}, "calibration_max_distance"),
                            ({"feature_dim": 0}, "feature_dim"),
                            ({"adapt": True, "adapt_params": {"damping": 2.0}},
                             "adapt_params: damping"),
                            ({"adapt": True, "adapt_params": {"dampng": 0.1}},
                             "adapt_params: .*dampng"),
                            ({"adapt_params": [1]}, "adapt_params must be a dict")):
        with pytest.raises(ValueError, match=message):
            TargetState(EXTRACTOR, **{"feature_dim": D, **kwargs})
    with pytest.raises(ValueError, match="extractor_name"):
        TargetState("", D)
    with pytest.raises(ValueError, match="positions must have one entry per person"):
        state.step(frame(person(TARGET_MU)), [None, None], 0.0)
    with pytest.raises(ValueError, match="stamp"):
        state.step(frame(), [], float("nan"))
    with pytest.raises(ValueError, match="D=16"):
        TargetState(EXTRACTOR, D + 1).set_model(calibrated_model())


def test_uncalibrated_frames_identify_nobody():
    state = TargetState(EXTRACTOR, D)
    update = state.step(frame(person(TARGET_MU)), [[1.0, 0.0, 0.0]], 0.0)
    assert update.model is None and update.threshold is None and update.identification is None
    assert update.target_index is None and update.position is None and not update.measured
    assert update.result.persons[0].distance is None and not update.calibrating


def test_calibration_counts_and_the_alone_in_view_rule():
    state = TargetState(EXTRACTOR, D, calibration_max_distance=3.5)
    rng = np.random.default_rng(2)
    assert state.calibration_progress() is None
    with pytest.raises(RuntimeError, match="no calibration"):
        state.finish_calibration()
    assert state.start_calibration(samples=8)
    assert not state.start_calibration(samples=8)          # one at a time
    state.step(frame(), [], 0.0)                           # nobody: skipped_none
    # two near: many
    state.step(frame(person(target_feature(rng)), person(OTHER_MU)), [None, None], 0.1)
    # not localised
    state.step(frame(person(target_feature(rng)), person(OTHER_MU, None)), [None, None], 0.2)
    # a bystander 5 m away does not spoil "alone in view": the frame is used (the target's
    # feature only)
    update = state.step(frame(person(target_feature(rng)), person(OTHER_MU, (0.0, 0.0, 5.0))),
                        [None, None], 0.3)
    assert update.calibrating and update.identification is None and update.position is None
    progress = state.calibration_progress()
    assert ((progress.used, progress.skipped_none, progress.skipped_many, progress.goal)
            == (1, 1, 2, 8))
    assert not progress.done and progress.skipped == 3 and "1 frames used" in progress.summary
    for i in range(10):                                    # frames past the goal are not added
        state.step(frame(person(target_feature(rng))), [None], 1.0 + i)
    assert state.calibration_progress().used == 8 and state.calibration_progress().done
    outcome = state.finish_calibration()
    assert outcome.success and outcome.error is None and (outcome.used, outcome.skipped) == (8, 3)
    assert outcome.features.shape == (8, D) and outcome.split == pytest.approx(2 / 3)
    assert np.linalg.norm(outcome.features - TARGET_MU, axis=1).max() < 3.0   # never the bystander
    assert (state.model is outcome.model and not state.calibrating
            and state.calibration_progress() is None)
    assert outcome.model.k == 2.0 and outcome.model.extractor_name == EXTRACTOR


def test_a_failed_calibration_keeps_the_old_model():
    state = state_with_model()
    old = state.model
    assert state.start_calibration(samples=0)              # timed: the caller ends it
    state.step(frame(person(TARGET_MU)), [None], 0.0)
    state.step(frame(person(TARGET_MU), person(OTHER_MU)), [None, None], 0.1)
    outcome = state.finish_calibration()
    assert not outcome.success and outcome.model is None and "too few" in outcome.error
    assert (outcome.used, outcome.skipped) == (1, 1) and state.model is old


def test_identify_update_predict_and_a_target_without_depth():
    state = state_with_model(t_exp=1.0)
    rng = np.random.default_rng(3)
    original = frame(person(OTHER_MU), person(target_feature(rng)), stamp=0.0)
    update = state.step(original, [[3.0, 1.0, 1.0], [2.0, 0.0, 1.0]], 0.0)
    assert update.target_index == 1 and update.measured and not update.calibrating
    np.testing.assert_allclose(update.position, [2.0, 0.0, 1.0])
    distances = [p.distance for p in update.result.persons]
    np.testing.assert_allclose(distances, state.model.distance(
        np.stack([OTHER_MU, original.persons[1].feature])))
    assert (distances[1] <= update.threshold < distances[0]
            and update.threshold == state.model.threshold)
    assert update.result.target is update.result.persons[1] and update.identification.index == 1
    assert (update.result.stage_ms["segmentation"] == 1.0
            and update.result.stage_ms["identification"] > 0.0)
    # the input is not touched
    assert original.target_index is None and original.persons[1].distance is None
    for t in np.arange(0.1, 0.55, 0.1):                    # walking +x at 1 m/s
        update = state.step(frame(person(target_feature(rng))), [[2.0 + t, 0.0, 1.0]], t)
    assert state.last_measurement == pytest.approx(0.5)
    # seen but without depth: identified, the filter is not updated, its prediction goes on
    update = state.step(frame(person(target_feature(rng), centroid=None)), [None], 0.7)
    assert (update.target_index == 0 and not update.measured
            and state.last_measurement == pytest.approx(0.5))
    assert update.position[0] == pytest.approx(2.7, abs=0.15)
    # another person only: nobody identified; the filter expires t_exp after its last update
    assert state.step(frame(person(OTHER_MU)), [[5.0, 5.0, 1.0]], 1.4).position is not None
    update = state.step(frame(person(OTHER_MU)), [[5.0, 5.0, 1.0]], 1.6)
    assert (update.target_index is None and update.position is None
            and update.identification.best == 0)


def test_calibrating_identifies_nobody_but_the_prediction_goes_on():
    state = state_with_model()
    rng = np.random.default_rng(4)
    state.step(frame(person(target_feature(rng))), [[2.0, 0.0, 1.0]], 0.0)
    state.start_calibration(samples=5)
    update = state.step(frame(person(target_feature(rng))), [[2.5, 0.0, 1.0]], 0.5)
    assert (update.calibrating and update.target_index is None
            and update.result.persons[0].distance is None)
    assert (not update.measured and update.position is not None
            and update.model is state.calibrated_model)


def test_model_swap_profiles_and_reset(tmp_path):
    state = state_with_model()
    rng = np.random.default_rng(5)
    assert state.step(frame(person(target_feature(rng))), [[2.0, 0.0, 1.0]], 0.0).measured
    # a new model: the other person is now the target, the filtered position is forgotten
    other = TargetModel.calibrate(OTHER_MU + rng.normal(scale=0.3, size=(30, D)), k=5.0,
                                  extractor=EXTRACTOR)
    state.set_model(other)
    assert state.last_measurement is None and state.predict(0.1) is None
    assert (state.model.k == 2.0
            and state.model.threshold == pytest.approx(other.mu_d + 2.0 * other.sigma_d))
    update = state.step(frame(person(target_feature(rng)), person(OTHER_MU)),
                        [None, [4.0, 0.0, 1.0]], 0.2)
    assert update.target_index == 1 and update.model is state.model
    # profiles: saved and loaded back (at the state's k); a profile of another extractor is refused
    path = str(tmp_path / "target.npz")
    calibrated_model(k=3.0).save(path)
    loaded = state.load_profile(path)
    assert state.model is loaded and loaded.k == 2.0
    np.testing.assert_allclose(loaded.mu, calibrated_model().mu, rtol=1e-6)
    foreign = str(tmp_path / "foreign.npz")
    dataclasses.replace(calibrated_model(), extractor_name="osnet").save(foreign)
    with pytest.raises(ProfileError, match="osnet"):
        state.load_profile(foreign)
    with pytest.raises(ProfileError):
        state.load_profile(str(tmp_path / "missing.npz"))
    assert state.model is loaded
    # reset: the position is forgotten, the profile stays
    assert state.step(frame(person(target_feature(rng))), [[2.0, 0.0, 1.0]], 1.0).measured
    assert state.reset() is False and state.last_measurement is None and state.model is loaded
    state.set_model(None)
    assert (state.model is None
            and state.step(frame(person(TARGET_MU)), [None], 2.0).identification is None)


def test_live_threshold_k_and_t_exp():
    state = state_with_model()
    model = state.model
    rng = np.random.default_rng(6)
    state.step(frame(person(target_feature(rng))), [[2.0, 0.0, 1.0]], 0.0)
    state.set_threshold_k(4.0)
    assert (state.model.threshold == pytest.approx(model.mu_d + 4.0 * model.sigma_d)
            and state.model.k == 4.0)
    # a new threshold does not forget the target
    assert state.last_measurement == 0.0
    # lambda = mu_d: about half the target's frames fail
    state.set_threshold_k(0.0)
    hits = sum(state.step(frame(person(target_feature(rng))), [None], 0.1).target_index == 0
               for _ in range(100))
    assert 20 <= hits <= 80
    state.set_t_exp(0.5)
    assert state.t_exp == 0.5 and state.predict(0.6) is None
    with pytest.raises(ValueError, match="t_exp"):
        state.set_t_exp(-1.0)
    with pytest.raises(ValueError, match="threshold_k"):
        state.set_threshold_k(float("inf"))


def clear_frames(state, rng, n, start=0.0, other=OTHER_MU):
    """``n`` clear frames: the target near mu at the filter's position, another person far away."""
    for i in range(n):
        state.step(frame(person(target_feature(rng)), person(other + rng.normal(size=D))),
                   [[2.0, 0.0, 1.0], [4.0, 1.0, 1.0]], start + 0.1 * i)


@pytest.mark.parametrize("adapt", [False, True])
def test_adaptation_on_and_off(adapt):
    state = TargetState(EXTRACTOR, D, adapt=adapt, adapt_params={"damping": 0.1})
    rng = np.random.default_rng(7)
    state.start_calibration(samples=30)
    for i in range(30):
        state.step(frame(person(target_feature(rng))), [None], 0.1 * i)
    calibrated = state.finish_calibration().model
    clear_frames(state, rng, 20, start=5.0)
    assert state.calibrated_model is calibrated
    if not adapt:
        assert state.adapter is None and state.model is calibrated
        assert state.reset() is False
        return
    adapter = state.adapter
    assert isinstance(adapter, AdaptiveIdentifier) and adapter.damping == 0.1
    # the calibration's features are its positives
    assert adapter.calibration_features.shape == (30, D)
    assert adapter.updates > 0 and state.model is adapter.model and state.model is not calibrated
    assert len(adapter.discriminator.negatives) >= 5 and adapter.discriminator_active
    # the adapter gets the filter's prediction: a target far from it teaches nothing
    updates = adapter.updates
    state.step(frame(person(target_feature(rng)), person(OTHER_MU)), [[2.0, 0.0, 1.0], None], 7.1)
    assert adapter.updates == updates + 1   # where the filter expects the target: learnt
    jumped = state.step(frame(person(target_feature(rng)), person(OTHER_MU)),
                        [[9.0, 9.0, 1.0], None], 7.2)
    assert jumped.target_index == 0 and adapter.updates == updates + 1
    # reset restarts the adaptation from the calibration; a new k restarts it at that k,
    # positives kept
    assert state.reset() is True and state.model is calibrated and adapter.updates == 0
    clear_frames(state, rng, 5, start=8.0)
    state.set_threshold_k(3.0)
    assert state.adapter is not adapter and state.adapter.calibration_features.shape == (30, D)
    assert state.model.threshold == pytest.approx(calibrated.mu_d + 3.0 * calibrated.sigma_d)
    assert state.last_measurement is not None


def test_calls_from_several_threads():
    """The node steps on its worker while services and dynamic_reconfigure call from theirs."""
    state = state_with_model(adapt=True)
    rng = np.random.default_rng(8)
    errors = []

    def worker():
        try:
            for i in range(300):
                state.step(frame(person(target_feature(rng)), person(OTHER_MU)),
                           [[2.0, 0.0, 1.0], None], 0.01 * i)
        except Exception as exc:  # noqa: BLE001 -- reported below
            errors.append(exc)

    thread = threading.Thread(target=worker)
    thread.start()
    for k in np.linspace(1.0, 4.0, 60):
        state.set_threshold_k(float(k))
        state.reset()
        state.set_t_exp(2.0)
    thread.join()
    assert not errors and state.model.k == 4.0


@pytest.mark.torch
def test_pipeline_plus_state_identifies_like_the_pipeline_with_the_model():
    """The node runs the pipeline without a model and lets TargetState identify: same persons, same
    distances, same target as the pipeline identifying with the model itself (real segmenter and
    Re-ID network on a synthetic RGB-D frame)."""
    camera = PinholeCamera(fx=200.0, fy=200.0, cx=80.0, cy=60.0, width=160, height=120)
    rng = np.random.default_rng(9)
    ids = np.zeros((120, 160), np.uint16)
    ids[20:110, 20:60], ids[20:110, 100:140] = 1, 2
    depth = np.where(ids == 1, 2.0, np.where(ids == 2, 3.0, np.nan)).astype(np.float32)

    def rgb(noise):
        image = np.full((120, 160, 3), 90, np.uint8)
        image[ids == 1] = (200, 30, 30)
        image[ids == 2] = (30, 30, 200)
        return np.clip(image + rng.normal(scale=noise, size=image.shape), 0, 255).astype(np.uint8)

    extractor = MobileNetV2ImageNetExtractor(num_threads=1, device="cpu")
    pipeline = PerceptionPipeline(GroundTruthSegmenter(), extractor, None, localise_all=True)
    state = TargetState(extractor.name, extractor.dim)
    state.start_calibration(samples=6)
    alone = np.where(ids == 1, 1, 0).astype(np.uint16)
    for i in range(6):
        state.step(pipeline.process(Frame(rgb(12.0), depth, camera, float(i), instance_ids=alone)),
                   None, float(i))
    model = state.finish_calibration().model
    scene = Frame(rgb(12.0), depth, camera, 10.0, instance_ids=ids)
    plain = pipeline.process(scene)
    update = state.step(plain, [[2.0, 0.0, 1.0], [3.0, 1.0, 1.0]], 10.0)
    pipeline.target_model = model
    reference = pipeline.process(scene)
    assert update.target_index == reference.target_index == 0
    np.testing.assert_allclose([p.distance for p in update.result.persons],
                               [p.distance for p in reference.persons], rtol=1e-6)
    for ours, theirs in zip(update.result.persons, reference.persons):
        np.testing.assert_allclose(ours.centroid_camera, theirs.centroid_camera)
    np.testing.assert_allclose(update.position, [2.0, 0.0, 1.0])
