"""AdaptiveIdentifier: clear-frame updates only, distractor guard, lambda bounds, reset,
discriminator against a look-alike, and a drifting target kept only with adaptation."""
import numpy as np
import pytest

from followme.core.target.adaptation import AdaptiveIdentifier
from followme.core.target.model import TargetModel

D = 16


def calibrated(seed=0, n=30):
    features = np.random.default_rng(seed).normal(size=(n, D))
    return TargetModel.calibrate(features, extractor="fake"), features


def at_ratio(model, direction, ratio):
    """mu + t * direction with d = ratio * lambda."""
    direction = np.asarray(direction, float)
    return model.mu + direction * (ratio * model.threshold
                                   / model.distance(model.mu + direction)[0])


def test_paper_behaviour_before_negatives_and_validation():
    model, features = calibrated()
    adapter = AdaptiveIdentifier(model, features)
    frame = np.stack([model.mu + 5.0, model.mu + 0.1])
    paper, ours = model.identify(frame), adapter.decide(frame)
    assert ours.index == paper.index == 1 and ours.threshold == paper.threshold
    np.testing.assert_allclose(ours.distances, paper.distances)
    for name, value in (("damping", 0.0), ("clear_margin", 1.0), ("max_position_error", 0.0),
                        ("distractor_memory", -1), ("distractor_radius", 0.5),
                        ("regularisation", 0.0), ("min_negatives", 0), ("relaxed_gate", 0.9),
                        ("buffer_size", 1.5), ("sigma_floor_ratio", 0.0),
                        ("sigma_floor_ratio", 1.5), ("min_change", -0.1)):
        with pytest.raises(ValueError, match=name):
            AdaptiveIdentifier(model, **{name: value})
    with pytest.raises(ValueError, match="lambda_bounds"):
        AdaptiveIdentifier(model, lambda_bounds=(1.1, 1.5))
    with pytest.raises(ValueError, match="calibration_features"):
        AdaptiveIdentifier(model, np.zeros((3, D + 1)))


def test_updates_only_on_clear_frames_and_reset_restores():
    model, features = calibrated()
    adapter = AdaptiveIdentifier(model, features, discriminative=False)
    target = model.mu + 0.05
    far = at_ratio(model, np.ones(D), 4.0)
    # ambiguous: a second candidate under lambda
    second = at_ratio(model, np.r_[1.0, np.zeros(D - 1)], 0.9)
    assert adapter.identify(np.stack([target, second])).index == 0
    assert adapter.model is model and adapter.updates == 0
    # Kalman prediction disagrees with the chosen person's position
    adapter.identify(np.stack([target, far]), predicted_position=[0.0, 0.0, 0.0],
                     positions=[[2.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    assert adapter.model is model
    # unambiguous but not under lambda by the margin: only the lambda statistics move
    assert adapter.identify(np.stack([at_ratio(model, np.ones(D), 0.97), far])).index == 0
    assert adapter.updates == 1 and np.array_equal(adapter.model.mu, model.mu)
    assert adapter.model.mu_d > model.mu_d and not adapter.discriminator.negatives
    # clear, position agrees -> mu takes a damped step toward the feature
    adapter.identify(np.stack([target, far]), predicted_position=[0.0, 0.0, 0.0],
                     positions=[[0.2, 0.0, 0.0], None])
    assert adapter.updates == 2 and len(adapter.discriminator.negatives) == 1
    np.testing.assert_allclose(adapter.model.mu, model.mu + 0.05 * (target - model.mu), rtol=1e-5)
    adapter.reset()
    assert adapter.model is model and adapter.updates == 0 and not adapter.distractors
    with pytest.raises(ValueError, match="positions"):
        adapter.identify(np.stack([target, far]), positions=[None])


def test_a_target_standing_still_does_not_shrink_the_model():
    # the same feature frame after frame (a person standing in front of the robot) must not
    # teach the model that the target never changes: sigma and sigma_d keep the calibrated floor
    model, features = calibrated()
    adapter = AdaptiveIdentifier(model, features, discriminative=False)
    still = model.mu + 0.05
    far = at_ratio(model, np.ones(D), 4.0)
    rng = np.random.default_rng(1)
    for _ in range(200):                                  # sensor noise only: near duplicates
        adapter.identify(np.stack([still + rng.normal(0.0, 0.01, D), far]))
    assert adapter.updates == 1                           # one update, then nothing new to learn
    assert np.all(adapter.model.sigma >= model.sigma - 1e-6)
    assert adapter.model.threshold >= 0.97 * model.threshold
    turned = at_ratio(model, np.r_[np.ones(D // 2), np.zeros(D - D // 2)], 0.9)   # the target turns
    assert adapter.identify(np.stack([turned, far])).index == 0
    # without the two guards the standing target collapses the model and its turn is rejected
    loose = AdaptiveIdentifier(model, features, discriminative=False, sigma_floor_ratio=0.3,
                               min_change=0.0)
    for _ in range(200):
        loose.identify(np.stack([still, far]))
    assert np.median(loose.model.sigma / model.sigma) < 0.5
    assert loose.identify(np.stack([turned, far])).index is None


def test_refuses_update_toward_a_remembered_distractor():
    model, features = calibrated()
    adapter = AdaptiveIdentifier(model, features, damping=0.3, discriminative=False)
    rng = np.random.default_rng(1)
    distractor = at_ratio(model, rng.normal(size=D), 1.3)   # > lambda, within distractor_radius 1.5

    def typical(current, direction):
        """A target feature along ``direction`` at the typical distance mu_d
        (lambda only tightens)."""
        return at_ratio(current, direction, current.mu_d / current.threshold)

    assert adapter.identify(np.stack([typical(model, rng.normal(size=D)), distractor])).index == 0
    assert len(adapter.distractors) == 1 and adapter.updates == 1
    before = adapter.model
    toward = typical(before, distractor - before.mu)
    assert adapter.identify(np.stack([toward, distractor])).index == 0
    assert adapter.model is before and adapter.refused == 1
    away = typical(before, before.mu - distractor)
    adapter.identify(np.stack([away, distractor]))
    assert adapter.updates == 2 and adapter.model is not before


def test_lambda_stays_in_bounds():
    model, features = calibrated()
    rng = np.random.default_rng(2)
    low, high = 0.9, 1.1
    for spread in (0.0, 1.0):      # identical samples pull lambda down, scattered ones push it up
        adapter = AdaptiveIdentifier(model, features, damping=0.5, lambda_bounds=(low, high),
                                     discriminative=False, min_change=0.0)
        for _ in range(60):
            x = model.mu + spread * rng.normal(size=D) * model.sigma * 0.9
            adapter.identify(np.stack([x, model.mu + 50.0]))
            assert (low * model.threshold - 1e-9 <= adapter.model.threshold
                    <= high * model.threshold + 1e-9)
        assert adapter.updates > 10


def test_discriminator_rejects_a_look_alike_the_distance_accepts():
    model, features = calibrated()
    rng = np.random.default_rng(3)

    def look_alike(shift):
        x = rng.normal(size=D)
        x[0] += shift
        return x

    adapter = AdaptiveIdentifier(model, features)
    for _ in range(40):    # clear frames: the target with a farther member of the look-alike family
        frame = np.stack([rng.normal(size=D), look_alike(rng.uniform(5.0, 6.0))])
        adapter.identify(frame)
    assert adapter.discriminator_active
    tests = [look_alike(4.0) for _ in range(30)]   # d below lambda about half the time
    paper_follows = sum(model.identify(x[None]).index == 0 for x in tests)
    ours_follows = sum(adapter.decide(x[None]).index == 0 for x in tests)
    assert paper_follows >= 10 and ours_follows <= 4
    targets = [rng.normal(size=D) for _ in range(30)]
    assert sum(adapter.decide(np.stack([t, look_alike(4.0)])).index == 0 for t in targets) >= 27


@pytest.mark.parametrize("discriminative", [False, True])
def test_drifting_target_is_lost_without_adaptation_and_kept_with_it(discriminative):
    model, features = calibrated()
    rng = np.random.default_rng(4)
    adapter = AdaptiveIdentifier(model, features, discriminative=discriminative)
    around = rng.normal(size=(2, D)) * 2.5   # two other people, in directions other than the drift
    paper_hits = ours_hits = 0
    steps = 300
    for step in range(steps):
        target = rng.normal(size=D) + 3.0 * step / steps
        others = rng.normal(size=(2, D)) + around
        frame = np.vstack([target, others])
        if step >= steps - 50:
            paper_hits += model.identify(frame).index == 0
            ours_hits += adapter.identify(frame).index == 0
        else:
            adapter.identify(frame)
    assert paper_hits <= 5 and ours_hits >= 45
