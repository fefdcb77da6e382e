"""TargetModel: split, hand-computed calibration maths, sigma guard, identification,
collector, profiles."""
import math
import os
import zipfile

import numpy as np
import pytest

from followme.core.target import model as target_model
from followme.core.target import profile_file
from followme.core.target.model import (
    CalibrationCollector,
    CalibrationError,
    ProfileError,
    TargetModel,
    guard_sigma,
    minimum_samples,
    split_indices,
)

S3 = math.sqrt(3.0)

# Six 3-d samples. split_indices(6) puts 0, 2, 3, 5 in the calibration set
# and 1, 4 in the threshold set.
# Calibration rows: mu = (1, 2, 12); deviations (-1, 1, -1, 1), (-1, -1, 1, 1), (-2, -2, 2, 2)
# -> sample variances 4/3, 4/3, 16/3 -> sigma = (2/sqrt3, 2/sqrt3, 4/sqrt3).
# Threshold rows: (1, 2, 12) is mu -> d = 0; (3, 2, 12) -> z = (sqrt3, 0, 0) -> d = sqrt(3/3) = 1.
# mu_d = 0.5, sigma_d = sqrt((0.25 + 0.25) / 1) = sqrt(0.5), lambda = 0.5 + 2 sqrt(0.5).
HAND = np.array([[0, 1, 10], [1, 2, 12], [2, 1, 10], [0, 3, 14], [3, 2, 12], [2, 3, 14]],
                dtype=float)
HAND_LAMBDA = 0.5 + 2.0 * math.sqrt(0.5)


def hand_model(**kwargs):
    params = dict(sigma_shrinkage=0.0, sigma_floor=0.0, created=123.0)
    params.update(kwargs)
    return TargetModel.calibrate(HAND, **params)


def random_model(dim=8, n=30, seed=0, **kwargs):
    return TargetModel.calibrate(np.random.default_rng(seed).normal(size=(n, dim)), **kwargs)


def test_split_is_interleaved_and_deterministic():
    cal, thr = split_indices(6)
    assert cal.tolist() == [0, 2, 3, 5] and thr.tolist() == [1, 4]
    cal, thr = split_indices(5)
    assert cal.tolist() == [0, 2, 4] and thr.tolist() == [1, 3]
    assert split_indices(9)[1].tolist() == [1, 4, 7]
    for n in range(5, 201):
        cal, thr = split_indices(n)
        assert len(cal) == int(round(2 * n / 3)) and len(cal) + len(thr) == n
        assert sorted(cal.tolist() + thr.tolist()) == list(range(n))
        assert thr.min() <= n // 3 and thr.max() >= n - n // 3 - 1  # spans the whole sequence
        assert np.diff(thr).max() <= 4


def test_minimum_samples():
    assert minimum_samples() == 5
    assert minimum_samples(2 / 3, min_per_part=3) == 8
    assert minimum_samples(0.5) == 4
    with pytest.raises(ValueError, match="split"):
        minimum_samples(1.0)
    with pytest.raises(ValueError, match="min_per_part"):
        minimum_samples(0.5, min_per_part=1)


def test_calibration_matches_hand_computation():
    model = hand_model()
    np.testing.assert_allclose(model.mu, [1, 2, 12], rtol=1e-6)
    np.testing.assert_allclose(model.sigma, [2 / S3, 2 / S3, 4 / S3], rtol=1e-6)
    assert model.mu_d == pytest.approx(0.5)
    assert model.sigma_d == pytest.approx(math.sqrt(0.5))
    assert model.threshold == pytest.approx(HAND_LAMBDA)
    assert (model.k, model.n_calibration, model.n_threshold, model.dim) == (2.0, 4, 2, 3)
    assert model.created == 123.0 and model.extractor_name == "mobilenetv2_imagenet"
    assert model.with_k(1.0).threshold == pytest.approx(0.5 + math.sqrt(0.5))


def test_distance_formula():
    model = hand_model()
    # z = (sqrt3, 0, 0) -> 1; z = (0, 0, sqrt3) -> 1; z = (sqrt3, sqrt3, sqrt3) -> sqrt3;
    # z = (2 sqrt3, 0, 0) -> 2
    x = np.array([[3, 2, 12], [1, 2, 16], [3, 4, 16], [5, 2, 12]], dtype=float)
    np.testing.assert_allclose(model.distance(x), [1, 1, S3, 2], rtol=1e-6)
    assert model.distance(np.array([1.0, 2.0, 12.0])).shape == (1,)
    with pytest.raises(ValueError, match="features"):
        model.distance(np.zeros((2, 4)))


def test_identify_picks_least_distance_under_lambda():
    model = hand_model()
    result = model.identify(np.array([[5, 2, 12], [3, 4, 16]], dtype=float))
    assert result.index == 1 and result.best == 1
    np.testing.assert_allclose(result.distances, [2, S3], rtol=1e-6)
    assert result.threshold == pytest.approx(HAND_LAMBDA)
    assert result.margin == pytest.approx(HAND_LAMBDA - S3, rel=1e-5)
    rejected = model.identify(np.array([[5, 2, 12]], dtype=float))
    assert rejected.index is None and rejected.best == 0 and rejected.margin < 0
    empty = model.identify(np.zeros((0, 3)))
    assert empty.index is None and empty.best is None and empty.distances.shape == (0,)
    assert model.confidence(0.5) == pytest.approx(0.5)
    assert model.confidence(HAND_LAMBDA) == pytest.approx(0.02275, abs=1e-4)


def test_guard_sigma_hand_values():
    # pooled RMS sigma = sqrt((0 + 1 + 1 + 2) / 4) = 1
    raw = np.array([0.0, 1.0, 1.0, math.sqrt(2.0)])
    np.testing.assert_allclose(guard_sigma(raw, shrinkage=0.2, floor=0.0),
                               [math.sqrt(0.2), 1, 1, math.sqrt(1.8)])  # sqrt(0.8 raw^2 + 0.2)
    np.testing.assert_allclose(guard_sigma(raw, shrinkage=0.0, floor=0.5),
                               [0.5, 1, 1, math.sqrt(2)])
    np.testing.assert_allclose(guard_sigma(raw, shrinkage=0.2, floor=0.5),
                               [0.5, 1, 1, math.sqrt(1.8)])
    with pytest.raises(ValueError, match="sigma_shrinkage"):
        guard_sigma(raw, shrinkage=1.5)
    with pytest.raises(CalibrationError, match="do not vary"):
        guard_sigma(np.zeros(4))


def test_sigma_guard_stops_a_quiet_dimension_dominating():
    rng = np.random.default_rng(1)
    features = rng.normal(size=(60, 20))
    features[:, 0] = 5.0 + 1e-6 * rng.normal(size=60)  # barely varies during calibration
    sample = rng.normal(size=20)
    sample[0] = 5.0 + 1e-3  # a tiny, harmless change on that dimension
    unguarded = TargetModel.calibrate(features, sigma_shrinkage=0.0, sigma_floor=0.0)
    guarded = TargetModel.calibrate(features)
    assert unguarded.distance(sample)[0] > 100
    assert guarded.distance(sample)[0] < 2.0
    assert guarded.identify(sample[None]).index == 0
    assert guarded.sigma[0] >= math.sqrt(0.2) * 0.8


def test_calibration_errors():
    with pytest.raises(CalibrationError, match=">= 5 samples"):
        TargetModel.calibrate(np.random.default_rng(0).normal(size=(4, 3)))
    TargetModel.calibrate(np.random.default_rng(0).normal(size=(5, 3)))
    with pytest.raises(CalibrationError, match="do not vary"):
        TargetModel.calibrate(np.ones((10, 3)))
    with pytest.raises(ValueError, match="features"):
        TargetModel.calibrate(np.full((10, 3), np.nan))
    with pytest.raises(ValueError, match="split"):
        TargetModel.calibrate(HAND, split=0.0)


def test_model_is_immutable():
    model = hand_model()
    with pytest.raises(ValueError):
        model.mu[0] = 7.0
    with pytest.raises(ValueError, match="sigma"):
        TargetModel(mu=np.zeros(2), sigma=np.array([1.0, 0.0]), threshold=1, mu_d=1, sigma_d=0, k=2,
                    extractor_name="x", n_calibration=3, n_threshold=2, created=0,
                    sigma_shrinkage=0, sigma_floor=0)


class CountingExtractor:
    """A stand-in extractor: the feature of a crop is its mean colour."""

    name = "fake"
    dim = 3

    def __init__(self):
        self.calls = 0

    def extract(self, crops):
        self.calls += 1
        return np.stack([c.reshape(-1, 3).mean(axis=0) for c in crops]).astype(np.float32)


def test_collector_skips_and_counts_frames():
    rng = np.random.default_rng(2)
    collector = CalibrationCollector(extractor_name="onnx")
    frames = [np.zeros((0, 4)), rng.normal(size=(1, 4)), rng.normal(size=(3, 4)),
              rng.normal(size=(1, 4)), np.zeros((0, 4)), rng.normal(size=(2, 4))]
    assert [collector.add_frame(f) for f in frames] == [False, True, False, True, False, False]
    assert (collector.used, collector.skipped_none, collector.skipped_many) == (2, 2, 2)
    assert not collector.ready
    with pytest.raises(CalibrationError,
                       match="2 frames used, 2 skipped with no person, 2 skipped with several"):
        collector.build()
    for _ in range(3):
        collector.add_frame([rng.normal(size=4)])
    model = collector.build(k=3.0)
    assert collector.ready and model.extractor_name == "onnx" and model.k == 3.0
    assert (model.n_calibration, model.n_threshold) == (3, 2)
    np.testing.assert_allclose(model.mu, collector.features[[0, 2, 4]].mean(axis=0), rtol=1e-5)
    with pytest.raises(ValueError, match="crops_or_features"):
        collector.add_frame(rng.normal(size=4))
    with pytest.raises(ValueError, match="crops_or_features"):
        collector.add_frame([rng.normal(size=5)])


def test_collector_extracts_only_single_person_frames():
    extractor = CountingExtractor()
    collector = CalibrationCollector(extractor)
    crop = np.full((8, 4, 3), 10, np.uint8)
    assert (collector.add_frame([crop]) and not collector.add_frame([crop, crop])
            and not collector.add_frame([]))
    assert extractor.calls == 1 and collector.extractor_name == "fake"
    np.testing.assert_allclose(collector.features, [[10, 10, 10]])


def test_profile_round_trip(tmp_path):
    model = random_model(dim=16, created=1.7e9)
    path = tmp_path / "target.npz"
    model.save(str(path))
    loaded = TargetModel.load(str(path), expected_extractor="mobilenetv2_imagenet", expected_dim=16)
    for field in ("threshold", "mu_d", "sigma_d", "k", "extractor_name", "n_calibration",
                  "n_threshold", "created", "sigma_shrinkage", "sigma_floor", "dim"):
        assert getattr(loaded, field) == getattr(model, field), field
    np.testing.assert_array_equal(loaded.mu, model.mu)
    np.testing.assert_array_equal(loaded.sigma, model.sigma)
    assert set(np.load(str(path)).files) >= {"format_version", "mu", "sigma", "threshold",
                                             "extractor_name", "dim"}
    assert os.listdir(tmp_path) == ["target.npz"]  # no temp file left


def test_failed_save_keeps_the_original(tmp_path, monkeypatch):
    path = str(tmp_path / "target.npz")
    original = random_model(seed=0)
    original.save(path)

    def half_write(stream, **arrays):
        stream.write(b"PK\x03\x04 partial")
        raise OSError("disk full")

    monkeypatch.setattr(target_model.np, "savez", half_write)
    with pytest.raises(OSError, match="disk full"):
        random_model(seed=1).save(path)
    monkeypatch.undo()
    monkeypatch.setattr(target_model.os, "replace",
                        lambda *a: (_ for _ in ()).throw(OSError("rename failed")))
    with pytest.raises(OSError, match="rename failed"):
        random_model(seed=2).save(path)
    monkeypatch.undo()
    assert os.listdir(tmp_path) == ["target.npz"]
    np.testing.assert_array_equal(TargetModel.load(path).mu, original.mu)


def _arrays(path):
    with np.load(path) as data:
        return {key: data[key] for key in data.files}


@pytest.mark.parametrize("damage, message", [
    ("garbage", "corrupt"), ("truncated", "corrupt"), ("missing_key", "lacks sigma"),
    ("newer", "format version 99"), ("bad_sigma", "invalid values"), ("dim_lie", "says D=9"),
    ("absent", "does not exist")])
def test_bad_profiles_raise_profile_error(tmp_path, damage, message):
    model = random_model()
    path = str(tmp_path / "target.npz")
    model.save(path)
    arrays = _arrays(path)
    if damage == "garbage":
        with open(path, "wb") as f:
            f.write(os.urandom(300))
    elif damage == "truncated":
        data = open(path, "rb").read()
        with open(path, "wb") as f:
            f.write(data[: len(data) // 2])
    elif damage == "absent":
        os.remove(path)
    else:
        if damage == "missing_key":
            del arrays["sigma"]
        elif damage == "newer":
            arrays["format_version"] = np.asarray(99)
        elif damage == "bad_sigma":
            arrays["sigma"] = -arrays["sigma"]
        elif damage == "dim_lie":
            arrays["dim"] = np.asarray(9)
        np.savez(path, **arrays)
    with pytest.raises(ProfileError, match=message) as info:
        TargetModel.load(path)
    assert path in str(info.value)


def test_profile_of_another_extractor_or_dim(tmp_path):
    path = str(tmp_path / "target.npz")
    random_model(dim=8, extractor="resnet50_ibn").save(path)
    with pytest.raises(ProfileError, match="'resnet50_ibn'.*'mobilenetv2_imagenet'"):
        TargetModel.load(path, expected_extractor="mobilenetv2_imagenet")
    with pytest.raises(ProfileError, match="D=8.*D=256"):
        TargetModel.load(path, expected_extractor="resnet50_ibn", expected_dim=256)
    assert zipfile.is_zipfile(path)


def _resaved(path, **changes):
    arrays = _arrays(path)
    arrays.update(changes)
    np.savez(path, **arrays)


@pytest.mark.parametrize("damage, message", [
    # issue 18 #6: a .npy (np.load gives an array, not an NpzFile: an AttributeError came through)
    ("npy", "holds one ndarray, not the arrays of a profile"),
    ("pickle", "corrupt"),
    ("mu_strings", "mu must be of dtype kind 'f'"),
    ("mu_complex", "mu must be of dtype kind 'f'"),
    ("mu_matrix", "mu must be a vector"),
    ("mu_nan", "mu must be a non-empty finite 1-d vector"),
    ("sigma_inf", "sigma must be a non-empty finite 1-d vector"),
    ("threshold_vector", "threshold must be a scalar"),
    ("threshold_string", "threshold must be of dtype kind"),
    ("threshold_nan", "threshold must be finite"),
    ("name_number", "extractor_name must be of dtype kind 'U'"),
    ("negative_count", "n_calibration must be >= 0"),
    ("version_float", "format_version must be of dtype kind 'iu'"),
    ("directory", "not a regular file"),
    ("fifo", "not a regular file"),
    ("too_large", "bytes; a profile is at most"),
    ("bomb", "unpacks to"),
    ("zip_of_text", "lacks"),
])
def test_any_bad_profile_file_is_a_profile_error(tmp_path, damage, message):
    path = str(tmp_path / "target.npz")
    random_model().save(path)
    mu = _arrays(path)["mu"]
    if damage == "npy":
        os.remove(path)
        np.save(path + ".npy", mu)
        os.rename(path + ".npy", path)
    elif damage == "pickle":
        import pickle
        with open(path, "wb") as f:
            pickle.dump({"mu": mu}, f)
    elif damage == "directory":
        os.remove(path)
        os.mkdir(path)
    elif damage == "fifo":
        os.remove(path)
        os.mkfifo(path)        # np.load would block forever in open() waiting for a writer
    elif damage == "too_large":
        with open(path, "ab") as f:
            f.truncate(profile_file.MAX_PROFILE_BYTES + 1)
    elif damage == "bomb":
        os.remove(path)
        with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
            for key in target_model._PROFILE_KEYS:
                z.writestr(key + ".npy",
                           b"\0" * (profile_file.MAX_PROFILE_BYTES + 1 if key == "mu" else 10))
    elif damage == "zip_of_text":
        os.remove(path)
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("readme.txt", "hello")
    else:
        changes = {
            "mu_strings": dict(mu=np.array(["a"] * mu.size)),
            "mu_complex": dict(mu=mu.astype(np.complex64)),
            "mu_matrix": dict(mu=mu.reshape(2, -1)),
            "mu_nan": dict(mu=np.where(np.arange(mu.size) == 3, np.nan, mu).astype(np.float32)),
            "sigma_inf": dict(sigma=np.full(mu.size, np.inf, np.float32)),
            "threshold_vector": dict(threshold=np.ones(3)),
            "threshold_string": dict(threshold=np.asarray("1.5")),
            "threshold_nan": dict(threshold=np.asarray(np.nan)),
            "name_number": dict(extractor_name=np.asarray(7)),
            "negative_count": dict(n_calibration=np.asarray(-3)),
            "version_float": dict(format_version=np.asarray(1.0)),
        }[damage]
        _resaved(path, **changes)
    with pytest.raises(ProfileError, match=message) as info:
        TargetModel.load(path)
    assert path in str(info.value)


def test_a_path_that_is_not_a_path_is_a_profile_error():
    with pytest.raises(ProfileError, match="must be a path"):
        TargetModel.load(None)


@pytest.mark.parametrize("samples, duration, expected", [
    (0, 0.0, (60, None)), (8, 0.0, (8, None)), (8, 5.0, (8, None)), (0, 20.0, (0, 20.0)),
    (0, 60.0, (0, 60.0))])
def test_calibration_requests(samples, duration, expected):
    assert target_model.calibration_request(samples, duration, 60, timeout=60.0) == expected


@pytest.mark.parametrize("samples, duration, message", [
    (0, 1e30, r"duration 1e\+30 s is longer than the calibration timeout \(60 s"),   # issue 18 #7
    (0, 60.5, "longer than the calibration timeout"),
    (0, math.nan, "duration must be a finite number"),
    (0, math.inf, "duration must be a finite number"),
    (0, -1.0, "duration must be a finite number of seconds >= 0"),
    (4294967295, 0.0, "samples must be 0 .* or up to 10000"), (-1, 0.0, "samples must be"),
])
def test_unbounded_calibration_requests_are_refused(samples, duration, message):
    with pytest.raises(ValueError, match=message):
        target_model.calibration_request(samples, duration, 60, timeout=60.0)
