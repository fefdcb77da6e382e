"""LaserPeopleTracker: person candidates of laser scans tracked across scans, on norfair.

Each scan's person candidates (:class:`~followme.core.laser.detector.PersonCandidate`) are moved
into the tracking frame by the caller's 2-d transform (x, y, yaw of the scan frame in that frame,
e.g. from tf2 at the scan's stamp; None = track in the scan's frame) and go into a norfair
``Tracker`` with one point per track: the person's floor position, filtered by a constant-velocity
Kalman filter (filterpy) whose prediction uses the real time between scans (white-acceleration
process noise ``process_noise`` m^2/s^3), so a dropped scan or a 7.5 / 15 / 40 Hz scanner needs no
retuning. norfair's association is greedy nearest-first on the metric distance to the predicted
position, gated at ``gate`` m.

Births: with ``weak_births`` off, only a candidate of at least ``birth_confidence`` (its mean leg
probability) starts a track; weaker candidates (down to the detector's ``leg_threshold``) only
continue tracks, so a person whose legs score lower for a few scans (far, one leg hidden) stays
tracked while clutter that scores low is never born. A track is *confirmed* after ``min_hits``
matched scans (norfair's initialization_delay). With ``weak_births`` on, every candidate starts a
tentative track, which is confirmed once it has ``min_hits`` matches and at least one of them of
``birth_confidence`` or more: a person first seen with weak legs (one leg hidden) is confirmed by
the first strong scan instead of having to be born by one, with the history (velocity) of the
weak scans; clutter that never scores ``birth_confidence`` is still never confirmed.
Deaths: a track not matched for more than ``max_age`` s is removed. (The
camera tracker of :mod:`followme.core.tracking` tracks boxes and positions together; a laser
track has only a position: the same norfair wrapper,
:class:`~followme.core.tracking.norfair_tracker.NorfairTracker`, and the same timed filter,
:mod:`followme.core.tracking.timed_filter`, with one point.)
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np
from norfair import Detection

from followme.core.checks import check_int, check_number, check_positive
from followme.core.laser.detector import LegDetector, PersonCandidate, ScanDetections
from followme.core.laser.scan import Scan
from followme.core.tracking.norfair_tracker import NorfairTracker, TrackMeta
from followme.core.tracking.timed_filter import FrameClock, TimedFilterFactory

Transform2D = Tuple[float, float, float]


@dataclass(frozen=True)
class LaserTrack:
    """A laser person track after an update: ``position`` / ``velocity`` (x, y) in the tracking
    frame (m, m/s), ``candidate`` (index of this scan's matched person candidate, or None),
    ``confirmed``, ``hits`` (scans matched), ``first_seen`` / ``last_seen`` (s)."""

    track_id: int
    position: Tuple[float, float]
    velocity: Tuple[float, float]
    candidate: Optional[int]
    confirmed: bool
    hits: int
    first_seen: float
    last_seen: float


@dataclass(frozen=True)
class LaserTrackerParams:
    """LaserPeopleTracker parameters (see the module doc): gate m, min_hits scans, max_age s,
    position_noise m (measurement std), process_noise m^2/s^3, initial_velocity_std m/s,
    birth_confidence (least candidate confidence that starts a track; weaker ones only
    continue one), weak_births (every candidate starts a tentative track, confirmed by one match
    of birth_confidence or more).

    min_hits 2 and birth_confidence 0.7 with the detector's leg_threshold 0.5: on leg_tracker's
    held-out bags 0.915 of the labelled people matched against 0.848 with min_hits 3 and every
    candidate at or above 0.7 (data/laser/README.md)."""

    gate: float = 0.5
    min_hits: int = 2
    max_age: float = 1.0
    position_noise: float = 0.05
    process_noise: float = 2.0
    initial_velocity_std: float = 1.0
    birth_confidence: float = 0.7
    weak_births: bool = False

    def __post_init__(self):
        for name in ("gate", "max_age", "position_noise", "initial_velocity_std"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(self, "process_noise",
                           check_number("process_noise", self.process_noise, low=0.0))
        object.__setattr__(self, "min_hits", check_int("min_hits", self.min_hits, low=1, high=100))
        object.__setattr__(self, "birth_confidence",
                           check_number("birth_confidence", self.birth_confidence, 0.0, 1.0))
        if not isinstance(self.weak_births, bool):
            raise ValueError(f"weak_births must be a bool, got {self.weak_births!r}")


@dataclass
class LaserTrackMeta(TrackMeta):
    """TrackMeta and whether a matched candidate reached ``birth_confidence`` (``strong``)."""

    strong: bool = False


def to_frame(positions: np.ndarray, transform: Optional[Transform2D]) -> np.ndarray:
    """``positions`` (n, 2) of the scan frame in the frame of ``transform`` (x, y, yaw of the scan
    frame there; None = unchanged)."""
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    if transform is None:
        return positions
    if len(transform) != 3 or not all(math.isfinite(float(v)) for v in transform):
        raise ValueError(f"transform must be three finite numbers (x, y, yaw), got {transform!r}")
    x, y, yaw = (float(v) for v in transform)
    c, s = math.cos(yaw), math.sin(yaw)
    return positions @ np.array([[c, s], [-s, c]]) + np.array([x, y])


class LaserPeopleTracker(NorfairTracker):
    """Person tracks from laser person candidates (see the module doc). Call :meth:`update` once
    per scan in time order (an empty list when nobody was seen); it returns the live tracks."""

    params_type = LaserTrackerParams
    unit = "scan"

    @property
    def _distance_threshold(self) -> float:
        return self.params.gate

    def _filter_factory(self, clock: FrameClock) -> TimedFilterFactory:
        p = self.params
        return TimedFilterFactory(clock, r=[p.position_noise] * 2, q=[p.process_noise] * 2,
                                  v_std=[p.initial_velocity_std] * 2)

    def update(self, positions: Sequence[Sequence[float]], stamp: float,
               confidences: Optional[Sequence[float]] = None,
               startable: Optional[Sequence[bool]] = None) -> List[LaserTrack]:
        """Associate this scan's candidate ``positions`` (n, 2, tracking frame) at ``stamp`` s;
        ``confidences`` (n,): a candidate below ``birth_confidence`` continues a track, never
        starts one (nor confirms a tentative one); ``startable`` (n,): False for a candidate that
        may only continue a track (e.g. on a static thing: :mod:`~followme.core.laser.local_map`),
        whatever its confidence."""
        stamp = self._check_stamp(stamp)
        positions = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        if not np.all(np.isfinite(positions)):
            raise ValueError("positions must be finite")
        if confidences is None:
            confidences = np.ones(len(positions))
        confidences = np.asarray(confidences, dtype=np.float64).reshape(-1)
        if confidences.size != len(positions):
            raise ValueError(f"{confidences.size} confidences for {len(positions)} positions")
        weak = confidences < self.params.birth_confidence
        if startable is not None:
            startable = np.asarray(startable, dtype=bool).reshape(-1)
            if startable.size != len(positions):
                raise ValueError(f"{startable.size} startable flags for {len(positions)} "
                                 "positions")
            weak = weak | ~startable
        self._weak = weak
        born = None if self.params.weak_births or not weak.any() else (lambda i: not weak[i])
        return self._track_frame([Detection(p.reshape(1, 2)) for p in positions], stamp,
                                 born=born)

    def _new_meta(self, stamp: float) -> LaserTrackMeta:
        return LaserTrackMeta(first_seen=stamp, last_seen=stamp)

    def _make_track(self, obj, index: Optional[int], meta: LaserTrackMeta) -> LaserTrack:
        if index is not None and not self._weak[index]:
            meta.strong = True
        estimate, velocity = obj.estimate[0], obj.estimate_velocity[0]
        return LaserTrack(int(obj.initializing_id), (float(estimate[0]), float(estimate[1])),
                          (float(velocity[0]), float(velocity[1])), index,
                          not obj.is_initializing and meta.strong,
                          meta.hits, meta.first_seen, meta.last_seen)


class LaserPeople:
    """A :class:`LegDetector` and a :class:`LaserPeopleTracker` composed: one call per scan. With
    a ``local_map`` (:class:`~followme.core.laser.local_map.LocalMap`), candidates on its static
    cells only continue tracks, and each scan then goes into the map, the points of confirmed
    tracks faster than ``MOVING_SPEED`` m/s (walking people) left out."""

    MOVING_SPEED = 0.2

    def __init__(self, detector: LegDetector, tracker: Optional[LaserPeopleTracker] = None,
                 min_confidence: float = 0.0, local_map=None):
        self.detector = detector
        self.tracker = tracker or LaserPeopleTracker()
        self.min_confidence = check_number("min_confidence", min_confidence, 0.0, 1.0)
        self.local_map = local_map
        self.detections: Optional[ScanDetections] = None

    def update(self, scan: Scan, transform: Optional[Transform2D] = None) -> List[LaserTrack]:
        """Detect people in ``scan`` and track them (in the frame of ``transform``,
        see :func:`to_frame`)."""
        self.detections = self.detector.detect(scan)
        people: List[PersonCandidate] = [p for p in self.detections.people
                                         if p.confidence >= self.min_confidence]
        positions = to_frame(np.array([p.position for p in people]).reshape(-1, 2), transform)
        startable = None if self.local_map is None else ~self.local_map.static(positions)
        tracks = self.tracker.update(positions, scan.stamp, [p.confidence for p in people],
                                     startable)
        if self.local_map is not None:
            moving = [t.position for t in tracks
                      if t.confirmed and math.hypot(*t.velocity) > self.MOVING_SPEED]
            self.local_map.update(scan, transform, moving)
        return tracks
