"""The cosine target metric with the shipped openvino Re-ID network on the real RGB-D frames:
nearest-view distance, lambda between the target and the negatives, profiles, TargetState."""

import numpy as np
import pytest

from followme.core.perception.pipeline import FrameResult, PersonObservation
from followme.core.perception.reid.base import masked_crop
from followme.core.perception.segmentation.base import PersonInstance
from followme.core.target import metric
from followme.core.target.model import TargetModel
from followme.core.target.state import TargetState

pytest.importorskip("openvino")


def _person_crop(frame, x0=200, x1=470, shift=0):
    """The standing person (depth 1.3-2.3 m in columns x0..x1), its box moved by ``shift`` px."""
    mask = (frame.depth > 1.3) & (frame.depth < 2.3)
    mask[:, :x0] = False
    mask[:, x1:] = False
    ys, xs = np.nonzero(mask)
    box = (xs.min() + shift, ys.min(), xs.max() + 1 + shift, ys.max() + 1)
    return masked_crop(frame.rgb, mask, box)


@pytest.fixture(scope="module")
def features(rgbd_frames):
    """(target views [10, 256]: two box placements of each frame, bystanders [2, 256]): the seated
    people at the left edge of the real frames."""
    from followme.core.perception.reid.openvino_extractor import OpenVinoExtractor

    extractor = OpenVinoExtractor(num_threads=1)
    target = extractor.extract([_person_crop(f, shift=s) for f in rgbd_frames for s in (0, 6)])
    bystanders = extractor.extract(
        [rgbd_frames[1].rgb[235:475, 0:45], rgbd_frames[2].rgb[215:475, 41:129]]
    )
    return target, bystanders, extractor.name


def test_nearest_view_distance_is_one_minus_the_best_cosine():
    views = np.array([[1.0, 0.0], [0.0, 2.0]])
    d = metric.nearest_view_distance(np.array([[3.0, 0.0], [1.0, 1.0], [-1.0, 0.0]]), views)
    np.testing.assert_allclose(d, [0.0, 1 - np.sqrt(0.5), 1.0])


def test_lambda_sits_between_the_target_spread_and_the_nearest_negative():
    assert metric.cosine_threshold(0.05, 0.65, 0.7) == 0.65  # nothing known: the spread
    assert metric.cosine_threshold(0.05, 0.65, 0.7, 0.3) == pytest.approx(0.21)
    assert metric.cosine_threshold(0.05, 0.65, 0.7, 0.02) == 0.05  # never below the calibration's
    assert metric.cosine_threshold(0.05, 0.65, 0.7, 1.5) == 0.65  # never above the spread
    with pytest.raises(ValueError, match="spread"):
        metric.metric_params_checked("cosine", {"spread": 0.0})
    with pytest.raises(ValueError, match="margin"):
        metric.metric_params_checked("paper", {"margin": 0.5})
    with pytest.raises(ValueError, match="metric must be one of"):
        metric.metric_params_checked("euclid")


def test_cosine_model_keeps_a_held_out_view_and_a_bystander_out_once_seen(features):
    target, bystanders, name = features
    for held in range(0, len(target), 2):
        rest = np.delete(target, [held, held + 1], axis=0)
        model = TargetModel.calibrate(rest, metric="cosine", extractor=name)
        assert model.metric == "cosine" and model.views.shape == (5, 256)
        assert model.threshold == pytest.approx(metric.DEFAULT_SPREAD)
        d_target = float(model.distance(target[held])[0])
        d_others = model.distance(bystanders)
        assert d_target < model.threshold and d_target < d_others.min(), (held, d_target, d_others)
        seen = model.with_negatives(d_others[:1])  # one bystander seen beside the target
        assert seen.threshold == pytest.approx(max(seen.mu_d + 2 * seen.sigma_d, 0.7 * d_others[0]))
        assert d_target / seen.threshold < 1.0 < d_others[0] / seen.threshold
        assert model.with_negatives([np.nan]) is model and model.with_k(3.0).metric == "cosine"
        paper = TargetModel.calibrate(rest, extractor=name)
        assert paper.with_negatives(d_others) is paper


def test_cosine_profile_round_trip_and_old_profiles_load_as_paper(features, tmp_path):
    target, bystanders, name = features
    model = TargetModel.calibrate(target, metric="cosine", spread=0.5, margin=0.8, extractor=name)
    model.save(str(tmp_path / "cosine.npz"))
    loaded = TargetModel.load(
        str(tmp_path / "cosine.npz"), expected_extractor=name, expected_dim=256
    )
    assert (loaded.metric, loaded.spread, loaded.margin) == ("cosine", 0.5, 0.8)
    np.testing.assert_allclose(loaded.distance(bystanders), model.distance(bystanders), atol=1e-6)
    paper = TargetModel.calibrate(target, extractor=name)
    paper.save(str(tmp_path / "paper.npz"))
    assert TargetModel.load(str(tmp_path / "paper.npz")).metric == "paper"


def _observation(feature, x):
    instance = PersonInstance(mask=np.ones((2, 2), bool), box=(x, 0.0, x + 2.0, 2.0), score=1.0)
    return PersonObservation(
        instance, np.asarray(feature, np.float32), None, np.array([0.0, 0.0, 2.0])
    )


def test_target_state_learns_the_bystander_beside_the_target(features):
    target, bystanders, name = features
    with pytest.raises(ValueError, match="adapt"):
        TargetState(name, 256, adapt=True, metric="cosine")
    # a spread wide enough for another camera lets the bystander (d ~0.8 here) in until it is seen
    state = TargetState(name, 256, metric="cosine", metric_params={"spread": 0.9, "margin": 0.7})
    state.start_calibration()
    for i, feature in enumerate(target[:8]):
        state.step(
            FrameResult(float(i), [_observation(feature, 10.0)], None, None, {}), None, float(i)
        )
    outcome = state.finish_calibration()
    assert outcome.model is not None and state.model.threshold == pytest.approx(0.9)
    d_bystander = float(state.model.distance(bystanders[1])[0])
    assert d_bystander < 0.9
    persons = [_observation(target[8], 10.0), _observation(bystanders[1], 50.0)]
    update = state.step(FrameResult(9.0, persons, None, None, {}), None, 9.0)
    assert update.target_index == 0
    assert state.model.threshold == pytest.approx(
        max(0.7 * d_bystander, state.model.mu_d + 2 * state.model.sigma_d)
    )
    alone = state.step(
        FrameResult(10.0, [_observation(bystanders[1], 50.0)], None, None, {}), None, 10.0
    )
    assert alone.target_index is None  # the bystander alone is not taken for the target
