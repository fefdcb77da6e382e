"""What every segmenter shares: PersonInstance, the Segmenter interface and box / image checks."""
import abc
import logging
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from followme.core.checks import check_number

log = logging.getLogger(__name__)


PAD_VALUE = 114  # grey used for letterbox and border padding (the YOLO convention)


@dataclass
class PersonInstance:
    """One person in one image: HxW bool mask, (x0, y0, x1, y1) float box (x1, y1 exclusive,
    clipped to the image) and the detector's confidence in [0, 1]."""

    mask: np.ndarray
    box: Tuple[float, float, float, float]
    score: float


def check_rgb(rgb: np.ndarray, name: str = "rgb") -> np.ndarray:
    """Return ``rgb`` if it is an HxWx3 uint8 array, else raise ValueError naming ``name``."""
    if not isinstance(rgb, np.ndarray) or rgb.dtype != np.uint8 or rgb.ndim != 3 \
            or rgb.shape[2] != 3 or rgb.shape[0] == 0 or rgb.shape[1] == 0:
        desc = f"{rgb.dtype} {rgb.shape}" if isinstance(rgb, np.ndarray) else type(rgb).__name__
        raise ValueError(f"{name} must be an HxWx3 uint8 RGB image, got {desc}")
    return rgb


def clip_box(box: Sequence[float], width: int, height: int) -> Tuple[float, float, float, float]:
    """Clip an (x0, y0, x1, y1) box to a width x height image."""
    x0, y0, x1, y1 = (float(v) for v in box)
    return (min(max(x0, 0.0), width), min(max(y0, 0.0), height),
            min(max(x1, 0.0), width), min(max(y1, 0.0), height))


def mask_box(mask: np.ndarray) -> Optional[Tuple[float, float, float, float]]:
    """The tight (x0, y0, x1, y1) box of a bool mask, exclusive ends; None if the mask is empty."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return (float(cols[0]), float(rows[0]), float(cols[-1] + 1), float(rows[-1] + 1))


class Segmenter(abc.ABC):
    """Finds the persons in an RGB image; a backend is chosen by :attr:`name`.

    Usable as a context manager; :meth:`close` frees whatever the backend holds.
    """

    name: str = ""
    #: the attribute holding the minimum detection score, None for backends without one
    score_attribute: Optional[str] = None

    @abc.abstractmethod
    def segment(self, rgb: np.ndarray) -> List[PersonInstance]:
        """The persons in ``rgb`` (HxWx3 uint8, RGB order), sorted by descending score."""

    @property
    def score_threshold_value(self) -> Optional[float]:
        """The minimum detection score in use, or None when the backend has none."""
        return None if self.score_attribute is None else float(getattr(self, self.score_attribute))

    def set_score_threshold(self, value: float) -> bool:
        """Change the minimum detection score (e.g. live from dynamic_reconfigure).

        Returns False, changing nothing, for a backend without one (ground_truth).
        """
        if self.score_attribute is None:
            return False
        setattr(self, self.score_attribute, check_number("score_threshold", value, 0.0, 1.0 - 1e-6))
        return True

    def close(self) -> None:  # noqa: B027 (optional hook: most backends hold nothing to release)
        """Release the backend's resources (a no-op unless overridden)."""

    def __enter__(self) -> "Segmenter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
