"""The target's appearance model: calibration, distance, identification and the saved profile.

Calibration (FollowMe, Rollo et al.): N Re-ID feature vectors of the target alone are split
deterministically into a person-calibration set (2/3) and a threshold set (1/3). The first gives
the per-dimension mean ``mu`` and standard deviation ``sigma``; the distance of a feature x is

    d(x) = sqrt(mean_j(((x_j - mu_j) / sigma_j) ** 2))

The distances of the threshold set give ``mu_d``, ``sigma_d`` and the acceptance threshold
``lambda = mu_d + k * sigma_d`` (k = 2). Identification picks the candidate of least distance
and accepts it when that distance is <= lambda.

Split: the threshold samples are spread evenly through the sequence (indices
``((2j + 1) * N) // (2 * N_thr)``), not the last third. Consecutive frames are strongly
correlated and the person turns or moves during calibration, so a "first 2/3 / last 1/3" split
would measure lambda on poses the statistics never saw (or vice versa); interleaving makes both
sets span the whole calibration. The price is that a threshold frame's neighbours are in the
calibration set, so lambda is slightly optimistic; the k * sigma_d margin absorbs that.

Sigma guard: with 5-200 samples of a 256-1280-d feature, some dimensions barely vary and a raw
sigma near 0 would let them dominate d. ``sigma`` is shrunk toward the pooled (RMS) sigma ``s``
of all dimensions and then floored::

    sigma_j = max(sqrt((1 - a) * raw_j ** 2 + a * s ** 2), f * s)

with ``a = sigma_shrinkage`` (default 0.2, so no sigma_j falls below sqrt(a) * s ~= 0.45 s) and
``f = sigma_floor`` (default 0.05, the guard left when shrinkage is turned off). Raw sigmas use
the sample standard deviation (ddof = 1), as do mu_d / sigma_d.

Metric: the above is ``metric="paper"``; ``metric="cosine"`` (:mod:`followme.core.target.metric`):
d = cosine distance to the nearest calibration ``views``, lambda between the target's spread and
the nearest negative (:meth:`TargetModel.with_negatives`); mu / sigma are kept but not used in d.
"""
import contextlib
import dataclasses
import logging
import math
import os
import tempfile
import time
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from followme.core.target import metric as metrics
from followme.core.target.profile_file import InvalidField, NotAProfile, read_profile_file

log = logging.getLogger(__name__)

FORMAT_VERSION = 1
DEFAULT_EXTRACTOR = "mobilenetv2_imagenet"
_PROFILE_KEYS = ("format_version", "mu", "sigma", "threshold", "mu_d", "sigma_d", "k",
                 "extractor_name", "dim", "n_calibration", "n_threshold", "created",
                 "sigma_shrinkage", "sigma_floor")
#: members of profiles with another metric than the paper's (older profiles lack them: paper)
_METRIC_KEYS = ("metric", "views", "spread", "margin")


class CalibrationError(ValueError):
    """Calibration impossible: too few usable samples, or samples that do not vary at all."""


class ProfileError(ValueError):
    """A saved profile cannot be used: missing, corrupt, truncated,
    or made for another extractor."""


def _check_split(split: float, min_per_part: int) -> None:
    if not 0.0 < float(split) < 1.0:
        raise ValueError(f"split must be in (0, 1), got {split!r}")
    if int(min_per_part) < 2:
        raise ValueError("min_per_part must be >= 2 (a standard deviation needs 2), "
                         f"got {min_per_part!r}")


def split_indices(n: int, split: float = 2.0 / 3.0) -> Tuple[np.ndarray, np.ndarray]:
    """(calibration indices, threshold indices) of ``n`` samples: round(n * split) calibrate, the
    rest, evenly spread through the sequence, set the threshold (see the module docstring)."""
    _check_split(split, 2)
    n_calibration = int(math.floor(n * float(split) + 0.5))
    n_threshold = n - n_calibration
    threshold = np.array([((2 * j + 1) * n) // (2 * n_threshold) for j in range(n_threshold)],
                         dtype=int)
    calibration = np.setdiff1d(np.arange(n), threshold)
    return calibration, threshold


def minimum_samples(split: float = 2.0 / 3.0, min_per_part: int = 2) -> int:
    """The fewest samples whose :func:`split_indices` puts >= ``min_per_part`` in each set."""
    _check_split(split, min_per_part)
    n = 2 * int(min_per_part)
    while min(len(part) for part in split_indices(n, split)) < min_per_part:
        n += 1
    return n


def guard_sigma(raw: np.ndarray, shrinkage: float = 0.2, floor: float = 0.05) -> np.ndarray:
    """Per-dimension sigmas shrunk toward their pooled RMS value and floored (module docstring)."""
    if not 0.0 <= float(shrinkage) <= 1.0:
        raise ValueError(f"sigma_shrinkage must be in [0, 1], got {shrinkage!r}")
    if not 0.0 <= float(floor) <= 1.0:
        raise ValueError(f"sigma_floor must be in [0, 1], got {floor!r}")
    raw = np.asarray(raw, dtype=np.float64)
    pooled = math.sqrt(float(np.mean(raw ** 2)))
    if not pooled > 0.0:
        raise CalibrationError("the calibration features do not vary at all (frozen camera or a "
                               "constant extractor?); cannot estimate sigma")
    shrunk = np.sqrt((1.0 - shrinkage) * raw ** 2 + shrinkage * pooled ** 2)
    sigma = np.maximum(shrunk, floor * pooled)
    # no floor and no shrinkage: a constant dimension still must not divide by 0
    if floor * pooled == 0.0:
        sigma = np.maximum(sigma, np.finfo(np.float32).tiny)
    return sigma


@dataclass(frozen=True)
class Identification:
    """The outcome of :meth:`TargetModel.identify` for one frame's candidates.

    ``index``: the target among the candidates, or None; ``best``: the least-distance candidate
    even when rejected (None when there are no candidates); ``distances``: d of every candidate;
    ``margin``: threshold - d(best) (> 0 means accepted); ``confidence``: the one-sided
    probability that the target's own distance exceeds d(best), under a normal model of the
    threshold-set distances (0.5 at mu_d, ~0.023 at lambda when k = 2).
    """

    index: Optional[int]
    best: Optional[int]
    distances: np.ndarray
    threshold: float
    margin: Optional[float]
    confidence: Optional[float]


@dataclass(frozen=True)
class TargetModel:
    """The calibrated target: per-dimension ``mu`` / ``sigma`` and the threshold ``lambda``.

    Build with :meth:`calibrate` (or :meth:`load`); immutable, arrays are read-only float32.
    """

    mu: np.ndarray
    sigma: np.ndarray
    threshold: float
    mu_d: float
    sigma_d: float
    k: float
    extractor_name: str
    n_calibration: int
    n_threshold: int
    created: float
    sigma_shrinkage: float
    sigma_floor: float
    metric: str = "paper"
    views: Optional[np.ndarray] = None          # cosine: [M, D] unit calibration views
    spread: float = metrics.DEFAULT_SPREAD      # cosine: how far new views of a person reach
    margin: float = metrics.DEFAULT_MARGIN      # cosine: lambda at margin x the nearest negative
    nearest_negative: float = math.inf          # cosine: d of the nearest known non-target

    def __post_init__(self):
        for name in ("mu", "sigma"):
            value = np.array(getattr(self, name), dtype=np.float32)
            if value.ndim != 1 or value.size == 0 or not np.all(np.isfinite(value)):
                raise ValueError(f"{name} must be a non-empty finite 1-d vector, "
                                 f"got shape {value.shape}")
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        if self.sigma.shape != self.mu.shape or not np.all(self.sigma > 0):
            raise ValueError(f"sigma must be > 0 with mu's shape {self.mu.shape}, "
                             f"got {self.sigma.shape}")
        for name in ("threshold", "mu_d", "sigma_d", "k", "created", "sigma_shrinkage",
                     "sigma_floor"):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value!r}")
            object.__setattr__(self, name, value)
        if self.sigma_d < 0:
            raise ValueError(f"sigma_d must be >= 0, got {self.sigma_d!r}")
        for name in ("n_calibration", "n_threshold"):
            object.__setattr__(self, name, int(getattr(self, name)))
        if not isinstance(self.extractor_name, str) or not self.extractor_name:
            raise ValueError("extractor_name must be a non-empty string, "
                             f"got {self.extractor_name!r}")
        metrics.check_metric(self.metric)
        if self.metric == "cosine":
            metrics.check_cosine_params(self.spread, self.margin)
            views = np.array(self.views, dtype=np.float32).reshape(-1, self.mu.shape[0]) \
                if self.views is not None else np.zeros((0, 0), np.float32)
            if views.shape[0] == 0 or not np.all(np.isfinite(views)):
                raise ValueError("the cosine metric needs finite calibration views [M, D]")
            views.setflags(write=False)
            object.__setattr__(self, "views", views)

    @property
    def dim(self) -> int:
        """D, the feature dimension."""
        return int(self.mu.shape[0])

    @classmethod
    def calibrate(cls, features: np.ndarray, k: float = 2.0, split: float = 2.0 / 3.0,
                  extractor: str = DEFAULT_EXTRACTOR, sigma_shrinkage: float = 0.2,
                  sigma_floor: float = 0.05, min_per_part: int = 2,
                  created: Optional[float] = None, metric: str = "paper",
                  spread: float = metrics.DEFAULT_SPREAD,
                  margin: float = metrics.DEFAULT_MARGIN) -> "TargetModel":
        """Calibrate from ``features`` [N, D] of the target alone (N >= :func:`minimum_samples`);
        ``metric`` "paper" or "cosine" (with its ``spread`` and ``margin``, module docstring)."""
        metrics.check_metric(metric)
        features = np.asarray(features, dtype=np.float64)
        if features.ndim != 2 or features.shape[1] == 0 or not np.all(np.isfinite(features)):
            raise ValueError(f"features must be a finite [N, D] array, got shape {features.shape}")
        if not math.isfinite(float(k)):
            raise ValueError(f"k must be finite, got {k!r}")
        _check_split(split, min_per_part)
        calibration, threshold_set = split_indices(len(features), split)
        if min(len(calibration), len(threshold_set)) < min_per_part:
            raise CalibrationError(
                f"too few calibration samples: {len(features)} give {len(calibration)} for "
                f"mu/sigma and {len(threshold_set)} for the threshold; need >= {min_per_part} in "
                f"each, i.e. >= {minimum_samples(split, min_per_part)} samples of the target alone")
        reference = features[calibration]
        mu = reference.mean(axis=0)
        sigma = guard_sigma(reference.std(axis=0, ddof=1), sigma_shrinkage, sigma_floor)
        views = None
        if metric == "cosine":
            metrics.check_cosine_params(spread, margin)
            views = metrics.unit_rows(reference)
            d = metrics.nearest_view_distance(features[threshold_set], views)
        else:
            d = np.sqrt(np.mean(((features[threshold_set] - mu) / sigma) ** 2, axis=1))
        mu_d, sigma_d = float(d.mean()), float(d.std(ddof=1))
        threshold = mu_d + float(k) * sigma_d
        if metric == "cosine":
            threshold = metrics.cosine_threshold(threshold, spread, margin)
        model = cls(mu=mu, sigma=sigma, threshold=threshold, mu_d=mu_d, sigma_d=sigma_d,
                    k=float(k), extractor_name=str(extractor), n_calibration=len(calibration),
                    n_threshold=len(threshold_set),
                    created=time.time() if created is None else created,
                    sigma_shrinkage=sigma_shrinkage, sigma_floor=sigma_floor, metric=metric,
                    views=views, spread=float(spread), margin=float(margin))
        log.info("calibrated %s target model (%s metric): D=%d, %d + %d samples, mu_d=%.3f "
                 "sigma_d=%.3f lambda=%.3f", model.extractor_name, metric, model.dim,
                 model.n_calibration, model.n_threshold, mu_d, sigma_d, model.threshold)
        return model

    def _threshold(self, k: float, nearest_negative: float) -> float:
        lambda_cal = self.mu_d + float(k) * self.sigma_d
        if self.metric == "paper":
            return lambda_cal
        return metrics.cosine_threshold(lambda_cal, self.spread, self.margin, nearest_negative)

    def with_k(self, k: float) -> "TargetModel":
        """A copy with lambda = mu_d + k * sigma_d for another ``k`` (e.g. from dynamic_reconfigure;
        with the cosine metric the lowest lambda may go)."""
        return dataclasses.replace(self, k=float(k),
                                   threshold=self._threshold(k, self.nearest_negative))

    def with_negatives(self, distances: Sequence[float]) -> "TargetModel":
        """With the cosine metric, a copy that knows people at ``distances`` are not the target
        (lambda moves below the nearest, see :mod:`followme.core.target.metric`); the paper's model
        and an empty or non-finite ``distances`` give ``self``."""
        finite = [float(d) for d in distances if math.isfinite(float(d))]
        if self.metric == "paper" or not finite or min(finite) >= self.nearest_negative:
            return self
        nearest = min(finite)
        return dataclasses.replace(self, nearest_negative=nearest,
                                   threshold=self._threshold(self.k, nearest))

    def distance(self, features: np.ndarray) -> np.ndarray:
        """d(x) of every row of ``features`` ([N, D] or one [D] vector) -> float64 [N]."""
        x = np.asarray(features, dtype=np.float64)
        if x.ndim == 1:
            x = x[None, :]
        if x.ndim != 2 or x.shape[1] != self.dim:
            raise ValueError(f"features must be [N, {self.dim}] or [{self.dim}], got shape "
                             f"{np.shape(features)}")
        if self.metric == "cosine":
            return metrics.nearest_view_distance(x, self.views)
        return np.sqrt(np.mean(((x - self.mu) / self.sigma) ** 2, axis=1))

    def confidence(self, distance: float) -> float:
        """P(a target sample is farther than ``distance``) under N(mu_d, sigma_d)
        (see Identification)."""
        if self.sigma_d == 0.0:
            return 1.0 if distance <= self.mu_d else 0.0
        return 0.5 * math.erfc((distance - self.mu_d) / (self.sigma_d * math.sqrt(2.0)))

    def identify(self, features: np.ndarray) -> Identification:
        """The candidate (row of ``features`` [N, D]) of least distance if it is <= lambda,
        else None."""
        features = np.asarray(features)
        if features.ndim != 2:
            raise ValueError(f"features must be [N, {self.dim}], got shape {features.shape}")
        distances = self.distance(features)
        finite = np.where(np.isfinite(distances), distances, np.inf)
        if finite.size == 0 or not np.isfinite(finite.min()):
            return Identification(None, None, distances, self.threshold, None, None)
        best = int(np.argmin(finite))
        d_best = float(finite[best])
        index = best if d_best <= self.threshold else None
        return Identification(index, best, distances, self.threshold, self.threshold - d_best,
                              self.confidence(d_best))

    def save(self, path: str) -> None:
        """Write the profile to ``path`` (.npz) atomically: a temp file in the same folder,
        then rename."""
        path = os.fspath(path)
        arrays = {name: np.asarray(getattr(self, name)) for name in _PROFILE_KEYS
                  if name not in ("format_version", "dim")}
        if self.metric != "paper":
            arrays.update(metric=np.asarray(self.metric), views=self.views.reshape(-1),
                          spread=np.asarray(self.spread), margin=np.asarray(self.margin))
        arrays.update(format_version=np.asarray(FORMAT_VERSION), dim=np.asarray(self.dim))
        directory = os.path.dirname(os.path.abspath(path))
        fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp",
                                   dir=directory)
        try:
            with os.fdopen(fd, "wb") as stream:
                np.savez(stream, **arrays)
                stream.flush()
                os.fsync(stream.fileno())
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            raise
        log.info("saved %s target profile (D=%d) to %s", self.extractor_name, self.dim, path)

    @classmethod
    def load(cls, path: str, expected_extractor: Optional[str] = None,
             expected_dim: Optional[int] = None) -> "TargetModel":
        """Read a profile written by :meth:`save`; any problem is a :class:`ProfileError`
        naming ``path``.

        Whatever the file holds -- not a regular file, too large, a single ``.npy`` array, a
        truncated or corrupt zip, pickled objects, members of the wrong dtype or shape, NaN in
        ``mu`` / ``sigma`` -- the result is a model or a ProfileError, never another exception.
        """
        try:
            path = os.fspath(path)
        except TypeError:
            raise ProfileError(f"profile path must be a path, got {path!r}") from None
        try:
            values = read_profile_file(path, _PROFILE_KEYS, optional=_METRIC_KEYS)
        except FileNotFoundError as exc:
            raise ProfileError(f"profile {path!r} does not exist") from exc
        except NotAProfile as exc:
            raise ProfileError(f"profile {path!r} {exc}") from exc
        except InvalidField as exc:
            raise ProfileError(f"profile {path!r} holds invalid values: {exc}") from exc
        except Exception as exc:  # any reader failure (numpy, zipfile, zlib, OS): a bad profile
            raise ProfileError(f"profile {path!r} is corrupt or not a followme profile "
                               f"({type(exc).__name__}: {exc})") from exc
        version, dim = values.pop("format_version"), values.pop("dim")
        if version != FORMAT_VERSION:
            raise ProfileError(f"profile {path!r} has format version {version}; this followme "
                               f"reads version {FORMAT_VERSION}")
        try:
            model = cls(**values)
        except Exception as exc:  # the dataclass's own checks (finite, positive sigma, shapes, ...)
            raise ProfileError(f"profile {path!r} holds invalid values: {exc}") from exc
        if model.dim != dim:
            raise ProfileError(f"profile {path!r} says D={dim} but mu has {model.dim} values")
        if expected_extractor is not None and model.extractor_name != expected_extractor:
            raise ProfileError(f"profile {path!r} was made with extractor "
                               f"{model.extractor_name!r}, this node uses {expected_extractor!r}: "
                               "calibrate again")
        if expected_dim is not None and model.dim != int(expected_dim):
            raise ProfileError(f"profile {path!r} has D={model.dim}, the extractor gives "
                               f"D={expected_dim}: calibrate again")
        return model


#: The most frames one calibrate request may ask for.
MAX_CALIBRATION_SAMPLES = 10000


def calibration_request(samples: int, duration: float, default_samples: int,
                        timeout: float) -> Tuple[int, Optional[float]]:
    """``(frames, seconds)`` a calibrate request asks for: ``samples`` frames, or (``samples`` 0)
    for ``duration`` seconds (``seconds`` None when counting frames), or (both 0)
    ``default_samples`` frames. ValueError, saying what may be asked, for a duration that is not a
    finite number >= 0, longer than ``timeout`` (the node's bound on every calibrate call), or more
    than :data:`MAX_CALIBRATION_SAMPLES` frames: such a request is refused before anything starts.
    """
    if not isinstance(duration, (int, float)) or isinstance(duration, bool) \
            or not math.isfinite(duration) or duration < 0:
        raise ValueError(f"duration must be a finite number of seconds >= 0, got {duration!r}")
    if not isinstance(samples, int) or isinstance(samples, bool) \
            or not 0 <= samples <= MAX_CALIBRATION_SAMPLES:
        raise ValueError("samples must be 0 (use the duration) or up to "
                         f"{MAX_CALIBRATION_SAMPLES} frames, got {samples!r}")
    if samples:
        return samples, None
    if duration > timeout:
        raise ValueError(f"duration {duration:g} s is longer than the calibration timeout "
                         f"({timeout:g} s, ~calibration_timeout): "
                         "ask for less, or raise the parameter")
    return (0, float(duration)) if duration > 0 else (int(default_samples), None)


class CalibrationCollector:
    """Turns per-frame person crops (or features) into calibration samples for
    :class:`TargetModel`.

    Each :meth:`add_frame` gets everything detected in one frame: a frame with exactly one person
    is used (its crop goes through ``extractor``), a frame with none or several is skipped and
    counted in ``skipped_none`` / ``skipped_many``. Without an extractor, frames are feature
    arrays [n, D] and ``extractor_name`` names the features' origin.
    """

    def __init__(self, extractor=None, extractor_name: Optional[str] = None,
                 split: float = 2.0 / 3.0, min_per_part: int = 2):
        if extractor is None and not extractor_name:
            raise ValueError("give an extractor or an extractor_name")
        self.extractor = extractor
        self.extractor_name = extractor.name if extractor is not None else str(extractor_name)
        self.split = float(split)
        self.min_per_part = int(min_per_part)
        self.min_samples = minimum_samples(self.split, self.min_per_part)
        self.used = 0
        self.skipped_none = 0
        self.skipped_many = 0
        self._features: List[np.ndarray] = []

    def add_frame(self, crops_or_features: Sequence) -> bool:
        """Count one frame's persons; keep its feature when there is exactly one. True if kept."""
        items = crops_or_features
        if isinstance(items, np.ndarray) and items.ndim != (2 if self.extractor is None else 4):
            raise ValueError("crops_or_features must be a list of crops (with an extractor) or "
                             "an [n, D] feature array (without one), got an array of shape "
                             f"{items.shape}")
        if len(items) == 0:
            self.skipped_none += 1
            return False
        if len(items) > 1:
            self.skipped_many += 1
            return False
        if self.extractor is not None:
            feature = self.extractor.extract([items[0]])[0]
        else:
            feature = np.asarray(items[0], dtype=np.float32).reshape(-1)
        if self._features and feature.shape != self._features[0].shape:
            raise ValueError(f"crops_or_features: a {feature.shape[0]}-d feature after "
                             f"{self._features[0].shape[0]}-d ones")
        self._features.append(feature)
        self.used += 1
        return True

    @property
    def features(self) -> np.ndarray:
        """The kept features, [used, D] (shape (0, 0) before the first)."""
        return np.stack(self._features) if self._features else np.zeros((0, 0), dtype=np.float32)

    @property
    def ready(self) -> bool:
        """Whether enough frames were kept for :meth:`build`."""
        return self.used >= self.min_samples

    def summary(self) -> str:
        """One line for logs: frames used and skipped."""
        return (f"{self.used} frames used, {self.skipped_none} skipped with no person, "
                f"{self.skipped_many} skipped with several")

    def build(self, k: float = 2.0, **calibrate_params) -> TargetModel:
        """:meth:`TargetModel.calibrate` on the kept features; too few is a
        :class:`CalibrationError`."""
        if not self.ready:
            raise CalibrationError("too few calibration frames with the target alone: "
                                   f"{self.summary()}; need >= {self.min_samples}")
        return TargetModel.calibrate(self.features, k=k, split=self.split,
                                     min_per_part=self.min_per_part,
                                     extractor=self.extractor_name, **calibrate_params)
