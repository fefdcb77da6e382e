"""``ground_truth``: person masks from an instance-id image (the simulator; tests and demo only)."""
from collections import abc
from typing import Iterable, List, Optional

import numpy as np

from followme.core.checks import check_int
from followme.core.perception.segmentation.base import (
    PersonInstance,
    Segmenter,
    check_rgb,
    mask_box,
)


class GroundTruthSegmenter(Segmenter):
    """Masks from an instance-id image (0 = background, every other id one person), score 1.0.

    ``ignore_ids`` are ids that are not persons (or not wanted); ``min_pixels`` drops tiny
    fragments. Use :meth:`segment_ids`, or :meth:`segment` with ``instance_ids=``.
    """

    name = "ground_truth"

    def __init__(self, ignore_ids: Iterable[int] = (), min_pixels: int = 1):
        if isinstance(ignore_ids, (str, bytes)) or not isinstance(ignore_ids, abc.Iterable):
            raise ValueError(f"ignore_ids must be a list of instance ids, got {ignore_ids!r}")
        self.ignore_ids = frozenset(check_int("ignore_ids[]", i) for i in ignore_ids)
        self.min_pixels = check_int("min_pixels", min_pixels, low=1)

    def segment_ids(self, instance_ids: np.ndarray) -> List[PersonInstance]:
        """One instance per id present in ``instance_ids`` (HxW integer), by ascending id."""
        if not isinstance(instance_ids, np.ndarray) or instance_ids.ndim != 2 \
                or not np.issubdtype(instance_ids.dtype, np.integer) or instance_ids.size == 0:
            desc = (f"{instance_ids.dtype} {instance_ids.shape}"
                    if isinstance(instance_ids, np.ndarray) else type(instance_ids).__name__)
            raise ValueError(f"instance_ids must be an HxW integer id image, got {desc}")
        persons = []
        for pid in np.unique(instance_ids):
            if pid == 0 or int(pid) in self.ignore_ids:
                continue
            mask = instance_ids == pid
            if mask.sum() >= self.min_pixels:
                persons.append(PersonInstance(mask=mask, box=mask_box(mask), score=1.0))
        return persons

    def segment(self, rgb: np.ndarray,
                instance_ids: Optional[np.ndarray] = None) -> List[PersonInstance]:
        """Like :meth:`segment_ids`; ``rgb`` is only checked for its size."""
        check_rgb(rgb)
        if instance_ids is None:
            raise ValueError("instance_ids is required by the ground_truth segmenter")
        if (getattr(instance_ids, "shape", None) is not None
                and instance_ids.shape[:2] != rgb.shape[:2]):
            raise ValueError(f"instance_ids shape {instance_ids.shape} does not match rgb "
                             f"{rgb.shape[:2]}")
        return self.segment_ids(instance_ids)
