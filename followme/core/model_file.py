"""Checked portable model files: an ONNX model, run by onnxruntime, plus a JSON file checked first.

The one implementation behind every shipped model (the gesture SVM, the leg classifier). The fitted
scikit-learn estimator is exported by skl2onnx (:func:`to_onnx`, at training time only), so a file
made with one scikit-learn and Python runs on every supported one (3.11 and the robot's 3.8), unlike
a pickle. The JSON (``<model>.json``) records the file's sha256, the versions that made it and
whatever the caller adds (layout, classes, features, the training command, the export check).
Loading refuses a missing file, unreadable metadata, a checksum mismatch, a file onnxruntime cannot
load and one whose inputs or outputs are not what the caller runs, each as the caller's error class
with what to do about it.
"""

import hashlib
import json
import os
import platform
import warnings
from typing import Any, Dict, Sequence, Tuple, Type

import numpy as np
import onnxruntime

#: the opsets every model is exported for: onnxruntime 1.19 (the robot's Python 3.8) runs them
TARGET_OPSET = {"": 17, "ai.onnx.ml": 3}
EXTENSION = ".onnx"


def metadata_path(model_path: str) -> str:
    """The JSON metadata file that goes with ``model_path`` (same name, ``.json``)."""
    return os.path.splitext(model_path)[0] + ".json"


def file_sha256(path: str) -> str:
    """sha256 (hex) of a file's bytes."""
    with open(path, "rb") as handle:
        return hashlib.sha256(handle.read()).hexdigest()


def to_onnx(estimator, n_features: int, double: bool = False):
    """The ``onnx.ModelProto`` of a fitted estimator (or pipeline): one input ``features``
    (n, n_features) of float32 (float64 when ``double``), outputs ``label`` and the scores
    (no ZipMap). Needs skl2onnx, a training-time dependency only."""
    from skl2onnx import convert_sklearn
    from skl2onnx.common.data_types import DoubleTensorType, FloatTensorType

    tensor = DoubleTensorType if double else FloatTensorType
    classifier = estimator.steps[-1][1] if hasattr(estimator, "steps") else estimator
    with (
        warnings.catch_warnings()
    ):  # skl2onnx reads attributes scikit-learn 1.9 deprecates (SVC.probA_)
        warnings.simplefilter("ignore", FutureWarning)
        return convert_sklearn(
            estimator,
            initial_types=[("features", tensor([None, int(n_features)]))],
            target_opset=TARGET_OPSET,
            options={id(classifier): {"zipmap": False}},
        )


class OnnxModel:
    """An onnxruntime session of one model file: ``run(features)`` gives its outputs."""

    def __init__(self, model: bytes):
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = 1  # small batches
        options.log_severity_level = 3
        self.session = onnxruntime.InferenceSession(
            model, options, providers=["CPUExecutionProvider"]
        )
        (self.input,) = self.session.get_inputs()
        self.dtype = np.float64 if self.input.type == "tensor(double)" else np.float32
        self.output_names = tuple(o.name for o in self.session.get_outputs())

    @property
    def n_features(self):
        """The input's number of columns (None where the model does not fix it)."""
        size = self.input.shape[-1] if len(self.input.shape) == 2 else None
        return size if isinstance(size, int) else None

    def run(self, features) -> list:
        """The model's outputs for ``features`` (n, n_features)."""
        return self.session.run(None, {self.input.name: np.asarray(features, dtype=self.dtype)})


def agreement(labels, scores, expected_labels, expected_scores, tolerance: float) -> Dict[str, Any]:
    """How a model file's outputs agree with the estimator's: {rows, max_difference, tolerance};
    ValueError unless every label is identical and every score within ``tolerance``."""
    labels, expected_labels = (
        np.asarray(labels).reshape(-1),
        np.asarray(expected_labels).reshape(-1),
    )
    scores = np.asarray(scores, dtype=np.float64)
    expected_scores = np.asarray(expected_scores, dtype=np.float64)
    if labels.shape != expected_labels.shape or scores.shape != expected_scores.shape:
        raise ValueError(
            f"outputs of shapes {labels.shape}, {scores.shape} for expected "
            f"{expected_labels.shape}, {expected_scores.shape}"
        )
    differ = np.flatnonzero(labels != expected_labels)
    if len(differ):
        raise ValueError(
            f"{len(differ)} of {len(labels)} labels differ (first row {differ[0]}: "
            f"{labels[differ[0]]!r} for {expected_labels[differ[0]]!r})"
        )
    worst = float(np.max(np.abs(scores - expected_scores))) if scores.size else 0.0
    if not worst <= tolerance:
        raise ValueError(f"scores differ by up to {worst:.3g} (tolerance {tolerance:g})")
    return {"rows": int(len(labels)), "max_difference": worst, "tolerance": float(tolerance)}


def versions() -> Dict[str, str]:
    """The versions that make a model file (recorded in its metadata, never checked on loading)."""
    import onnx
    import skl2onnx
    import sklearn

    return {
        "python": platform.python_version(),
        "sklearn": sklearn.__version__,
        "skl2onnx": skl2onnx.__version__,
        "onnx": onnx.__version__,
        "onnxruntime": onnxruntime.__version__,
        "numpy": np.__version__,
    }


def save_model(path: str, model, **metadata) -> Dict[str, Any]:
    """Write ``model`` (an onnx.ModelProto or its bytes) and its JSON metadata (``metadata`` +
    the versions that made it + the file's sha256); returns the metadata."""
    if not path.endswith(EXTENSION):
        raise ValueError(f"a model file is written as ONNX: {path} must end with {EXTENSION}")
    data = model if isinstance(model, bytes) else model.SerializeToString()
    with open(path, "wb") as handle:
        handle.write(data)
    info = dict(metadata, format="onnx", made_with=versions(), sha256=file_sha256(path))
    with open(metadata_path(path), "w") as handle:
        json.dump(info, handle, indent=2, sort_keys=True)
        handle.write("\n")
    return info


def load_model(
    path: str,
    error: Type[Exception],
    what: str,
    retrain: str,
    required: Sequence[str] = (),
    outputs: Sequence[str] = (),
) -> Tuple[OnnxModel, Dict[str, Any]]:
    """(:class:`OnnxModel`, metadata) of a model written by :func:`save_model`; ``error(message)``
    otherwise. ``what`` names the model in messages ("gesture model"), ``retrain`` says how to make
    a new one, ``required`` are metadata keys the caller needs, ``outputs`` the output names it
    reads. A ``feature_size`` in the metadata must be the model's input width.
    """
    path = str(path)
    if path.endswith(".joblib"):
        raise error(
            f"{what} {path} is a scikit-learn pickle, which followme no longer loads (it ties "
            f"the file to one scikit-learn): use the ONNX file ({EXTENSION}) or {retrain}"
        )
    meta_file = metadata_path(path)
    for needed in (path, meta_file):
        if not os.path.isfile(needed):
            raise error(f"{what}: no file at {needed}; {retrain}")
    try:
        with open(meta_file) as handle:
            meta = json.load(handle)
        for key in ("sha256",) + tuple(required):
            meta[key]
    except (ValueError, KeyError, TypeError) as exc:
        raise error(f"{what}: unreadable metadata {meta_file} ({exc!r}); {retrain}") from exc
    with open(path, "rb") as handle:
        data = handle.read()
    if meta["sha256"] != hashlib.sha256(data).hexdigest():
        raise error(
            f"{what} {path} does not match the checksum in {meta_file} (corrupt or replaced); "
            f"{retrain}"
        )
    try:
        model = OnnxModel(data)
    except Exception as exc:  # onnxruntime raises its own classes for every kind of bad file
        raise error(
            f"{what} {path} cannot be loaded by onnxruntime {onnxruntime.__version__} ({exc}); "
            f"{retrain}"
        ) from exc
    if tuple(outputs) and model.output_names[: len(outputs)] != tuple(outputs):
        raise error(
            f"{what} {path} has outputs {list(model.output_names)}, expected {list(outputs)}; "
            f"{retrain}"
        )
    if "feature_size" in meta and model.n_features != meta["feature_size"]:
        raise error(
            f"{what} {path} takes {model.n_features} features, its metadata says "
            f"{meta['feature_size']}; {retrain}"
        )
    return model, meta
