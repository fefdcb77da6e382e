"""Person instance segmentation: one boolean mask, box and score per person in an RGB image.

Every backend implements :class:`Segmenter` (``segment(rgb) -> [PersonInstance]``, persons only,
sorted by descending score) and is built by name with :func:`make_segmenter`:

``hog_selfie`` (CPU, offline; the fallback)
    OpenCV's HOG + linear-SVM people detector (Dalal & Triggs, ``cv2.HOGDescriptor``) finds the
    boxes on an image downscaled to ``working_width`` pixels and padded by ``border`` (so that a
    person whose legs or head are cut by the image edge, as at 1.5 m from a robot's head camera,
    still fits the 64x128 detection window); the raw window hits go through NMS. MediaPipe selfie
    segmentation (legacy ``mediapipe.solutions`` API, model shipped in the mediapipe 0.10.21 wheel)
    then runs inside each padded box and its probability map, thresholded, is the mask.
``yolox`` (the default: :mod:`followme.core.perception.defaults`; CPU, offline, shipped)
    YOLOX-nano person boxes (COCO, Apache-2.0, run by onnxruntime; sha256 checked at load) and
    MediaPipe selfie segmentation in each box, as ``hog_selfie`` (shared: ``selfie_masks.py``).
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
from typing import Any, Callable, Dict

from followme.core.checks import check_keywords
from followme.core.perception.segmentation.base import Segmenter
from followme.core.perception.segmentation.ground_truth import GroundTruthSegmenter
from followme.core.perception.segmentation.hog_selfie import HogSelfieSegmenter
from followme.core.perception.segmentation.yolo_onnx import YoloOnnxSegmenter
from followme.core.perception.segmentation.yolox import YoloxSegmenter

BACKENDS: Dict[str, Callable[..., Segmenter]] = {
    HogSelfieSegmenter.name: HogSelfieSegmenter,
    YoloOnnxSegmenter.name: YoloOnnxSegmenter,
    YoloxSegmenter.name: YoloxSegmenter,
    GroundTruthSegmenter.name: GroundTruthSegmenter,
}


def make_segmenter(name: str, **params: Any) -> Segmenter:
    """Build the backend called ``name`` with its keyword parameters."""
    if name not in BACKENDS:
        raise ValueError(f"name: unknown segmenter {name!r}; valid: {', '.join(sorted(BACKENDS))}")
    return BACKENDS[name](**check_keywords(f"{name}'s parameters", BACKENDS[name], params))
