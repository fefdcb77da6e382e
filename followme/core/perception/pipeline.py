"""The per-frame perception pipeline: segment -> crop -> extract -> identify -> localise.

A composition of small stages with injected collaborators (a :class:`Segmenter`, a
:class:`FeatureExtractor`, optionally a calibrated :class:`TargetModel`), the frame's stamp passed
along, and each stage timed. It stops at the camera frame: the ROS node transforms the target's
centroid to the map with tf2 at ``Frame.stamp`` and feeds :class:`followme.core.target.filter.TargetFilter`.
"""
import logging
import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

from followme.core.perception.camera import PinholeCamera, masked_centroid
from followme.core.perception.reid.base import FeatureExtractor, masked_crop
from followme.core.perception.segmentation.base import PersonInstance, Segmenter
from followme.core.target.model import Identification, TargetModel

log = logging.getLogger(__name__)

STAGES = ("segmentation", "reid", "identification", "localisation")


@dataclass(frozen=True)
class Frame:
    """One time-synchronised RGB-D frame: RGB HxWx3 uint8, depth in metres (NaN invalid, any
    resolution), the colour camera's intrinsics and the capture stamp in seconds; with the
    ``ground_truth`` segmenter also the simulator's instance-id image (HxW, 0 = background)."""

    rgb: np.ndarray
    depth_m: np.ndarray
    camera: PinholeCamera
    stamp: float
    instance_ids: Optional[np.ndarray] = None


@dataclass
class PersonObservation:
    """One person in a frame: the segmenter's instance, its Re-ID feature, its distance to the
    target model (None without a model) and its robust 3D centroid in the camera optical frame
    (None when it was not localised or had too few valid depth points)."""

    instance: PersonInstance
    feature: np.ndarray
    distance: Optional[float] = None
    centroid_camera: Optional[np.ndarray] = None


@dataclass
class FrameResult:
    """What one frame gave: the persons, which of them is the target (index or None), the
    model's :class:`Identification` (None without a model or persons), and ms per stage."""

    stamp: float
    persons: List[PersonObservation]
    target_index: Optional[int]
    identification: Optional[Identification]
    stage_ms: Dict[str, float] = field(default_factory=dict)

    @property
    def target(self) -> Optional[PersonObservation]:
        """The target's observation, or None when it is not in the frame."""
        return None if self.target_index is None else self.persons[self.target_index]


class PerceptionPipeline:
    """Runs the perception stages on a :class:`Frame` and times each one (time.perf_counter).

    ``target_model`` may be None (before calibration) or replaced at any time; without it no
    one is the target. ``localise_all`` localises every person (for the ``persons`` markers),
    otherwise only the target. The remaining parameters go to
    :func:`followme.core.perception.camera.masked_centroid`.
    """

    def __init__(self, segmenter: Segmenter, extractor: FeatureExtractor,
                 target_model: Optional[TargetModel] = None, localise_all: bool = True,
                 min_depth: float = 0.3, max_depth: float = 8.0, erode_px: int = 3,
                 centroid_method: str = "median", trim: float = 0.2, min_points: int = 50):
        for name, value, method in (("segmenter", segmenter, "segment"), ("extractor", extractor, "extract")):
            if not callable(getattr(value, method, None)):
                raise ValueError(f"{name} must have a {method}() method, got {value!r}")
        self.segmenter = segmenter
        self.extractor = extractor
        self.target_model = target_model
        self.localise_all = bool(localise_all)
        self.centroid_params = dict(min_depth=min_depth, max_depth=max_depth, erode_px=erode_px,
                                    method=centroid_method, trim=trim, min_points=min_points)
        # fail at construction, not on the first frame, for bad localisation parameters
        masked_centroid(np.full((1, 1), np.nan, np.float32), np.ones((1, 1), bool),
                        PinholeCamera(1.0, 1.0, 0.0, 0.0, 1, 1), **self.centroid_params)

    def process(self, frame: Frame) -> FrameResult:
        """Segment, crop and extract (batched), identify, localise; times in ``stage_ms``."""
        if not isinstance(frame, Frame):
            raise ValueError(f"frame must be a Frame, got {type(frame).__name__!r}")
        if not np.isfinite(frame.stamp):
            raise ValueError(f"frame.stamp must be finite, got {frame.stamp!r}")
        ms = {}
        t = time.perf_counter()
        if frame.instance_ids is None:
            instances = self.segmenter.segment(frame.rgb)
        else:
            instances = self.segmenter.segment(frame.rgb, instance_ids=frame.instance_ids)
        t = self._lap(ms, "segmentation", t)

        features = (self.extractor.extract([masked_crop(frame.rgb, p.mask, p.box) for p in instances])
                    if instances else np.zeros((0, 0), np.float32))
        t = self._lap(ms, "reid", t)

        identification = None
        if self.target_model is not None and instances:
            identification = self.target_model.identify(features)
        target_index = None if identification is None else identification.index
        t = self._lap(ms, "identification", t)

        persons = []
        for i, instance in enumerate(instances):
            centroid = None
            if self.localise_all or i == target_index:
                centroid = masked_centroid(frame.depth_m, instance.mask, frame.camera, **self.centroid_params)
            distance = None if identification is None else float(identification.distances[i])
            persons.append(PersonObservation(instance, features[i], distance, centroid))
        self._lap(ms, "localisation", t)
        log.debug("frame %.3f: %d persons, target %s, %s", frame.stamp, len(persons), target_index,
                  ", ".join("{} {:.1f} ms".format(*kv) for kv in ms.items()))
        return FrameResult(frame.stamp, persons, target_index, identification, ms)

    @staticmethod
    def _lap(ms: Dict[str, float], stage: str, start: float) -> float:
        now = time.perf_counter()
        ms[stage] = (now - start) * 1000.0
        return now
