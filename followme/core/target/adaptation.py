"""Online adaptation of the target model (opt-in): damped mu / sigma / lambda updates from clear
frames, a memory of look-alike distractors, and a discriminative target-vs-others model.

:class:`AdaptiveIdentifier` wraps a calibrated :class:`~followme.core.target.model.TargetModel`
and answers :meth:`~AdaptiveIdentifier.identify` with the same
:class:`~followme.core.target.model.Identification`. Per frame:

1. **Decide** with the model as it was before the frame. The paper's distance d(x) is the first
   gate: before the discriminator has ``min_negatives`` negatives, the decision is exactly the
   paper's (argmin d, accepted if d <= lambda). Afterwards the candidates with
   d <= ``relaxed_gate`` * lambda are scored by the discriminator, the highest score is the pick,
   and it is accepted only if its score is > 0 (so with ``relaxed_gate`` = 1 the discriminator can
   re-rank and veto the paper's choice, never accept someone the paper's gate rejects).
2. **Observe**. A frame is *clear* when the chosen person has d <= (1 - ``clear_margin``) *
   lambda, nobody else has d <= lambda, the second-best distance is >= d_best + ``clear_margin``
   * lambda, and, when the Kalman prediction and the person's position are known, they are within
   ``max_position_error`` metres. An *unambiguous* frame is the same with no margin (the pick
   accepted under lambda, nobody else under lambda, position agrees). Nothing is learnt from
   other frames; an unambiguous frame only updates the lambda statistics (below: a clear-only
   update would see truncated distances, <= (1 - margin) lambda, and shrink lambda). In a clear
   frame:

   * every other person is a known negative for the discriminator, and the ones with
     d <= ``distractor_radius`` * lambda are remembered (the last ``distractor_memory``) as
     look-alikes;
   * the statistics take a damped step (a = ``damping``) toward the target's feature x:
     mu' = mu + a (x - mu), var' = (1 - a)(sigma^2 + a (x - mu)^2), sigma' floored per dimension
     at ``sigma_floor_ratio`` times the calibrated sigma (a target standing still gives nearly
     the same feature frame after frame: without that floor sigma shrinks by (1 - a) a frame, d
     grows, and the target's next turn is rejected — seen in the simulator's drift scenario);
   * (clear and unambiguous frames) mu_d / sigma_d take the same step toward d(x) (measured
     before the update, out of sample like the calibration's threshold set) and
     sigma_d' floored the same way, lambda' = mu_d' + k sigma_d' clipped to ``lambda_bounds``
     times the calibrated lambda;
   * any step is refused when it brings a remembered look-alike closer (d / lambda decreases)
     and leaves it within ``distractor_radius`` * lambda';
   * the target's feature becomes a positive of the discriminator (even when the step is refused).

Discriminator: ridge regression (sklearn ``Ridge``, L2 weight ``regularisation``) on the features
standardised by the calibrated mu / sigma (so ||z|| is the paper's distance), targets +1 / -1 with
balanced class weights, refit on bounded FIFO buffers (``buffer_size`` per class) after every
clear frame; positives start with the calibration features (or the calibrated mu).
:meth:`reset` returns everything to the calibrated state.
"""
import collections
import dataclasses
import logging
from typing import Optional, Sequence, Tuple

import numpy as np

from followme.core.target.model import Identification, TargetModel

log = logging.getLogger(__name__)


def _check(name: str, value, low: float, high: float, low_open: bool = False) -> float:
    value = float(value)
    if not (np.isfinite(value) and (value > low if low_open else value >= low) and value <= high):
        bracket = "(" if low_open else "["
        raise ValueError(f"{name} must be in {bracket}{low}, {high}], got {value!r}")
    return value


class TargetDiscriminator:
    """Ridge target-vs-others scorer on standardised features, refit on bounded class buffers.

    ``mu`` / ``sigma``: the standardisation (the calibrated model's); ``regularisation``: the ridge
    alpha; ``buffer_size``: positives and negatives kept (oldest dropped first).
    """

    def __init__(self, mu: np.ndarray, sigma: np.ndarray, regularisation: float = 1.0,
                 buffer_size: int = 200):
        self.mu = np.asarray(mu, dtype=np.float64)
        self.scale = np.asarray(sigma, dtype=np.float64) * np.sqrt(self.mu.size)
        self.regularisation = float(regularisation)
        self.positives = collections.deque(maxlen=int(buffer_size))
        self.negatives = collections.deque(maxlen=int(buffer_size))
        self._ridge = None

    def _z(self, features) -> np.ndarray:
        return ((np.asarray(features, dtype=np.float64).reshape(-1, self.mu.size) - self.mu)
                / self.scale)

    def add(self, positives=(), negatives=()) -> None:
        """Buffer feature rows as positives / negatives (call :meth:`fit` afterwards)."""
        for buffer, rows in ((self.positives, positives), (self.negatives, negatives)):
            if len(rows):
                buffer.extend(self._z(rows))

    def fit(self) -> None:
        """Refit on the buffers (needs >= 1 of each class)."""
        from sklearn.linear_model import Ridge

        if not self.positives or not self.negatives:
            return
        x = np.vstack([np.asarray(self.positives), np.asarray(self.negatives)])
        n_pos, n_neg = len(self.positives), len(self.negatives)
        y = np.concatenate([np.ones(n_pos), -np.ones(n_neg)])
        weight = np.concatenate([np.full(n_pos, 0.5 / n_pos), np.full(n_neg, 0.5 / n_neg)]) * len(y)
        self._ridge = Ridge(alpha=self.regularisation).fit(x, y, sample_weight=weight)

    @property
    def fitted(self) -> bool:
        """Whether :meth:`fit` has produced a model."""
        return self._ridge is not None

    def score(self, features) -> np.ndarray:
        """Scores (> 0: target) of feature rows; requires :attr:`fitted`."""
        return self._ridge.predict(self._z(features))


class AdaptiveIdentifier:
    """A :class:`TargetModel` that keeps up with the target (see the module docstring).

    Parameters (defaults in brackets):

    * ``calibration_features`` [None]: the calibration's [N, D] features, the first positives
      (without them the calibrated mu is the only initial positive);
    * ``damping`` [0.05]: a, the step of mu / sigma / mu_d / sigma_d per clear frame, (0, 1];
    * ``clear_margin`` [0.05]: the fraction of lambda a clear frame needs below lambda and
      between the best and second-best distance, [0, 1);
    * ``max_position_error`` [0.5]: metres allowed between the Kalman prediction and the chosen
      person's position for a clear frame, > 0;
    * ``distractor_memory`` [10]: look-alikes remembered, >= 0 (0 disables the guard);
    * ``distractor_radius`` [1.5]: look-alikes are others with d <= radius * lambda, >= 1;
    * ``lambda_bounds`` [(0.8, 1.2)]: lambda stays within these factors of the calibrated lambda;
    * ``sigma_floor_ratio`` [1.0]: sigma and sigma_d never fall below this fraction of the
      calibrated ones, (0, 1];
    * ``min_change`` [0.1]: a frame updates the statistics only when the target's feature differs
      from the one of the last update by at least this fraction of lambda (RMS of the
      sigma-standardised difference), >= 0: near-duplicate frames of a target standing still
      carry no new information and would pull mu_d, and so lambda, down;
    * ``discriminative`` [True]: use the ridge discriminator once it has ``min_negatives`` [5]
      negatives; ``regularisation`` [1.0]: its ridge alpha, > 0; ``buffer_size`` [200]: samples
      kept per class, >= 1; ``relaxed_gate`` [1.0]: candidates it may pick have
      d <= relaxed_gate * lambda, >= 1.
    """

    def __init__(self, model: TargetModel, calibration_features: Optional[np.ndarray] = None,
                 damping: float = 0.05, clear_margin: float = 0.05, max_position_error: float = 0.5,
                 distractor_memory: int = 10, distractor_radius: float = 1.5,
                 lambda_bounds: Tuple[float, float] = (0.8, 1.2), discriminative: bool = True,
                 regularisation: float = 1.0, min_negatives: int = 5, buffer_size: int = 200,
                 relaxed_gate: float = 1.0, sigma_floor_ratio: float = 1.0,
                 min_change: float = 0.1):
        if not isinstance(model, TargetModel):
            raise ValueError(f"model must be a TargetModel, got {type(model).__name__}")
        self.damping = _check("damping", damping, 0.0, 1.0, low_open=True)
        self.clear_margin = _check("clear_margin", clear_margin, 0.0, 0.999)
        self.max_position_error = _check("max_position_error", max_position_error, 0.0, np.inf,
                                         True)
        self.distractor_radius = _check("distractor_radius", distractor_radius, 1.0, np.inf)
        self.relaxed_gate = _check("relaxed_gate", relaxed_gate, 1.0, np.inf)
        self.sigma_floor_ratio = _check("sigma_floor_ratio", sigma_floor_ratio, 0.0, 1.0,
                                        low_open=True)
        self.min_change = _check("min_change", min_change, 0.0, np.inf)
        self.regularisation = _check("regularisation", regularisation, 0.0, np.inf, low_open=True)
        for name, value, low in (("distractor_memory", distractor_memory, 0),
                                 ("min_negatives", min_negatives, 1),
                                 ("buffer_size", buffer_size, 1)):
            if int(value) != value or int(value) < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
        try:
            low, high = (float(v) for v in lambda_bounds)
        except (TypeError, ValueError):
            raise ValueError(f"lambda_bounds must be two numbers (low, high), "
                             f"got {lambda_bounds!r}") from None
        if not (0.0 < low <= 1.0 <= high < np.inf):
            raise ValueError(f"lambda_bounds must satisfy 0 < low <= 1 <= high, "
                             f"got {lambda_bounds!r}")
        if calibration_features is not None:
            calibration_features = np.asarray(calibration_features, dtype=np.float64)
            if calibration_features.ndim != 2 or calibration_features.shape[1] != model.dim:
                raise ValueError(f"calibration_features must be [N, {model.dim}], got shape "
                                 f"{calibration_features.shape}")
        self.calibrated = model
        self.calibration_features = calibration_features
        self.distractor_memory = int(distractor_memory)
        self.lambda_bounds = (low * model.threshold, high * model.threshold)
        self.discriminative = bool(discriminative)
        self.min_negatives = int(min_negatives)
        self.buffer_size = int(buffer_size)
        self._sigma_floor = self.sigma_floor_ratio * model.sigma.astype(np.float64)
        self._sigma_d_floor = self.sigma_floor_ratio * float(model.sigma_d)
        self.reset()

    def reset(self) -> None:
        """Back to the calibrated model: no look-alikes, no negatives, no updates."""
        self._model = self.calibrated
        self.distractors = collections.deque(maxlen=self.distractor_memory)
        self.discriminator = TargetDiscriminator(self.calibrated.mu, self.calibrated.sigma,
                                                 self.regularisation, self.buffer_size)
        initial = (self.calibration_features if self.calibration_features is not None
                   else self.calibrated.mu)
        self.discriminator.add(positives=np.atleast_2d(initial))
        self.updates = 0
        self.refused = 0
        self._last_update_feature = None

    @property
    def model(self) -> TargetModel:
        """The current (adapted) target model; save this one for the profile."""
        return self._model

    @property
    def discriminator_active(self) -> bool:
        """Whether decisions use the discriminator (enabled, and enough negatives seen)."""
        return (self.discriminative and self.discriminator.fitted
                and len(self.discriminator.negatives) >= self.min_negatives)

    def decide(self, features: np.ndarray) -> Identification:
        """The frame's decision with the current state, learning nothing."""
        paper = self._model.identify(np.asarray(features))
        if paper.best is None or not self.discriminator_active:
            return paper
        distances, threshold = paper.distances, self._model.threshold
        gated = np.flatnonzero(np.isfinite(distances)
                               & (distances <= self.relaxed_gate * threshold))
        if gated.size == 0:
            return paper
        scores = self.discriminator.score(np.asarray(features)[gated])
        pick = int(gated[int(np.argmax(scores))])
        d_pick = float(distances[pick])
        return Identification(pick if scores.max() > 0 else None, pick, distances, threshold,
                              threshold - d_pick, self._model.confidence(d_pick))

    def identify(self, features: np.ndarray, predicted_position: Optional[Sequence[float]] = None,
                 positions: Optional[Sequence[Optional[Sequence[float]]]] = None,
                 stamp: Optional[float] = None) -> Identification:
        """:meth:`decide`, then :meth:`observe` the frame with that decision."""
        identification = self.decide(features)
        self.observe(features, identification, predicted_position, positions, stamp)
        return identification

    def is_clear(self, identification: Identification, predicted_position=None, positions=None,
                 margin: Optional[float] = None) -> bool:
        """Whether ``identification`` is a clear frame (module docstring) for ``margin`` (a fraction
        of lambda, default ``clear_margin``; 0 = merely unambiguous)."""
        index = identification.index
        if index is None:
            return False
        margin = self.clear_margin if margin is None else margin
        distances, threshold = identification.distances, self._model.threshold
        d_best = float(distances[index])
        others = np.delete(distances, index)
        if d_best > (1.0 - margin) * threshold:
            return False
        if others.size and (np.any(others <= threshold)
                            or others.min() < d_best + margin * threshold):
            return False
        if predicted_position is not None:
            position = None if positions is None else positions[index]
            if position is None:
                return False
            error = np.linalg.norm(np.asarray(position, float)
                                   - np.asarray(predicted_position, float))
            if not error <= self.max_position_error:
                return False
        return True

    def observe(self, features: np.ndarray, identification: Identification,
                predicted_position: Optional[Sequence[float]] = None,
                positions: Optional[Sequence[Optional[Sequence[float]]]] = None,
                stamp: Optional[float] = None) -> bool:
        """Learn from a decided frame if it is clear; True when the target statistics moved.

        ``positions``: each candidate's position (map frame, None if unknown),
        ``predicted_position``: the Kalman prediction at the frame's ``stamp``
        (None: no position check).
        """
        features = np.asarray(features, dtype=np.float64)
        if positions is not None and len(positions) != len(features):
            raise ValueError(f"positions must have one entry per candidate ({len(features)}), "
                             f"got {len(positions)}")
        if not self.is_clear(identification, predicted_position, positions, margin=0.0):
            return False
        index = identification.index
        model, threshold = self._model, self._model.threshold
        if not self._novel(features[index]):
            return False
        if not self.is_clear(identification, predicted_position, positions):
            candidate = self._step(features[index], float(identification.distances[index]),
                                   appearance=False)
            return self._commit(model, candidate, stamp, features[index])
        others = [j for j in range(len(features)) if j != index]
        for j in others:
            if identification.distances[j] <= self.distractor_radius * threshold:
                self.distractors.append(features[j])
        self.discriminator.add(positives=features[index:index + 1], negatives=features[others])
        if self.discriminative:
            self.discriminator.fit()
        return self._commit(model, self._step(features[index],
                                              float(identification.distances[index])),
                            stamp, features[index])

    def _novel(self, x: np.ndarray) -> bool:
        """Whether ``x`` differs enough from the last update's feature (``min_change``)."""
        last = self._last_update_feature
        if last is None or self.min_change == 0.0:
            return True
        change = float(np.sqrt(np.mean(((x - last) / self._model.sigma) ** 2)))
        return change >= self.min_change * self._model.threshold

    def _commit(self, model: TargetModel, candidate: TargetModel, stamp, x: np.ndarray) -> bool:
        if self._moves_toward_distractor(model, candidate):
            self.refused += 1
            log.debug("adaptation at %s: update refused, it moves toward a remembered look-alike",
                      stamp)
            return False
        self._model = candidate
        self._last_update_feature = np.array(x, dtype=np.float64)
        self.updates += 1
        return True

    def _step(self, x: np.ndarray, d: float, appearance: bool = True) -> TargetModel:
        a, model = self.damping, self._model
        mu, sigma = model.mu, model.sigma
        if appearance:
            diff = x - model.mu
            mu = model.mu + a * diff
            sigma = np.maximum(
                np.sqrt((1.0 - a) * (model.sigma.astype(np.float64) ** 2 + a * diff ** 2)),
                self._sigma_floor)
        d_diff = d - model.mu_d
        mu_d = model.mu_d + a * d_diff
        sigma_d = max(float(np.sqrt((1.0 - a) * (model.sigma_d ** 2 + a * d_diff ** 2))),
                      self._sigma_d_floor)
        threshold = float(np.clip(mu_d + model.k * sigma_d, *self.lambda_bounds))
        return dataclasses.replace(model, mu=mu, sigma=sigma, mu_d=mu_d, sigma_d=sigma_d,
                                   threshold=threshold)

    def _moves_toward_distractor(self, old: TargetModel, new: TargetModel) -> bool:
        if not self.distractors:
            return False
        remembered = np.asarray(self.distractors)
        before = old.distance(remembered) / old.threshold
        after = new.distance(remembered) / new.threshold
        return bool(np.any((after < before) & (after <= self.distractor_radius)))
