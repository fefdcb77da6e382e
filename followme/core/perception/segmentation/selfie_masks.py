"""Person masks inside detector boxes: MediaPipe selfie segmentation run on each padded box.

Shared by the box detectors that have no mask head of their own (``hog_selfie``, ``yolox``): the
box is grown by ``box_padding`` of its size on each side, MediaPipe's selfie segmentation (legacy
``mediapipe.solutions`` API, model in the mediapipe 0.10.21 wheel) gives a probability map of that
crop, and the pixels above ``mask_threshold`` are the person. A box whose mask covers less than
``min_mask_fraction`` of it is dropped (the model sees no person there).
"""

import logging
import math
from typing import List, Sequence, Tuple

import numpy as np

from followme.core.checks import check_int
from followme.core.perception.segmentation.base import PersonInstance

log = logging.getLogger(__name__)

Box = Tuple[float, float, float, float]


class SelfieMasks:
    """MediaPipe selfie segmentation (``model_selection`` 0 general 256x256, 1 landscape 144x256)
    inside boxes; :meth:`close` frees the graph."""

    def __init__(self, model_selection: int = 0):
        model_selection = check_int("model_selection", model_selection, 0, 1)
        from mediapipe.python.solutions import selfie_segmentation

        self._selfie = selfie_segmentation.SelfieSegmentation(model_selection=model_selection)

    @property
    def closed(self) -> bool:
        return self._selfie is None

    def close(self) -> None:
        """Close the MediaPipe graph."""
        if self._selfie is not None:
            self._selfie.close()
            self._selfie = None

    def mask(
        self, rgb: np.ndarray, box: Box, box_padding: float, mask_threshold: float
    ) -> np.ndarray:
        """The HxW bool mask of the person in ``box`` of ``rgb`` (the model on the padded box)."""
        if self._selfie is None:
            raise RuntimeError("SelfieMasks is closed")
        height, width = rgb.shape[:2]
        pad_w = (box[2] - box[0]) * box_padding
        pad_h = (box[3] - box[1]) * box_padding
        x0, y0 = int(max(0, math.floor(box[0] - pad_w))), int(max(0, math.floor(box[1] - pad_h)))
        x1, y1 = (
            int(min(width, math.ceil(box[2] + pad_w))),
            int(min(height, math.ceil(box[3] + pad_h))),
        )
        prob = self._selfie.process(np.ascontiguousarray(rgb[y0:y1, x0:x1])).segmentation_mask
        mask = np.zeros((height, width), dtype=bool)
        mask[y0:y1, x0:x1] = prob > mask_threshold
        return mask

    def persons(
        self,
        rgb: np.ndarray,
        detections: Sequence[Tuple[Box, float]],
        box_padding: float,
        mask_threshold: float,
        min_mask_fraction: float,
        backend: str,
    ) -> List[PersonInstance]:
        """A :class:`PersonInstance` per ``(box, score)`` whose mask covers enough of its box."""
        persons = []
        for box, score in detections:
            mask = self.mask(rgb, box, box_padding, mask_threshold)
            if mask.sum() < min_mask_fraction * (box[2] - box[0]) * (box[3] - box[1]):
                log.debug(
                    "%s: dropped box %s (score %.2f): mask covers too little", backend, box, score
                )
                continue
            persons.append(PersonInstance(mask=mask, box=box, score=score))
        log.debug("%s: %d persons", backend, len(persons))
        return persons
