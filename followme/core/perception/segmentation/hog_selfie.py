"""``hog_selfie``: OpenCV HOG people boxes + MediaPipe selfie segmentation in each box
(CPU, offline)."""
import logging
import math
from typing import List, Tuple

import cv2
import numpy as np

from followme.core.checks import check_int, check_number
from followme.core.perception.segmentation.base import (
    PAD_VALUE,
    PersonInstance,
    Segmenter,
    check_rgb,
    clip_box,
)
from followme.core.perception.segmentation.selfie_masks import SelfieMasks

log = logging.getLogger(__name__)


class HogSelfieSegmenter(Segmenter):
    """OpenCV HOG people boxes + MediaPipe selfie segmentation inside each padded box (CPU).

    Parameters
    ----------
    working_width: the image is downscaled to this width (never upscaled) for HOG; boxes are
        scaled back. HOG needs a person about 96 px tall at this resolution: 320 px on a 640x480
        camera reaches about 4 m.
    border: fraction of the working height padded (grey) above and below, half of it left and
        right, so persons cut by the image edge still fit the detection window.
    win_stride, scale: HOG sliding-window stride (px) and pyramid scale step.
    score_threshold: minimum score in [0, 1]. HOG returns the raw linear-SVM decision value s of
        each window (s = 0 on the separating hyperplane); the score is the logistic
        ``1 / (1 + exp(-s))``, so s = 0 -> 0.5 and the threshold is applied to HOG as s >= logit.
    nms_threshold: IoU above which a lower-scoring window is suppressed.
    containment_threshold: a box lying this much (intersection / its own area) inside a larger
        kept box is dropped: the window on the legs of a person cut by the image edge.
    box_padding: fraction of the box's width/height added on each side of the crop that
        MediaPipe segments.
    mask_threshold: selfie-segmentation probability above which a pixel is the person.
    min_mask_fraction: a detection whose mask covers less than this fraction of its box is
        dropped (the selfie model sees no person there).
    model_selection: MediaPipe selfie model, 0 general (256x256) or 1 landscape (144x256).
    """

    name = "hog_selfie"
    # Dalal & Triggs' 64x128 training windows hold the person with a 16 px margin on every side:
    # the returned box is the window minus that margin, i.e. the person's extent.
    _MARGIN_X = 16.0 / 64.0
    _MARGIN_Y = 16.0 / 128.0
    _WINDOW = (64, 128)          # cv2.HOGDescriptor()'s default people detector window (w, h)
    _HOG_PADDING = (8, 8)        # detectMultiScale's padding (x, y)

    score_attribute = "score_threshold"

    @property
    def _hit_threshold(self) -> float:
        """The HOG SVM margin whose logistic score is ``score_threshold``."""
        return math.log(max(self.score_threshold, 1e-6) / (1.0 - self.score_threshold))

    def __init__(self, working_width: int = 320, border: float = 0.25, win_stride: int = 8,
                 scale: float = 1.05, score_threshold: float = 0.6, nms_threshold: float = 0.4,
                 containment_threshold: float = 0.7, box_padding: float = 0.1,
                 mask_threshold: float = 0.5, min_mask_fraction: float = 0.1,
                 model_selection: int = 0):
        if win_stride not in (1, 2, 4, 8) or isinstance(win_stride, bool):
            raise ValueError(f"win_stride must be 1, 2, 4 or 8, got {win_stride!r}")
        self.working_width = check_int("working_width", working_width, low=64)
        self.border = check_number("border", border, 0.0, 1.0)
        self.win_stride = int(win_stride)
        self.scale = check_number("scale", scale, 1.001, 2.0)
        self.score_threshold = check_number("score_threshold", score_threshold, 0.0, 1.0 - 1e-6)
        self.nms_threshold = check_number("nms_threshold", nms_threshold, 0.0, 1.0)
        self.containment_threshold = check_number("containment_threshold", containment_threshold,
                                                  0.0, 1.0)
        self.box_padding = check_number("box_padding", box_padding, 0.0, 1.0)
        self.mask_threshold = check_number("mask_threshold", mask_threshold, 0.0, 1.0)
        self.min_mask_fraction = check_number("min_mask_fraction", min_mask_fraction, 0.0, 1.0)
        self._hog = cv2.HOGDescriptor()
        self._hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
        self._masks = SelfieMasks(model_selection)

    def close(self) -> None:
        """Close the MediaPipe graph."""
        self._masks.close()

    def working_size(self, width: int, height: int) -> Tuple[Tuple[int, int], int, int]:
        """What HOG gets for a ``width`` x ``height`` image: ((w, h) after scaling to
        ``working_width``, vertical border, horizontal border), in pixels."""
        factor = min(1.0, self.working_width / width)
        small = ((width, height) if factor == 1.0
                 else (max(1, round(width * factor)), max(1, round(height * factor))))
        pad_y = int(round(self.border * small[1]))
        return small, pad_y, pad_y // 2

    def check_size(self, rgb: np.ndarray) -> None:
        """ValueError unless one HOG detection window fits the image as HOG gets it.

        OpenCV's ``detectMultiScale`` reads outside the image (SIGSEGV / SIGABRT, issue 18) or
        asserts when not even one 64x128 window fits the image plus its (8, 8) padding; such an
        image could not show a detection anyway.
        """
        height, width = rgb.shape[:2]
        (small_w, small_h), pad_y, pad_x = self.working_size(width, height)
        seen = (small_w + 2 * pad_x, small_h + 2 * pad_y)
        need = (self._WINDOW[0] - 2 * self._HOG_PADDING[0],
                self._WINDOW[1] - 2 * self._HOG_PADDING[1])
        if seen[0] < need[0] or seen[1] < need[1]:
            raise ValueError(f"rgb: a {width}x{height} image is too small for hog_selfie: HOG sees "
                             f"it as {seen[0]}x{seen[1]} (working_width {self.working_width}, "
                             f"border {self.border:g}) and needs >= {need[0]}x{need[1]} for one "
                             f"{self._WINDOW[0]}x{self._WINDOW[1]} detection window")

    def detect(self, rgb: np.ndarray) -> List[Tuple[Tuple[float, float, float, float], float]]:
        """HOG person boxes ``[(box, score)]`` in image pixels after NMS, best first."""
        check_rgb(rgb)
        self.check_size(rgb)
        height, width = rgb.shape[:2]
        factor = min(1.0, self.working_width / width)
        (small_w, small_h), pad_y, pad_x = self.working_size(width, height)
        small = (rgb if factor == 1.0
                 else cv2.resize(rgb, (small_w, small_h), interpolation=cv2.INTER_AREA))
        fx, fy = small.shape[1] / width, small.shape[0] / height
        padded = cv2.copyMakeBorder(np.ascontiguousarray(small[..., ::-1]), pad_y, pad_y, pad_x,
                                    pad_x, cv2.BORDER_CONSTANT, value=(PAD_VALUE,) * 3)
        stride = (self.win_stride, self.win_stride)
        rects, weights = self._hog.detectMultiScale(
            padded, hitThreshold=self._hit_threshold, winStride=stride, padding=self._HOG_PADDING,
            scale=self.scale, groupThreshold=0)
        if len(rects) == 0:
            return []
        rects = np.asarray(rects, dtype=np.float64).reshape(-1, 4)
        scores = 1.0 / (1.0 + np.exp(-np.asarray(weights, dtype=np.float64).ravel()))
        keep = np.asarray(cv2.dnn.NMSBoxes(rects.tolist(), scores.tolist(), self.score_threshold,
                                           self.nms_threshold), dtype=int).ravel()
        found = []
        for i in keep:
            x, y, w, h = rects[i]
            box = ((x + w * self._MARGIN_X - pad_x) / fx, (y + h * self._MARGIN_Y - pad_y) / fy,
                   (x + w * (1 - self._MARGIN_X) - pad_x) / fx,
                   (y + h * (1 - self._MARGIN_Y) - pad_y) / fy)
            box = clip_box(box, width, height)
            if box[2] - box[0] >= 1 and box[3] - box[1] >= 1:
                found.append((box, float(scores[i])))
        return self._drop_contained(found)

    def _drop_contained(self, found):
        def area(box: Tuple[float, float, float, float]) -> float:
            return (box[2] - box[0]) * (box[3] - box[1])

        kept = []
        for box, score in sorted(found, key=lambda item: -area(item[0])):
            inside = max((max(0.0, min(box[2], k[2]) - max(box[0], k[0]))
                          * max(0.0, min(box[3], k[3]) - max(box[1], k[1])) for k, _ in kept),
                         default=0.0)
            if inside < self.containment_threshold * area(box):
                kept.append((box, score))
        return sorted(kept, key=lambda item: -item[1])

    def segment(self, rgb: np.ndarray) -> List[PersonInstance]:
        """HOG boxes, then a selfie-segmentation mask inside each padded box (selfie_masks)."""
        if self._masks.closed:
            raise RuntimeError("HogSelfieSegmenter is closed")
        return self._masks.persons(rgb, self.detect(rgb), self.box_padding, self.mask_threshold,
                                   self.min_mask_fraction, self.name)
