"""What every Re-ID backend shares: masked crops, preprocessing, input checks, FeatureExtractor."""
import abc
import logging
import math
import os
from typing import Optional, Sequence, Tuple, Union

import cv2
import numpy as np

from followme.core.checks import check_int, check_point, check_positive

log = logging.getLogger(__name__)


IMAGENET_MEAN = (0.485, 0.456, 0.406)


IMAGENET_STD = (0.229, 0.224, 0.225)


def masked_crop(rgb: np.ndarray, mask: np.ndarray, box: Sequence[float],
                background: Union[int, Sequence[int]] = 0) -> np.ndarray:
    """The person's box cut from ``rgb`` with every pixel outside ``mask`` set to ``background``.

    ``rgb`` HxWx3 uint8, ``mask`` HxW bool (the whole image's instance mask), ``box`` =
    (x0, y0, x1, y1) in float pixels; the box is grown to whole pixels and clipped to the image.
    ``background`` is a grey level or an RGB triple (0 = the paper's image x mask).
    """
    rgb = np.asarray(rgb)
    mask = np.asarray(mask)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"rgb must be HxWx3, got shape {rgb.shape}")
    if mask.shape != rgb.shape[:2]:
        raise ValueError(f"mask must have the image's shape {rgb.shape[:2]}, got {mask.shape}")
    bx0, by0, bx1, by1 = check_point("box (x0, y0, x1, y1)", box, 4).tolist()
    height, width = mask.shape
    x0, y0 = max(math.floor(bx0), 0), max(math.floor(by0), 0)
    x1, y1 = min(math.ceil(bx1), width), min(math.ceil(by1), height)
    if x1 <= x0 or y1 <= y0:
        raise ValueError(f"box {(bx0, by0, bx1, by1)} has no pixels inside the "
                         f"{width}x{height} image")
    crop = rgb[y0:y1, x0:x1].copy()
    crop[~mask[y0:y1, x0:x1].astype(bool)] = background
    return crop


def preprocess(crops: Sequence[np.ndarray], input_size: Tuple[int, int],
               mean: Sequence[float], std: Sequence[float], bgr: bool = False) -> np.ndarray:
    """RGB uint8 crops -> float32 NCHW batch: resize to (height, width), /255, (x - mean) / std."""
    height, width = input_size
    batch = np.stack([cv2.resize(np.ascontiguousarray(c), (width, height),
                                 interpolation=cv2.INTER_LINEAR)
                      for c in crops])
    if bgr:
        batch = batch[..., ::-1]
    batch = (batch.astype(np.float32) / 255.0 - np.float32(mean)) / np.float32(std)
    return np.ascontiguousarray(batch.transpose(0, 3, 1, 2))


def check_input_size(input_size: Sequence[int]) -> Tuple[int, int]:
    """A network input size ``(height, width)`` of positive integers, else ValueError."""
    height, width = check_point("input_size (height, width)", input_size, 2)
    return (check_int("input_size height", height, low=1),
            check_int("input_size width", width, low=1))


def check_normalisation(name: str, values: Sequence[float]) -> Tuple[float, float, float]:
    """``mean`` or ``std`` of the input normalisation: one finite number per RGB channel,
    std > 0."""
    values = tuple(float(v) for v in check_point(f"{name} (one number per RGB channel)", values, 3))
    if name == "std":
        for channel, value in zip("RGB", values):
            check_positive(f"std of {channel}", value)
    return values


def check_weights_file(path: Optional[str], hint: str) -> str:
    """``path`` if it is an existing file, else FileNotFoundError followed by ``hint`` (where
    to get one)."""
    if path is None or not os.path.isfile(str(path)):
        raise FileNotFoundError(f"Re-ID weights file {path!r} does not exist. {hint}")
    return str(path)


class FeatureExtractor(abc.ABC):
    """A Re-ID backend: a batch of RGB uint8 person crops (any sizes) -> float32 ``[N, dim]``.

    Subclasses set ``name`` and ``dim`` and implement :meth:`_extract`, which gets at least one
    validated crop and runs the network once for the whole batch.
    """

    name: str = ""
    dim: int = 0

    def extract(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        """Features of ``crops`` as float32 ``[len(crops), dim]``; no crops -> shape
        ``(0, dim)``."""
        crops = list(crops)
        for i, crop in enumerate(crops):
            if not (isinstance(crop, np.ndarray) and crop.dtype == np.uint8 and crop.ndim == 3
                    and crop.shape[2] == 3 and crop.shape[0] > 0 and crop.shape[1] > 0):
                raise ValueError(f"crops[{i}] must be a non-empty RGB uint8 HxWx3 array, got "
                                 f"{getattr(crop, 'dtype', type(crop))} "
                                 f"{getattr(crop, 'shape', '')}")
        if not crops:
            return np.zeros((0, self.dim), dtype=np.float32)
        features = np.asarray(self._extract(crops), dtype=np.float32).reshape(len(crops), -1)
        if features.shape[1] != self.dim:
            raise RuntimeError(f"{self.name} produced {features.shape[1]}-d features, "
                               f"expected {self.dim}")
        return features

    @abc.abstractmethod
    def _extract(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        """The backend's forward for >= 1 validated crops."""
