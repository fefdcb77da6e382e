"""Target metrics: how far a Re-ID feature is from the calibrated target, and where lambda sits.

Two metrics, by name (``TargetModel.calibrate(metric=...)``, the perception node's ``~metric``):

``paper`` (FollowMe, unchanged)
    d(x) = sqrt(mean(((x - mu) / sigma)^2)) with mu / sigma from the calibration set and
    lambda = mu_d + k sigma_d over the threshold set (:mod:`followme.core.target.model`).

``cosine`` (for embeddings of a network trained for Re-ID, e.g. ``openvino``)
    d(x) = 1 - max_v cos(x, v): the cosine distance to the *nearest* calibration view v (the
    calibration set's L2-normalised features), so a target seen again from any of the calibrated
    poses is near. lambda is placed between the target and everyone else:

    * ``lambda_cal`` = mu_d + k sigma_d of the held-back third's d. Calibration frames are
      near-duplicates (measured: median 0.013, max 0.041 with 0287), so this alone would reject
      most new views of the target: it is only the lowest lambda may go.
    * ``spread``: how far new views of one person reach (another pose, camera, light), learned
      from real cross-view data (docs/MODELS.md): without anything better, lambda =
      max(lambda_cal, spread).
    * ``negatives``: people known not to be the target (seen beside it while it is identified).
      The nearest of them at distance n pulls lambda to ``margin`` x n, never above ``spread``
      nor below ``lambda_cal``: a look-alike seen once next to the target is kept out afterwards.

    d / lambda keeps the meaning the identity rules need: below 1 is the target.
"""

import math
from typing import Any, Dict, Optional

import numpy as np

from followme.core.checks import check_number

METRICS = ("paper", "cosine")
#: cosine: how far new views of a person reach (the d a target seen anew may have); docs/MODELS.md
DEFAULT_SPREAD = 0.70
#: cosine: lambda sits at this fraction of the nearest negative's distance
DEFAULT_MARGIN = 0.7


def check_metric(metric: str) -> str:
    """``metric`` if it is one of :data:`METRICS`, else ValueError."""
    if metric not in METRICS:
        raise ValueError(f"metric must be one of {', '.join(METRICS)}, got {metric!r}")
    return metric


def unit_rows(features: np.ndarray) -> np.ndarray:
    """Rows of ``features`` scaled to unit length (float64; a zero row stays zero)."""
    x = np.asarray(features, dtype=np.float64)
    return x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-12)


def nearest_view_distance(features: np.ndarray, views: np.ndarray) -> np.ndarray:
    """1 - the largest cosine similarity of each row of ``features`` [N, D] to ``views`` [M, D]."""
    return 1.0 - (unit_rows(features) @ unit_rows(views).T).max(axis=1)


def cosine_threshold(
    lambda_cal: float, spread: float, margin: float, nearest_negative: Optional[float] = None
) -> float:
    """lambda of the cosine metric (module docstring); ``nearest_negative`` None / inf: none."""
    ceiling = max(lambda_cal, spread)
    if nearest_negative is None or not math.isfinite(nearest_negative):
        return ceiling
    return float(min(ceiling, max(lambda_cal, margin * nearest_negative)))


def check_cosine_params(spread: float, margin: float) -> None:
    """ValueError unless 0 < spread <= 2 (cosine distances lie in [0, 2]) and 0 < margin <= 1."""
    check_number("spread", spread, high=2.0, positive=True)
    check_number("margin", margin, high=1.0, positive=True)


def metric_params_checked(metric: str, params: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
    """TargetModel.calibrate's arguments: ``metric`` with ``params`` (cosine: ``spread``,
    ``margin``), checked now; ValueError naming what is wrong."""
    params = dict(params or {})
    check_metric(metric)
    allowed = ("spread", "margin") if metric == "cosine" else ()
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise ValueError(
            f"metric_params: {', '.join(unknown)} not a parameter of metric {metric!r} "
            f"(it has: {', '.join(allowed) or 'none'})"
        )
    if metric == "cosine":
        check_cosine_params(
            params.get("spread", DEFAULT_SPREAD), params.get("margin", DEFAULT_MARGIN)
        )
    return dict(params, metric=metric)
