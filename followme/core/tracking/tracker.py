"""PeopleTracker: people tracked across frames with ids, built on norfair.

Each frame's detections (:class:`PersonDetection`: the segmenter's box and, when depth gave one,
the person's position in the map) go into a norfair ``Tracker``. A track's state is three 2-d
"points" of one constant-velocity Kalman filter (filterpy): the box's top-left and bottom-right
corners in pixels and the person's floor position (x, y) in metres. A detection without a position
updates only the box (norfair's per-point scores mask the position sensor), so one track can go
from localised to unlocalised and back (a person walking out of the depth range).

Association (norfair's greedy nearest-first matching on a custom distance, normalised so that 1 is
the gate): a detection and a track that both have a position are compared by the metric distance
from the detection to the track's predicted position, divided by ``position_gate``; otherwise by
the overlap of the detection's box with the track's predicted box, (1 - IoU) / (1 - ``min_iou``).
Pairs at or beyond the gate never match.

Time: the filter's prediction uses the real time between frames (stamps in seconds, not frame
counts), with a continuous white-acceleration process noise per coordinate
(``position_process_noise`` m^2/s^3, ``box_process_noise`` px^2/s^3). Births: a new track is
*tentative* until it was matched on ``min_hits`` frames (norfair's
``initialization_delay`` = min_hits - 1; a miss costs one hit); a tentative track missed twice
in a row dies. Deaths: a track not matched for more than ``max_age`` seconds is removed. A
track's position counts for association only while it was measured within the last
``position_max_age`` seconds.

Ids are norfair's ``initializing_id``: unique per tracker, given at birth and kept when the track
is confirmed (so ids are not consecutive: tentative tracks that died used some). The norfair
wrapper (overrides, reset, time order, timed deaths, hit counting) is the laser tracker's too:
:class:`~followme.core.tracking.norfair_tracker.NorfairTracker`.
"""
import logging
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np
from norfair import Detection
from norfair.distances import Distance

from followme.core.checks import check_int, check_number, check_positive
from followme.core.tracking.boxes import as_boxes, iou_matrix
from followme.core.tracking.norfair_tracker import NorfairTracker, TrackMeta
from followme.core.tracking.timed_filter import FrameClock, TimedFilterFactory

log = logging.getLogger(__name__)

_BOX_POINTS = 2          # points 0, 1: box corners (px); point 2: floor position (m)
_N_POINTS = 3
_DIM = 2
_FAR = 1e6               # "no match" distance (finite: norfair rejects NaN, inf is fine but noisy)


@dataclass(frozen=True)
class PersonDetection:
    """One person in one frame: ``box`` (x0, y0, x1, y1) px and ``position`` (x, y[, z]) in the
    map frame, or None when the person was not localised (no valid depth, beyond the range)."""

    box: Tuple[float, float, float, float]
    position: Optional[Tuple[float, ...]] = None


@dataclass
class Track:
    """A tracked person after :meth:`PeopleTracker.update`.

    ``detection``: index of this frame's detection matched to it, or None (missed this frame);
    ``box``: that detection's box, else the predicted one; ``position``: the filtered floor (x, y)
    while measured within ``position_max_age``, else None; ``confirmed``: past its births'
    ``min_hits``; ``first_seen`` / ``last_seen``: stamps of its first and last match; ``hits``:
    frames matched.
    """

    track_id: int
    box: Tuple[float, float, float, float]
    position: Optional[np.ndarray]
    velocity: Optional[np.ndarray]
    detection: Optional[int]
    confirmed: bool
    first_seen: float
    last_seen: float
    hits: int

    @property
    def matched(self) -> bool:
        """Whether a detection of this frame is this track's."""
        return self.detection is not None


@dataclass(frozen=True)
class TrackerParams:
    """PeopleTracker parameters (defaults for a 640x480 camera at 5-30 Hz; see the module doc).

    position_gate: m, the farthest a localised detection may be from a localised track's
        predicted position and still be its detection.
    min_iou: the least IoU of a detection's box with a track's predicted box, when either has no
        position.
    min_hits: matches before a new track is confirmed (>= 1; 1 confirms at birth).
    max_age: s, a track not matched for longer is removed.
    position_max_age: s, a track's position is used for association only this long after its
        last position measurement.
    position_noise / position_process_noise: m (measurement std) and m^2/s^3 (white acceleration).
    box_noise / box_process_noise: px and px^2/s^3, the same for the box corners.
    initial_velocity_std: m/s and px/s (scaled by box_noise / position_noise) for new tracks.
    """

    position_gate: float = 1.0
    min_iou: float = 0.1
    min_hits: int = 3
    max_age: float = 1.5
    position_max_age: float = 1.0
    position_noise: float = 0.15
    position_process_noise: float = 1.0
    box_noise: float = 10.0
    box_process_noise: float = 4.0e4
    initial_velocity_std: float = 1.0

    def __post_init__(self):
        for name in ("position_gate", "max_age", "position_max_age", "position_noise", "box_noise",
                     "initial_velocity_std"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("position_process_noise", "box_process_noise"):
            object.__setattr__(self, name, check_number(name, getattr(self, name), low=0.0))
        object.__setattr__(self, "min_iou",
                           check_number("min_iou", self.min_iou, low=0.0, high=0.99))
        object.__setattr__(self, "min_hits", check_int("min_hits", self.min_hits, low=1, high=100))


def _filter_factory(clock: FrameClock, params: TrackerParams) -> TimedFilterFactory:
    """Box corners (px) then the floor position (m), each with its own noise."""
    per_point = [(params.box_noise, params.box_process_noise)] * _BOX_POINTS + \
                [(params.position_noise, params.position_process_noise)]
    r = np.repeat([r for r, _ in per_point], _DIM).astype(float)
    q = np.repeat([q for _, q in per_point], _DIM).astype(float)
    return TimedFilterFactory(clock, r, q, r / params.position_noise * params.initial_velocity_std)


class _AssociationDistance(Distance):
    """Normalised detection-to-track distance (1 = the gate), see the module docstring."""

    def __init__(self, tracker: "PeopleTracker"):
        self.tracker = tracker

    def get_distances(self, objects, candidates) -> np.ndarray:
        matrix = np.full((len(candidates), len(objects)), _FAR, dtype=np.float64)
        if not objects or not candidates:
            return matrix
        params = self.tracker.params
        det_boxes = np.stack([c.points[:_BOX_POINTS].reshape(-1) for c in candidates])
        obj_boxes = np.stack([o.estimate[:_BOX_POINTS].reshape(-1) for o in objects])
        obj_boxes = np.concatenate([np.minimum(obj_boxes[:, :2], obj_boxes[:, 2:]),
                                    np.maximum(obj_boxes[:, :2], obj_boxes[:, 2:])], axis=1)
        by_box = (1.0 - iou_matrix(det_boxes, obj_boxes)) / (1.0 - params.min_iou)
        det_has = np.array([c.data["position"] is not None for c in candidates])
        obj_has = np.array([self.tracker._position_live(o) for o in objects])
        det_pos = np.stack([c.points[_BOX_POINTS] for c in candidates])
        obj_pos = np.stack([o.estimate[_BOX_POINTS] for o in objects])
        by_position = (np.linalg.norm(det_pos[:, None, :] - obj_pos[None, :, :], axis=2)
                       / params.position_gate)
        both = det_has[:, None] & obj_has[None, :]
        matrix = np.where(both, by_position, by_box)
        return np.where(np.isfinite(matrix), matrix, _FAR)


@dataclass
class _Meta(TrackMeta):
    last_position: Optional[float] = None       # stamp of the last match with a position


class PeopleTracker(NorfairTracker):
    """Tracks people across frames (norfair + a per-track constant-velocity filter).

    Call :meth:`update` once per frame, in time order, with every detection of the frame (an
    empty list for a frame with nobody); it returns the live tracks, tentative ones included.
    """

    params_type = TrackerParams

    def _filter_factory(self, clock: FrameClock) -> TimedFilterFactory:
        return _filter_factory(clock, self.params)

    def _distance(self) -> Distance:
        return _AssociationDistance(self)

    def _new_meta(self, stamp: float) -> _Meta:
        return _Meta(first_seen=stamp, last_seen=stamp)

    def _position_live(self, obj) -> bool:
        meta = self._meta.get(obj.initializing_id)
        return meta is not None and meta.last_position is not None and \
            self._stamp - meta.last_position <= self.params.position_max_age

    def update(self, detections: Sequence[PersonDetection], stamp: float) -> List[Track]:
        """Associate this frame's ``detections`` (at ``stamp`` s) with the tracks;
        the live tracks."""
        stamp = self._check_stamp(stamp)
        return self._track_frame([self._to_norfair(i, d) for i, d in enumerate(detections)], stamp)

    def _to_norfair(self, index: int, detection: PersonDetection) -> Detection:
        if not isinstance(detection, PersonDetection):
            raise ValueError(f"detections[{index}] must be a PersonDetection, "
                             f"got {type(detection).__name__}")
        box = as_boxes([detection.box], f"detections[{index}].box")[0]
        position = detection.position
        if position is not None:
            position = np.asarray(position, dtype=np.float64).reshape(-1)
            if position.size not in (2, 3) or not np.all(np.isfinite(position)):
                raise ValueError(f"detections[{index}].position must be 2 or 3 finite numbers "
                                 f"(map x, y[, z]), got {detection.position!r}")
            floor = position[:2]
        else:
            floor = np.zeros(2)
        points = np.vstack([box[:2], box[2:], floor])
        scores = np.array([1.0, 1.0, 1.0 if position is not None else 0.0])
        return Detection(points, scores=scores, data={"index": index, "position": position})

    def _make_track(self, obj, index: Optional[int], meta: _Meta) -> Track:
        if index is not None and obj.last_detection.data["position"] is not None:
            meta.last_position = self._stamp
        estimate = obj.estimate
        velocity = obj.estimate_velocity
        if index is not None:
            box = tuple(float(v) for v in obj.last_detection.points[:_BOX_POINTS].reshape(-1))
        else:
            box = tuple(float(v) for v in estimate[:_BOX_POINTS].reshape(-1))
        live = (meta.last_position is not None
                and self._stamp - meta.last_position <= self.params.position_max_age)
        return Track(track_id=int(obj.initializing_id), box=box,
                     position=estimate[_BOX_POINTS].copy() if live else None,
                     velocity=velocity[_BOX_POINTS].copy() if live else None,
                     detection=index, confirmed=not obj.is_initializing, first_seen=meta.first_seen,
                     last_seen=meta.last_seen, hits=meta.hits)

