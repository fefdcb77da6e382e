"""Per-frame perception pipeline: segment -> localise -> (select) -> crop -> extract -> identify.

A composition of small stages with injected collaborators (a :class:`Segmenter`, a
:class:`FeatureExtractor`, optionally a calibrated :class:`TargetModel`), the frame's stamp passed
along, and each stage timed. It stops at the camera frame: the ROS node transforms the target's
centroid to the map with tf2 at ``Frame.stamp`` and feeds
:class:`followme.core.target.filter.TargetFilter`.

Re-ID where it is needed: ``process(frame, select=...)`` calls ``select(persons)`` after
localisation with the frame's persons (no features yet) and extracts features only for the indices
it returns (one batch); the others keep ``feature = None``. The people tracker's Re-ID scheduling
(:meth:`followme.core.tracking.identity.TargetIdentity.reid_requests`) is such a selector; its time
is the ``tracking`` stage.
"""
import logging
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np

from followme.core.perception.camera import PinholeCamera, masked_centroid
from followme.core.perception.reid.base import FeatureExtractor, masked_crop
from followme.core.perception.segmentation.base import PersonInstance, Segmenter
from followme.core.target.model import Identification, TargetModel

log = logging.getLogger(__name__)

STAGES = ("segmentation", "localisation", "tracking", "reid", "identification")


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
    """One person in a frame: the segmenter's instance, its Re-ID feature (None when a selector left
    it out this frame), its distance to the target model (None without a model or a feature) and
    its robust 3D centroid in the camera optical frame (None when it was not localised or had too
    few valid depth points)."""

    instance: PersonInstance
    feature: Optional[np.ndarray]
    distance: Optional[float] = None
    centroid_camera: Optional[np.ndarray] = None


@dataclass
class FrameResult:
    """What one frame gave: the persons, which of them is the target (index or None), the
    model's :class:`Identification` (None without a model or persons), ms per stage and the
    number of Re-ID features extracted."""

    stamp: float
    persons: List[PersonObservation]
    target_index: Optional[int]
    identification: Optional[Identification]
    stage_ms: Dict[str, float] = field(default_factory=dict)
    reid_calls: int = 0

    @property
    def target(self) -> Optional[PersonObservation]:
        """The target's observation, or None when it is not in the frame."""
        return None if self.target_index is None else self.persons[self.target_index]


class PerceptionPipeline:
    """Runs the perception stages on a :class:`Frame` and times each one (time.perf_counter).

    ``target_model`` may be None (before calibration) or replaced at any time; without it no
    one is the target. ``localise_all`` localises every person (for the ``persons`` markers and
    the tracker), otherwise only the target (without a selector). The remaining parameters go to
    :func:`followme.core.perception.camera.masked_centroid`.
    """

    def __init__(self, segmenter: Segmenter, extractor: FeatureExtractor,
                 target_model: Optional[TargetModel] = None, localise_all: bool = True,
                 min_depth: float = 0.3, max_depth: float = 8.0, erode_px: int = 3,
                 centroid_method: str = "median", trim: float = 0.2, min_points: int = 50):
        for name, value, method in (("segmenter", segmenter, "segment"),
                                    ("extractor", extractor, "extract")):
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

    def process(self, frame: Frame,
                select: Optional[Callable[[Sequence[PersonObservation]],
                                          Sequence[int]]] = None) -> FrameResult:
        """Segment, localise, extract (batched; with ``select`` only for the indices it returns),
        identify; times in ``stage_ms``."""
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

        localise = self.localise_all or select is not None
        persons = [PersonObservation(instance, None, None,
                                     masked_centroid(frame.depth_m, instance.mask, frame.camera,
                                                     **self.centroid_params)
                                     if localise else None)
                   for instance in instances]
        t = self._lap(ms, "localisation", t)

        wanted = list(range(len(persons)))
        ms["tracking"] = 0.0
        if select is not None:
            wanted = sorted({int(i) for i in select(persons)})
            if any(not 0 <= i < len(persons) for i in wanted):
                raise ValueError(f"select returned {wanted}, not indices of the frame's "
                                 f"{len(persons)} persons")
            t = self._lap(ms, "tracking", t)
        if wanted:
            features = self.extractor.extract([masked_crop(frame.rgb, persons[i].instance.mask,
                                                           persons[i].instance.box)
                                               for i in wanted])
            for i, feature in zip(wanted, features):
                persons[i].feature = feature
        t = self._lap(ms, "reid", t)

        identification = None
        if self.target_model is not None and persons and len(wanted) == len(persons):
            identification = self.target_model.identify(np.stack([p.feature for p in persons]))
            for person, distance in zip(persons, identification.distances):
                person.distance = float(distance)
        target_index = None if identification is None else identification.index
        if (target_index is not None and persons[target_index].centroid_camera is None
                and not localise):
            target = persons[target_index]
            target.centroid_camera = masked_centroid(frame.depth_m, target.instance.mask,
                                                     frame.camera, **self.centroid_params)
        self._lap(ms, "identification", t)
        log.debug("frame %.3f: %d persons, %d features, target %s, %s", frame.stamp, len(persons),
                  len(wanted), target_index,
                  ", ".join("{} {:.1f} ms".format(*kv) for kv in ms.items()))
        return FrameResult(frame.stamp, persons, target_index, identification, ms,
                           reid_calls=len(wanted))

    @staticmethod
    def _lap(ms: Dict[str, float], stage: str, start: float) -> float:
        now = time.perf_counter()
        ms[stage] = (now - start) * 1000.0
        return now
