"""Checked scikit-learn model files: joblib plus a JSON file that is checked before unpickling.

The one implementation behind every shipped model (the gesture SVM, the leg classifier): the JSON
(``<model>.json``) records the scikit-learn version and the file's sha256 with whatever the caller
adds (layout, classes, features, the training command). Loading refuses a missing file, unreadable
metadata, another scikit-learn major.minor (pickles do not cross them), a checksum mismatch and any
unpickling failure, each as the caller's error class with what to do about it.
"""
import hashlib
import json
import logging
import os
from typing import Any, Dict, Sequence, Tuple, Type

import joblib
import sklearn

LOG = logging.getLogger(__name__)


def metadata_path(model_path: str) -> str:
    """The JSON metadata file that goes with ``model_path`` (same name, ``.json``)."""
    return os.path.splitext(model_path)[0] + ".json"


def file_sha256(path: str) -> str:
    """sha256 (hex) of a file's bytes."""
    with open(path, "rb") as handle:
        return hashlib.sha256(handle.read()).hexdigest()


def save_model(path: str, estimator, **metadata) -> Dict[str, Any]:
    """Write ``estimator`` with joblib and its JSON metadata (``metadata`` + sklearn_version, sha256)."""
    joblib.dump(estimator, path)
    info = dict(metadata, sklearn_version=sklearn.__version__, sha256=file_sha256(path))
    with open(metadata_path(path), "w") as handle:
        json.dump(info, handle, indent=2, sort_keys=True)
        handle.write("\n")
    return info


def load_model(path: str, error: Type[Exception], what: str, retrain: str,
               required: Sequence[str] = ()) -> Tuple[Any, Dict[str, Any]]:
    """(estimator, metadata) of a model written by :func:`save_model`; ``error(message)`` otherwise.

    ``what`` names the model in messages ("gesture model"), ``retrain`` says how to make a new one,
    ``required`` are metadata keys the caller needs.
    """
    meta_file = metadata_path(path)
    for needed in (path, meta_file):
        if not os.path.isfile(needed):
            raise error(f"{what}: no file at {needed}; {retrain}")
    try:
        with open(meta_file) as handle:
            meta = json.load(handle)
        saved_version = meta["sklearn_version"]
        for key in required:
            meta[key]
    except (ValueError, KeyError, TypeError) as exc:
        raise error(f"{what}: unreadable metadata {meta_file} ({exc!r}); {retrain}") from exc
    if str(saved_version).split(".")[:2] != sklearn.__version__.split(".")[:2]:
        raise error(f"{what} {path} was made with scikit-learn {saved_version}, this is {sklearn.__version__}: "
                    f"{retrain}")
    if saved_version != sklearn.__version__:
        LOG.warning("%s %s was made with scikit-learn %s, this is %s", what, path, saved_version, sklearn.__version__)
    if meta.get("sha256") != file_sha256(path):
        raise error(f"{what} {path} does not match the checksum in {meta_file} (corrupt or replaced); {retrain}")
    try:
        estimator = joblib.load(path)
    except Exception as exc:   # any unpickling failure means the same thing here
        raise error(f"{what} {path} cannot be loaded ({exc}); {retrain}") from exc
    return estimator, meta
