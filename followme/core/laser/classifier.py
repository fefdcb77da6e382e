"""LegClassifier: leg / not-leg probability of laser clusters from their geometric features.

A scikit-learn ensemble over :data:`~followme.core.laser.features.FEATURE_NAMES`: a random forest
(``random_forest``), gradient-boosted trees (``gradient_boosting``) or histogram gradient boosting
(``hist_gradient_boosting``: ``trees`` boosting iterations at most, early stopping on a seeded 10 %
validation split), fixed seeds, so training is deterministic. Saved as joblib plus a JSON file
(format, scikit-learn version, kind, feature names, the clustering it was trained with, training
command, checksum) that is checked before unpickling: a model must be loaded by the scikit-learn
major.minor that made it.
"""
import logging
from typing import Optional, Sequence

import numpy as np
from sklearn.ensemble import GradientBoostingClassifier, HistGradientBoostingClassifier, RandomForestClassifier

from followme.core.laser.features import FEATURE_NAMES
from followme.core.model_file import load_model, save_model

LOG = logging.getLogger(__name__)
FORMAT_VERSION = 1
KINDS = ("random_forest", "gradient_boosting", "hist_gradient_boosting")
RETRAIN = "retrain it with scripts/train_leg_detector (see data/laser/README.md)"


class LegModelError(ValueError):
    """A leg model file is missing, corrupt, or made by an incompatible scikit-learn."""


def make_estimator(kind: str, seed: int = 0, trees: int = 100):
    """The untrained scikit-learn estimator of ``kind`` (one of :data:`KINDS`)."""
    if kind == "random_forest":
        # leg_tracker's OpenCV forest: 100 full-depth trees, 2 features tried per split
        return RandomForestClassifier(n_estimators=trees, max_features=2, min_samples_leaf=1,
                                      class_weight="balanced", random_state=seed, n_jobs=1)
    if kind == "gradient_boosting":
        return GradientBoostingClassifier(n_estimators=trees, max_depth=4, learning_rate=0.1, subsample=0.8,
                                          random_state=seed)
    if kind == "hist_gradient_boosting":
        return HistGradientBoostingClassifier(max_iter=trees, learning_rate=0.05, max_leaf_nodes=31,
                                              l2_regularization=1.0, early_stopping=True, validation_fraction=0.1,
                                              n_iter_no_change=10, random_state=seed)
    raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")


class LegClassifier:
    """Leg probability of clusters (rows of :data:`FEATURE_NAMES` features)."""

    def __init__(self, kind: str = "random_forest", seed: int = 0, trees: int = 100, estimator=None,
                 metadata: Optional[dict] = None):
        self.kind = kind
        self.estimator = estimator if estimator is not None else make_estimator(kind, seed, trees)
        self.metadata = dict(metadata or {})

    def fit(self, features: np.ndarray, is_leg: Sequence[bool], sample_weight=None) -> "LegClassifier":
        """Train on ``features`` (n, len(FEATURE_NAMES)) and labels (n,) with both classes; returns self."""
        features = self._check(features)
        labels = np.asarray(is_leg, dtype=bool).reshape(-1)
        if labels.size != len(features):
            raise ValueError(f"is_leg has {labels.size} labels for {len(features)} feature rows")
        if labels.all() or not labels.any():
            raise ValueError("is_leg must have both legs and non-legs to train on")
        self.estimator.fit(features, labels.astype(np.int64), sample_weight=sample_weight)
        return self

    def leg_probability(self, features: np.ndarray) -> np.ndarray:
        """(n,) probabilities that each row is a leg."""
        features = self._check(features)
        if len(features) == 0:
            return np.zeros(0)
        column = list(self.estimator.classes_).index(1)
        return self.estimator.predict_proba(features)[:, column]

    @staticmethod
    def _check(features) -> np.ndarray:
        features = np.asarray(features, dtype=np.float64)
        if features.ndim != 2 or features.shape[1] != len(FEATURE_NAMES):
            raise ValueError(f"features must be (n, {len(FEATURE_NAMES)}), got shape {features.shape}")
        if not np.all(np.isfinite(features)):
            raise ValueError("features must be finite")
        return features

    def save(self, path: str, **metadata) -> None:
        """Write the joblib model and its JSON metadata (``metadata`` adds fields to it)."""
        self.metadata = save_model(path, self.estimator, **metadata, format_version=FORMAT_VERSION, kind=self.kind,
                                   features=list(FEATURE_NAMES))

    @classmethod
    def load(cls, path: str) -> "LegClassifier":
        """Load a model saved by :meth:`save`; :class:`LegModelError` says what is wrong."""
        estimator, meta = load_model(path, LegModelError, "leg model", RETRAIN, required=("kind", "features"))
        if tuple(meta["features"]) != FEATURE_NAMES or meta.get("format_version") != FORMAT_VERSION:
            raise LegModelError(f"leg model {path} has other features or format than this code; {RETRAIN}")
        if list(getattr(estimator, "classes_", [])) != [0, 1]:
            raise LegModelError(f"leg model {path} is not a leg / not-leg classifier; {RETRAIN}")
        return cls(kind=meta["kind"], estimator=estimator, metadata=meta)
