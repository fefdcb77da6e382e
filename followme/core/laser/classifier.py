"""LegClassifier: leg / not-leg probability of laser clusters from their geometric features.

A scikit-learn ensemble over :data:`~followme.core.laser.features.FEATURE_NAMES`: a random forest
(``random_forest``), gradient-boosted trees (``gradient_boosting``) or histogram gradient boosting
(``hist_gradient_boosting``: ``trees`` boosting iterations at most, early stopping on a seeded 10 %
validation split), fixed seeds, so training is deterministic. Trained with scikit-learn, saved
as ONNX (run by onnxruntime on every supported Python and scikit-learn) plus a JSON file (format,
kind, feature names, the clustering it was trained with, training command, checksum, the export
check) that is checked before the model is run (:mod:`followme.core.model_file`).
"""

import logging
from typing import Optional, Sequence

import numpy as np
from sklearn.ensemble import (
    GradientBoostingClassifier,
    HistGradientBoostingClassifier,
    RandomForestClassifier,
)

from followme.core.laser.features import FEATURE_NAMES
from followme.core.model_file import OnnxModel, agreement, load_model, save_model, to_onnx

LOG = logging.getLogger(__name__)
FORMAT_VERSION = 2
#: the ONNX model's leg probabilities agree with scikit-learn's within this (its output is float32:
#: 9e-8 at most on the shipped model's 29,260 training clusters)
PROBABILITY_TOLERANCE = 1e-6
OUTPUTS = ("label", "probabilities")
KINDS = ("random_forest", "gradient_boosting", "hist_gradient_boosting")
RETRAIN = "retrain it with scripts/train_leg_detector (see data/laser/README.md)"


class LegModelError(ValueError):
    """A leg model file is missing, corrupt, or not one this code runs."""


def make_estimator(kind: str, seed: int = 0, trees: int = 100):
    """The untrained scikit-learn estimator of ``kind`` (one of :data:`KINDS`)."""
    if kind == "random_forest":
        # leg_tracker's OpenCV forest: 100 full-depth trees, 2 features tried per split
        return RandomForestClassifier(
            n_estimators=trees,
            max_features=2,
            min_samples_leaf=1,
            class_weight="balanced",
            random_state=seed,
            n_jobs=1,
        )
    if kind == "gradient_boosting":
        return GradientBoostingClassifier(
            n_estimators=trees, max_depth=4, learning_rate=0.1, subsample=0.8, random_state=seed
        )
    if kind == "hist_gradient_boosting":
        return HistGradientBoostingClassifier(
            max_iter=trees,
            learning_rate=0.05,
            max_leaf_nodes=31,
            l2_regularization=1.0,
            early_stopping=True,
            validation_fraction=0.1,
            n_iter_no_change=10,
            random_state=seed,
        )
    raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")


class LegClassifier:
    """Leg probability of clusters (rows of :data:`FEATURE_NAMES` features).

    Trained (:meth:`fit`) it predicts with its scikit-learn estimator; loaded (:meth:`load`) with
    the ONNX model file's onnxruntime session (``runtime``).
    """

    def __init__(
        self,
        kind: str = "random_forest",
        seed: int = 0,
        trees: int = 100,
        estimator=None,
        metadata: Optional[dict] = None,
        runtime: Optional[OnnxModel] = None,
    ):
        self.kind = kind
        self.estimator = estimator if estimator is not None else make_estimator(kind, seed, trees)
        self.runtime = runtime
        self.metadata = dict(metadata or {})
        self.fitted_features = None

    def fit(
        self, features: np.ndarray, is_leg: Sequence[bool], sample_weight=None
    ) -> "LegClassifier":
        """Train on ``features`` (n, len(FEATURE_NAMES)) and labels (n,) with both classes; returns
        self."""
        features = self._check(features)
        labels = np.asarray(is_leg, dtype=bool).reshape(-1)
        if labels.size != len(features):
            raise ValueError(f"is_leg has {labels.size} labels for {len(features)} feature rows")
        if labels.all() or not labels.any():
            raise ValueError("is_leg must have both legs and non-legs to train on")
        self.estimator.fit(features, labels.astype(np.int64), sample_weight=sample_weight)
        self.runtime, self.fitted_features = (
            None,
            features,
        )  # the rows :meth:`save` checks the export on
        return self

    def leg_probability(self, features: np.ndarray) -> np.ndarray:
        """(n,) probabilities that each row is a leg."""
        features = self._check(features)
        if len(features) == 0:
            return np.zeros(0)
        return self._decide(features)[1]

    def _decide(self, features):
        """(labels 0 / 1, leg probabilities) of checked, non-empty feature rows. The file's labels
        are its probabilities above 0.5, as scikit-learn's predict (nothing but the export check
        reads labels; the detector thresholds the probability)."""
        if self.runtime is not None:
            probability = np.asarray(self.runtime.run(features)[1], dtype=np.float64)[:, 1]
            return (probability > 0.5).astype(np.int64), probability
        column = list(self.estimator.classes_).index(1)
        return self.estimator.predict(features), self.estimator.predict_proba(features)[:, column]

    @staticmethod
    def _check(features) -> np.ndarray:
        features = np.asarray(features, dtype=np.float64)
        if features.ndim != 2 or features.shape[1] != len(FEATURE_NAMES):
            raise ValueError(
                f"features must be (n, {len(FEATURE_NAMES)}), got shape {features.shape}"
            )
        if not np.all(np.isfinite(features)):
            raise ValueError("features must be finite")
        return features

    def save(self, path: str, check_features=None, **metadata) -> None:
        """Export the fitted estimator to the ONNX file ``path`` (+ its JSON metadata, ``metadata``
        adds fields); the file is run on the training rows (and ``check_features``) first: every
        label must equal scikit-learn's and every probability agree within
        :data:`PROBABILITY_TOLERANCE`, else ValueError and nothing is written."""
        rows = [self._check(f) for f in (self.fitted_features, check_features) if f is not None]
        if not rows:
            raise ValueError(
                "save needs rows to check the export on: fit first or give check_features"
            )
        features = np.concatenate(rows)
        model = export(self.estimator).SerializeToString()
        exported = LegClassifier(self.kind, estimator=self.estimator, runtime=OnnxModel(model))
        check = agreement(
            *exported._decide(features),
            *LegClassifier._decide(self, features),
            PROBABILITY_TOLERANCE,
        )
        self.metadata = save_model(
            path,
            model,
            **metadata,
            format_version=FORMAT_VERSION,
            kind=self.kind,
            features=list(FEATURE_NAMES),
            feature_size=len(FEATURE_NAMES),
            classes=[0, 1],
            export_check=dict(check, what="leg probabilities"),
        )

    @classmethod
    def load(cls, path: str) -> "LegClassifier":
        """Load a model saved by :meth:`save`; :class:`LegModelError` says what is wrong."""
        runtime, meta = load_model(
            path,
            LegModelError,
            "leg model",
            RETRAIN,
            required=("kind", "features"),
            outputs=OUTPUTS,
        )
        if tuple(meta["features"]) != FEATURE_NAMES or meta.get("format_version") != FORMAT_VERSION:
            raise LegModelError(
                f"leg model {path} has other features or format than this code; {RETRAIN}"
            )
        if meta.get("classes") != [0, 1] or meta["kind"] not in KINDS:
            raise LegModelError(
                f"leg model {path} is not a leg / not-leg classifier of {KINDS} (classes "
                f"{meta.get('classes')}, kind {meta['kind']!r}); {RETRAIN}"
            )
        return cls(
            kind=meta["kind"],
            estimator=make_estimator(meta["kind"]),
            metadata=meta,
            runtime=runtime,
        )


def export(estimator):
    """The onnx.ModelProto of a fitted estimator of :data:`KINDS`: labels and (n, 2) probabilities.

    The forests (``random_forest``, ``gradient_boosting``) compare float32 features, as scikit-learn
    does, so they are exported for float32. Histogram gradient boosting compares float64 features
    with float64 thresholds, which skl2onnx writes as float32 (leaf decisions then flip: up to 0.4
    in probability on the shipped model's training rows): its thresholds, leaf values and baseline
    are rewritten as float64 tensors (ai.onnx.ml TreeEnsembleClassifier 3) for a float64 input.
    """
    if not isinstance(estimator, HistGradientBoostingClassifier):
        return to_onnx(estimator, len(FEATURE_NAMES))
    if estimator.n_trees_per_iteration_ != 1:
        raise ValueError(
            "only a binary (leg / not-leg) histogram gradient boosting model is exported"
        )
    import onnx
    from onnx import helper, numpy_helper

    model = to_onnx(estimator, len(FEATURE_NAMES), double=True)
    (node,) = [n for n in model.graph.node if n.op_type == "TreeEnsembleClassifier"]
    attributes = {a.name: helper.get_attribute_value(a) for a in node.attribute}
    trees = [predictors[0].nodes for predictors in estimator._predictors]  # one tree per iteration
    thresholds = [
        0.0 if trees[t][n]["is_leaf"] else trees[t][n]["num_threshold"]
        for t, n in zip(attributes["nodes_treeids"], attributes["nodes_nodeids"])
    ]
    leaves = [
        trees[t][n]["value"]
        for t, n in zip(attributes["class_treeids"], attributes["class_nodeids"])
    ]
    exact = {
        "nodes_values": thresholds,
        "class_weights": leaves,
        "base_values": np.ravel(estimator._baseline_prediction),
    }
    kept = [a for a in node.attribute if a.name not in exact]
    del node.attribute[:]
    node.attribute.extend(
        kept
        + [
            helper.make_attribute(
                f"{name}_as_tensor", numpy_helper.from_array(np.asarray(values, dtype=np.float64))
            )
            for name, values in exact.items()
        ]
    )
    model.graph.output[
        1
    ].type.tensor_type.elem_type = onnx.TensorProto.FLOAT  # the operator's output
    versions = {(o.domain, o.version) for o in model.opset_import} | {("ai.onnx.ml", 3)}
    versions = {domain: max(v for d, v in versions if d == domain) for domain, _ in versions}
    del model.opset_import[:]
    model.opset_import.extend(helper.make_opsetid(d, v) for d, v in sorted(versions.items()))
    onnx.checker.check_model(model)
    return model
