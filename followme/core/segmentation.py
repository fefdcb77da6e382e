"""Person instance segmentation: one boolean mask, box and score per person in an RGB image.

Every backend implements :class:`Segmenter` (``segment(rgb) -> [PersonInstance]``, persons only,
sorted by descending score) and is built by name with :func:`make_segmenter`:

``hog_selfie`` (default, CPU, offline)
    OpenCV's HOG + linear-SVM people detector (Dalal & Triggs, ``cv2.HOGDescriptor``) finds the
    boxes on an image downscaled to ``working_width`` pixels and padded by ``border`` (so that a
    person whose legs or head are cut by the image edge, as at 1.5 m from a robot's head camera,
    still fits the 64x128 detection window); the raw window hits go through NMS. MediaPipe selfie
    segmentation (legacy ``mediapipe.solutions`` API, model shipped in the mediapipe 0.10.21 wheel)
    then runs inside each padded box and its probability map, thresholded, is the mask.
``yolo_onnx`` (the real-time backend on a robot, onnxruntime on CUDA when present, else CPU)
    A YOLOv8 / YOLO11 instance-segmentation model exported to ONNX by the user (weights are never
    downloaded at run time)::

        pip install ultralytics && yolo export model=yolov8n-seg.pt format=onnx imgsz=640

    Layout: input ``[1, 3, H, W]`` RGB in [0, 1]; ``output0`` ``[1, 4 + nc + nm, N]`` (cx, cy, w, h
    in input pixels, nc class scores, nm mask coefficients), ``output1`` ``[1, nm, mh, mw]``
    prototypes; mask = sigmoid(coefficients @ prototypes), cropped to the box.
``ground_truth`` (tests and the simulator)
    Masks from an instance-id image (0 = background, every other id one person), score 1.
"""
import abc
import logging
import math
import os
from dataclasses import dataclass
from typing import Callable, Dict, Iterable, List, Optional, Sequence, Tuple

import cv2
import numpy as np

log = logging.getLogger(__name__)

PAD_VALUE = 114  # grey used for letterbox and border padding (the YOLO convention)
YOLO_EXPORT_HINT = ("export one with ultralytics: `pip install ultralytics && "
                    "yolo export model=yolov8n-seg.pt format=onnx imgsz=640` "
                    "(or yolo11n-seg.pt), then pass its path as model_path")


@dataclass
class PersonInstance:
    """One person in one image: HxW bool mask, (x0, y0, x1, y1) float box (x1, y1 exclusive,
    clipped to the image) and the detector's confidence in [0, 1]."""

    mask: np.ndarray
    box: Tuple[float, float, float, float]
    score: float


def check_rgb(rgb, name: str = "rgb") -> np.ndarray:
    """Return ``rgb`` if it is an HxWx3 uint8 array, else raise ValueError naming ``name``."""
    if not isinstance(rgb, np.ndarray) or rgb.dtype != np.uint8 or rgb.ndim != 3 \
            or rgb.shape[2] != 3 or rgb.shape[0] == 0 or rgb.shape[1] == 0:
        desc = f"{rgb.dtype} {rgb.shape}" if isinstance(rgb, np.ndarray) else type(rgb).__name__
        raise ValueError(f"{name} must be an HxWx3 uint8 RGB image, got {desc}")
    return rgb


def _check_range(name: str, value, low: float, high: float) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not low <= value <= high:
        raise ValueError(f"{name} must be a number in [{low}, {high}], got {value!r}")
    return float(value)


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
        setattr(self, self.score_attribute, _check_range("score_threshold", value, 0.0, 1.0 - 1e-6))
        return True

    def close(self) -> None:
        """Release the backend's resources (a no-op unless overridden)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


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

    score_attribute = "score_threshold"

    @property
    def _hit_threshold(self) -> float:
        """The HOG SVM margin whose logistic score is ``score_threshold``."""
        return math.log(max(self.score_threshold, 1e-6) / (1.0 - self.score_threshold))

    def __init__(self, working_width: int = 320, border: float = 0.25, win_stride: int = 8,
                 scale: float = 1.05, score_threshold: float = 0.6, nms_threshold: float = 0.4,
                 containment_threshold: float = 0.7, box_padding: float = 0.1, mask_threshold: float = 0.5,
                 min_mask_fraction: float = 0.1, model_selection: int = 0):
        if not isinstance(working_width, int) or working_width < 64:
            raise ValueError(f"working_width must be an int >= 64, got {working_width!r}")
        if not isinstance(win_stride, int) or win_stride < 1 or 8 % win_stride:
            raise ValueError(f"win_stride must be 1, 2, 4 or 8, got {win_stride!r}")
        if model_selection not in (0, 1):
            raise ValueError(f"model_selection must be 0 or 1, got {model_selection!r}")
        self.working_width = working_width
        self.border = _check_range("border", border, 0.0, 1.0)
        self.win_stride = win_stride
        self.scale = _check_range("scale", scale, 1.001, 2.0)
        self.score_threshold = _check_range("score_threshold", score_threshold, 0.0, 1.0 - 1e-6)
        self.nms_threshold = _check_range("nms_threshold", nms_threshold, 0.0, 1.0)
        self.containment_threshold = _check_range("containment_threshold", containment_threshold,
                                                  0.0, 1.0)
        self.box_padding = _check_range("box_padding", box_padding, 0.0, 1.0)
        self.mask_threshold = _check_range("mask_threshold", mask_threshold, 0.0, 1.0)
        self.min_mask_fraction = _check_range("min_mask_fraction", min_mask_fraction, 0.0, 1.0)
        self._hog = cv2.HOGDescriptor()
        self._hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
        from mediapipe.python.solutions import selfie_segmentation
        self._selfie = selfie_segmentation.SelfieSegmentation(model_selection=model_selection)

    def close(self) -> None:
        """Close the MediaPipe graph."""
        if self._selfie is not None:
            self._selfie.close()
            self._selfie = None

    def detect(self, rgb: np.ndarray) -> List[Tuple[Tuple[float, float, float, float], float]]:
        """HOG person boxes ``[(box, score)]`` in image pixels after NMS, best first."""
        check_rgb(rgb)
        height, width = rgb.shape[:2]
        factor = min(1.0, self.working_width / width)
        small = rgb if factor == 1.0 else cv2.resize(
            rgb, (max(1, round(width * factor)), max(1, round(height * factor))),
            interpolation=cv2.INTER_AREA)
        pad_y = int(round(self.border * small.shape[0]))
        pad_x = pad_y // 2
        fx, fy = small.shape[1] / width, small.shape[0] / height
        padded = cv2.copyMakeBorder(np.ascontiguousarray(small[..., ::-1]), pad_y, pad_y, pad_x,
                                    pad_x, cv2.BORDER_CONSTANT, value=(PAD_VALUE,) * 3)
        stride = (self.win_stride, self.win_stride)
        rects, weights = self._hog.detectMultiScale(
            padded, hitThreshold=self._hit_threshold, winStride=stride, padding=(8, 8),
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
                   (x + w * (1 - self._MARGIN_X) - pad_x) / fx, (y + h * (1 - self._MARGIN_Y) - pad_y) / fy)
            box = clip_box(box, width, height)
            if box[2] - box[0] >= 1 and box[3] - box[1] >= 1:
                found.append((box, float(scores[i])))
        return self._drop_contained(found)

    def _drop_contained(self, found):
        def area(box):
            return (box[2] - box[0]) * (box[3] - box[1])

        kept = []
        for box, score in sorted(found, key=lambda item: -area(item[0])):
            inside = max((max(0.0, min(box[2], k[2]) - max(box[0], k[0]))
                          * max(0.0, min(box[3], k[3]) - max(box[1], k[1])) for k, _ in kept), default=0.0)
            if inside < self.containment_threshold * area(box):
                kept.append((box, score))
        return sorted(kept, key=lambda item: -item[1])

    def _mask(self, rgb: np.ndarray, box: Tuple[float, float, float, float]) -> np.ndarray:
        height, width = rgb.shape[:2]
        pad_w = (box[2] - box[0]) * self.box_padding
        pad_h = (box[3] - box[1]) * self.box_padding
        x0, y0 = int(max(0, math.floor(box[0] - pad_w))), int(max(0, math.floor(box[1] - pad_h)))
        x1, y1 = int(min(width, math.ceil(box[2] + pad_w))), int(min(height, math.ceil(box[3] + pad_h)))
        prob = self._selfie.process(np.ascontiguousarray(rgb[y0:y1, x0:x1])).segmentation_mask
        mask = np.zeros((height, width), dtype=bool)
        mask[y0:y1, x0:x1] = prob > self.mask_threshold
        return mask

    def segment(self, rgb: np.ndarray) -> List[PersonInstance]:
        """HOG boxes, then a selfie-segmentation mask inside each padded box."""
        if self._selfie is None:
            raise RuntimeError("HogSelfieSegmenter is closed")
        persons = []
        for box, score in self.detect(rgb):
            mask = self._mask(rgb, box)
            area = (box[2] - box[0]) * (box[3] - box[1])
            if mask.sum() < self.min_mask_fraction * area:
                log.debug("dropped HOG box %s (score %.2f): mask covers too little", box, score)
                continue
            persons.append(PersonInstance(mask=mask, box=box, score=score))
        log.debug("hog_selfie: %d persons", len(persons))
        return persons


def letterbox(rgb: np.ndarray, size: Tuple[int, int]) -> Tuple[np.ndarray, float, Tuple[int, int]]:
    """Resize keeping the aspect ratio and pad with grey 114 to ``size`` (height, width), as
    ultralytics does; returns the image, the scale and the (left, top) padding."""
    height, width = rgb.shape[:2]
    ratio = min(size[0] / height, size[1] / width)
    new_w, new_h = int(round(width * ratio)), int(round(height * ratio))
    dw, dh = (size[1] - new_w) / 2.0, (size[0] - new_h) / 2.0
    top, bottom = int(round(dh - 0.1)), int(round(dh + 0.1))
    left, right = int(round(dw - 0.1)), int(round(dw + 0.1))
    image = rgb if (new_w, new_h) == (width, height) else cv2.resize(
        rgb, (new_w, new_h), interpolation=cv2.INTER_LINEAR)
    image = cv2.copyMakeBorder(image, top, bottom, left, right, cv2.BORDER_CONSTANT,
                               value=(PAD_VALUE,) * 3)
    return image, ratio, (left, top)


class YoloOnnxSegmenter(Segmenter):
    """A YOLOv8 / YOLO11-seg ONNX export run by onnxruntime (CUDA provider when present, else CPU).

    Parameters
    ----------
    model_path: the .onnx file (see the module docstring for the one-line export).
    conf_threshold: minimum class score in [0, 1].
    nms_threshold: IoU above which a lower-scoring box of the same class is suppressed.
    classes: class ids kept (COCO person = 0); a box is kept when its best class is one of them.
    input_size: (height, width) or an int; None takes it from the model's input (640 if dynamic).
    mask_threshold: sigmoid(coefficients @ prototypes) above which a pixel is the person.
    providers: onnxruntime providers; None = CUDA if available, then CPU.
    num_threads: onnxruntime intra-op threads (0 = its default).
    """

    name = "yolo_onnx"

    score_attribute = "conf_threshold"

    def __init__(self, model_path: str, conf_threshold: float = 0.25, nms_threshold: float = 0.45,
                 classes: Iterable[int] = (0,), input_size=None, mask_threshold: float = 0.5,
                 providers: Optional[Sequence[str]] = None, num_threads: int = 0):
        if not isinstance(model_path, (str, os.PathLike)) or not os.path.isfile(model_path):
            raise FileNotFoundError(f"model_path: no ONNX model at {model_path!r}; {YOLO_EXPORT_HINT}")
        self.conf_threshold = _check_range("conf_threshold", conf_threshold, 0.0, 1.0)
        self.nms_threshold = _check_range("nms_threshold", nms_threshold, 0.0, 1.0)
        self.mask_threshold = _check_range("mask_threshold", mask_threshold, 0.0, 1.0)
        self.classes = tuple(int(c) for c in classes)
        if not self.classes or min(self.classes) < 0:
            raise ValueError(f"classes must be non-negative class ids, got {classes!r}")
        if not isinstance(num_threads, int) or num_threads < 0:
            raise ValueError(f"num_threads must be an int >= 0, got {num_threads!r}")
        import onnxruntime as ort
        if providers is None:
            providers = [p for p in ("CUDAExecutionProvider", "CPUExecutionProvider")
                         if p in ort.get_available_providers()]
        options = ort.SessionOptions()
        options.intra_op_num_threads = num_threads
        self._session = ort.InferenceSession(os.fspath(model_path), sess_options=options,
                                             providers=list(providers))
        inputs, outputs = self._session.get_inputs(), self._session.get_outputs()
        if len(inputs) != 1 or len(inputs[0].shape) != 4 or len(outputs) < 2:
            raise ValueError(f"model_path: {model_path} is not a YOLO-seg export (one [1,3,H,W] "
                             f"input, outputs output0 and output1 expected)")
        self._input_name = inputs[0].name
        self.input_size = self._input_size(inputs[0].shape[2:], input_size)
        log.info("yolo_onnx: %s, input %s, providers %s", model_path, self.input_size,
                 self._session.get_providers())

    @staticmethod
    def _input_size(model_hw, requested) -> Tuple[int, int]:
        fixed = all(isinstance(v, int) and v > 0 for v in model_hw)
        if requested is None:
            return tuple(model_hw) if fixed else (640, 640)
        size = (requested, requested) if isinstance(requested, int) else tuple(requested)
        if len(size) != 2 or not all(isinstance(v, int) and v > 0 and v % 32 == 0 for v in size):
            raise ValueError(f"input_size must be an int or (height, width), multiples of 32, "
                             f"got {requested!r}")
        if fixed and size != tuple(model_hw):
            raise ValueError(f"input_size {size} differs from the model's fixed input {tuple(model_hw)}")
        return size

    def close(self) -> None:
        """Drop the onnxruntime session."""
        self._session = None

    def segment(self, rgb: np.ndarray) -> List[PersonInstance]:
        """Letterbox, run the model, decode boxes/classes/masks and undo the letterbox."""
        check_rgb(rgb)
        if self._session is None:
            raise RuntimeError("YoloOnnxSegmenter is closed")
        image, ratio, (left, top) = letterbox(rgb, self.input_size)
        blob = np.ascontiguousarray(image.transpose(2, 0, 1)[None], dtype=np.float32) / 255.0
        preds, protos = self._session.run(None, {self._input_name: blob})[:2]
        return self.decode(preds, protos, rgb.shape[:2], ratio, (left, top))

    def decode(self, preds: np.ndarray, protos: np.ndarray, image_hw: Tuple[int, int],
               ratio: float, pad: Tuple[int, int]) -> List[PersonInstance]:
        """Turn raw ``output0`` [1, 4+nc+nm, N] and ``output1`` [1, nm, mh, mw] into persons."""
        if preds.ndim != 3 or protos.ndim != 4 or preds.shape[1] <= 4 + protos.shape[1]:
            raise ValueError(f"preds/protos: not the YOLO-seg layout: {preds.shape}, {protos.shape}")
        num_masks, proto_h, proto_w = protos.shape[1:]
        rows = preds[0].T.astype(np.float64)                      # N x (4 + nc + nm)
        class_scores = rows[:, 4:rows.shape[1] - num_masks]
        class_ids = class_scores.argmax(axis=1)
        scores = class_scores[np.arange(len(rows)), class_ids]
        keep = (scores >= self.conf_threshold) & np.isin(class_ids, self.classes)
        rows, class_ids, scores = rows[keep], class_ids[keep], scores[keep]
        if len(rows) == 0:
            return []
        xywh = np.column_stack([rows[:, 0] - rows[:, 2] / 2, rows[:, 1] - rows[:, 3] / 2,
                                rows[:, 2], rows[:, 3]])
        order = np.asarray(cv2.dnn.NMSBoxesBatched(
            xywh.tolist(), scores.tolist(), class_ids.tolist(), self.conf_threshold,
            self.nms_threshold), dtype=int).ravel()
        order = order[np.argsort(-scores[order], kind="stable")]
        coeffs = rows[order, rows.shape[1] - num_masks:]
        logits = coeffs @ protos[0].reshape(num_masks, -1).astype(np.float64)
        probs = (1.0 / (1.0 + np.exp(-logits))).reshape(-1, proto_h, proto_w).astype(np.float32)
        in_h, in_w = self.input_size
        height, width = image_hw
        left, top = pad
        content = (slice(top, top + int(round(height * ratio))),
                   slice(left, left + int(round(width * ratio))))
        persons = []
        for prob, i in zip(probs, order):
            x, y, w, h = xywh[i]
            box = clip_box(((x - left) / ratio, (y - top) / ratio,
                            (x + w - left) / ratio, (y + h - top) / ratio), width, height)
            full = cv2.resize(prob, (in_w, in_h), interpolation=cv2.INTER_LINEAR)[content]
            mask = cv2.resize(full, (width, height), interpolation=cv2.INTER_LINEAR) > self.mask_threshold
            inside = np.zeros_like(mask)
            inside[int(math.floor(box[1])):int(math.ceil(box[3])),
                   int(math.floor(box[0])):int(math.ceil(box[2]))] = True
            persons.append(PersonInstance(mask=mask & inside, box=box, score=float(scores[i])))
        log.debug("yolo_onnx: %d persons", len(persons))
        return persons


class GroundTruthSegmenter(Segmenter):
    """Masks from an instance-id image (0 = background, every other id one person), score 1.0.

    ``ignore_ids`` are ids that are not persons (or not wanted); ``min_pixels`` drops tiny
    fragments. Use :meth:`segment_ids`, or :meth:`segment` with ``instance_ids=``.
    """

    name = "ground_truth"

    def __init__(self, ignore_ids: Iterable[int] = (), min_pixels: int = 1):
        if not isinstance(min_pixels, int) or min_pixels < 1:
            raise ValueError(f"min_pixels must be an int >= 1, got {min_pixels!r}")
        self.ignore_ids = frozenset(int(i) for i in ignore_ids)
        self.min_pixels = min_pixels

    def segment_ids(self, instance_ids: np.ndarray) -> List[PersonInstance]:
        """One instance per id present in ``instance_ids`` (HxW integer), by ascending id."""
        if not isinstance(instance_ids, np.ndarray) or instance_ids.ndim != 2 \
                or not np.issubdtype(instance_ids.dtype, np.integer) or instance_ids.size == 0:
            desc = (f"{instance_ids.dtype} {instance_ids.shape}" if isinstance(instance_ids, np.ndarray)
                    else type(instance_ids).__name__)
            raise ValueError(f"instance_ids must be an HxW integer id image, got {desc}")
        persons = []
        for pid in np.unique(instance_ids):
            if pid == 0 or int(pid) in self.ignore_ids:
                continue
            mask = instance_ids == pid
            if mask.sum() >= self.min_pixels:
                persons.append(PersonInstance(mask=mask, box=mask_box(mask), score=1.0))
        return persons

    def segment(self, rgb: np.ndarray, instance_ids: Optional[np.ndarray] = None) -> List[PersonInstance]:
        """Like :meth:`segment_ids`; ``rgb`` is only checked for its size."""
        check_rgb(rgb)
        if instance_ids is None:
            raise ValueError("instance_ids is required by the ground_truth segmenter")
        if getattr(instance_ids, "shape", None) is not None and instance_ids.shape[:2] != rgb.shape[:2]:
            raise ValueError(f"instance_ids shape {instance_ids.shape} does not match rgb {rgb.shape[:2]}")
        return self.segment_ids(instance_ids)


BACKENDS: Dict[str, Callable[..., Segmenter]] = {
    HogSelfieSegmenter.name: HogSelfieSegmenter,
    YoloOnnxSegmenter.name: YoloOnnxSegmenter,
    GroundTruthSegmenter.name: GroundTruthSegmenter,
}


def make_segmenter(name: str, **params) -> Segmenter:
    """Build the backend called ``name`` with its keyword parameters."""
    if name not in BACKENDS:
        raise ValueError(f"name: unknown segmenter {name!r}; valid: {', '.join(sorted(BACKENDS))}")
    return BACKENDS[name](**params)
