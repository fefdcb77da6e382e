"""Image-box overlap measures for (x0, y0, x1, y1) boxes with exclusive ends, vectorised."""
from typing import Sequence

import numpy as np


def as_boxes(boxes: Sequence[Sequence[float]], name: str = "boxes") -> np.ndarray:
    """``boxes`` as a float [N, 4] array of finite (x0, y0, x1, y1) with x1 > x0 and y1 > y0."""
    array = np.asarray(boxes, dtype=np.float64).reshape(-1, 4) if len(boxes) else np.zeros((0, 4))
    if (not np.all(np.isfinite(array)) or np.any(array[:, 2] <= array[:, 0])
            or np.any(array[:, 3] <= array[:, 1])):
        raise ValueError(f"{name} must be finite (x0, y0, x1, y1) boxes with x1 > x0 and y1 > y0, "
                         f"got {boxes!r}")
    return array


def _intersection(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    top_left = np.maximum(a[:, None, :2], b[None, :, :2])
    bottom_right = np.minimum(a[:, None, 2:], b[None, :, 2:])
    return np.prod(np.clip(bottom_right - top_left, 0.0, None), axis=2)


def _area(boxes: np.ndarray) -> np.ndarray:
    return (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection over union of every box of ``a`` [N, 4] with every box of ``b`` [M, 4]
    -> [N, M]."""
    inter = _intersection(a, b)
    union = _area(a)[:, None] + _area(b)[None, :] - inter
    return np.where(union > 0, inter / np.maximum(union, 1e-12), 0.0)


def coverage_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The fraction of each box of ``a`` covered by each box of ``b``: |a ∩ b| / |a| -> [N, M].

    Asymmetric on purpose: a small person far behind the target covers little of the target's box
    (the target's crop is clean) but most of its own box is covered by the target (its crop is not).
    """
    return _intersection(a, b) / np.maximum(_area(a)[:, None], 1e-12)


def iou(a: Sequence[float], b: Sequence[float]) -> float:
    """IoU of two boxes."""
    return float(iou_matrix(as_boxes([a], "a"), as_boxes([b], "b"))[0, 0])
