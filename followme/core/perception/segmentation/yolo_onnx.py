"""``yolo_onnx``: a YOLOv8 / YOLO11 instance-segmentation ONNX export run by onnxruntime."""
import logging
import math
import os
from collections import abc
from typing import Iterable, List, Optional, Sequence, Tuple, Union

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

log = logging.getLogger(__name__)


YOLO_EXPORT_HINT = ("export one with ultralytics: `pip install ultralytics && "
                    "yolo export model=yolov8n-seg.pt format=onnx imgsz=640` "
                    "(or yolo11n-seg.pt), then pass its path as model_path")


def letterbox(rgb: np.ndarray, size: Tuple[int, int]) -> Tuple[np.ndarray, float, Tuple[int, int]]:
    """Resize keeping the aspect ratio and pad with grey 114 to ``size`` (height, width), as
    ultralytics does; returns the image, the scale and the (left, top) padding."""
    height, width = rgb.shape[:2]
    ratio = min(size[0] / height, size[1] / width)
    new_w, new_h = int(round(width * ratio)), int(round(height * ratio))
    if new_w < 1 or new_h < 1:
        raise ValueError(f"rgb: a {width}x{height} image letterboxed to {size[1]}x{size[0]} is "
                         f"{new_w}x{new_h} pixels: aspect ratio too extreme for the model input")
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

    def __init__(self, model_path: Optional[str] = None, conf_threshold: float = 0.25,
                 nms_threshold: float = 0.45, classes: Iterable[int] = (0,),
                 input_size: Union[int, Sequence[int], None] = None, mask_threshold: float = 0.5,
                 providers: Optional[Sequence[str]] = None, num_threads: int = 0):
        if not isinstance(model_path, (str, os.PathLike)) or not os.path.isfile(model_path):
            raise FileNotFoundError(f"model_path: no ONNX model at {model_path!r}; "
                                    f"{YOLO_EXPORT_HINT}")
        self.conf_threshold = check_number("conf_threshold", conf_threshold, 0.0, 1.0)
        self.nms_threshold = check_number("nms_threshold", nms_threshold, 0.0, 1.0)
        self.mask_threshold = check_number("mask_threshold", mask_threshold, 0.0, 1.0)
        if isinstance(classes, (str, bytes)) or not isinstance(classes, abc.Iterable):
            raise ValueError(f"classes must be a list of class ids, got {classes!r}")
        self.classes = tuple(check_int(f"classes[{i}]", c, low=0) for i, c in enumerate(classes))
        if not self.classes:
            raise ValueError(f"classes must be at least one class id, got {classes!r}")
        num_threads = check_int("num_threads", num_threads, low=0)
        import onnxruntime as ort
        if providers is not None and (isinstance(providers, str)
                                      or not isinstance(providers, abc.Iterable)
                                      or not all(isinstance(p, str) for p in providers)):
            raise ValueError(f"providers must be a list of onnxruntime provider names, "
                             f"got {providers!r}")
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
        if not isinstance(requested, (int, abc.Sequence)) or isinstance(requested, str):
            raise ValueError(f"input_size must be an int or (height, width), multiples of 32, "
                             f"got {requested!r}")
        size = (requested, requested) if isinstance(requested, int) else tuple(requested)
        if len(size) != 2 or not all(isinstance(v, int) and v > 0 and v % 32 == 0 for v in size):
            raise ValueError(f"input_size must be an int or (height, width), multiples of 32, "
                             f"got {requested!r}")
        if fixed and size != tuple(model_hw):
            raise ValueError(f"input_size {size} differs from the model's fixed input "
                             f"{tuple(model_hw)}")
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
            raise ValueError(f"preds/protos: not the YOLO-seg layout: {preds.shape}, "
                             f"{protos.shape}")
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
            mask = (cv2.resize(full, (width, height), interpolation=cv2.INTER_LINEAR)
                    > self.mask_threshold)
            inside = np.zeros_like(mask)
            inside[int(math.floor(box[1])):int(math.ceil(box[3])),
                   int(math.floor(box[0])):int(math.ceil(box[2]))] = True
            persons.append(PersonInstance(mask=mask & inside, box=box, score=float(scores[i])))
        log.debug("yolo_onnx: %d persons", len(persons))
        return persons
