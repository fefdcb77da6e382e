"""NorfairTracker: the norfair wrapper that the camera and the laser people trackers share.

One recipe for both (:class:`~followme.core.tracking.tracker.PeopleTracker`,
:class:`~followme.core.laser.tracker.LaserPeopleTracker`): parameters from a frozen dataclass
with keyword overrides; a norfair ``Tracker`` whose per-track filter is the timed
constant-velocity filter of :mod:`followme.core.tracking.timed_filter` (one shared
:class:`~followme.core.tracking.timed_filter.FrameClock`); updates in time order (a stamp before
the previous one is a ValueError: :meth:`~NorfairTracker.reset` after a jump back); deaths by
time, ``max_age`` seconds after a track's last match, applied before association so that an
expired track cannot take a detection; births confirmed after ``min_hits`` matches (norfair's
``initialization_delay``); and per-track bookkeeping (:class:`TrackMeta`: first / last match,
matches). A subclass gives the filter factory, the distance, what a detection is and what a track
looks like.
"""
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Sequence

from norfair import Detection, Tracker
from norfair.distances import Distance
from norfair.filter import FilterFactory

from followme.core.checks import check_number
from followme.core.tracking.timed_filter import FrameClock


@dataclass
class TrackMeta:
    """What the wrapper keeps per norfair object: stamps of its first and last match, matches."""

    first_seen: float
    last_seen: float
    hits: int = 1


class NorfairTracker:
    """Base of the norfair people trackers (see the module docstring).

    A subclass sets :attr:`params_type` (a dataclass with ``min_hits`` and ``max_age``) and
    :attr:`unit` (what an update is, for the time-order error), implements
    :meth:`_filter_factory` and :meth:`_make_track`, and may override :meth:`_distance`,
    :attr:`_distance_threshold` and :meth:`_new_meta`; its ``update`` checks its input after
    :meth:`_check_stamp` and runs :meth:`_track_frame`.
    """

    params_type: type = type(None)
    unit = "frame"

    def __init__(self, params=None, **overrides):
        if params is None:
            params = self.params_type(**overrides)
        elif overrides:
            params = self.params_type(**{**params.__dict__, **overrides})
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Forget every track (e.g. after a jump back in time)."""
        self._clock = FrameClock()
        self._norfair = Tracker(distance_function="euclidean",
                                distance_threshold=self._distance_threshold,
                                hit_counter_max=1_000_000,
                                initialization_delay=self.params.min_hits - 1,
                                filter_factory=self._filter_factory(self._clock),
                                past_detections_length=0)
        distance = self._distance()
        if distance is not None:     # the constructor takes a name or a scalar callable only
            self._norfair.distance_function = distance
        self._meta: Dict[int, TrackMeta] = {}
        self._stamp: Optional[float] = None
        self.tracks: List = []

    @property
    def _distance_threshold(self) -> float:
        """norfair's gate on :meth:`_distance` (the default: 1, a normalised distance)."""
        return 1.0

    def _distance(self) -> Optional[Distance]:
        """The association distance; None: norfair's euclidean distance of the points."""
        return None

    def _filter_factory(self, clock: FrameClock) -> FilterFactory:
        raise NotImplementedError

    def _new_meta(self, stamp: float) -> TrackMeta:
        """The bookkeeping of a track born at ``stamp``."""
        return TrackMeta(first_seen=stamp, last_seen=stamp)

    def _make_track(self, obj, index: Optional[int], meta: TrackMeta):
        """The track of norfair object ``obj`` after this update (``index``: its detection)."""
        raise NotImplementedError

    def _check_stamp(self, stamp: float) -> float:
        """``stamp`` as a number, ValueError when it is before the previous update's."""
        stamp = check_number("stamp", stamp)
        if self._stamp is not None and stamp < self._stamp:
            raise ValueError(f"stamp {stamp!r} is before the previous {self.unit}'s "
                             f"{self._stamp!r}: {self.unit}s must come in time order "
                             "(reset() after a jump back)")
        return stamp

    def _track_frame(self, detections: Sequence[Detection], stamp: float,
                     born: Optional[Callable[[int], bool]] = None) -> List:
        """Deaths by time, norfair's association of ``detections`` at ``stamp``, hit counting; the
        live tracks (tentative ones included) by id. ``born``: whether detection ``i`` may start a
        track (None: every one may)."""
        self._clock.dt = 0.0 if self._stamp is None else stamp - self._stamp
        self._stamp = stamp
        alive = [o for o in self._norfair.tracked_objects
                 if stamp - self._meta[o.initializing_id].last_seen <= self.params.max_age]
        self._norfair.tracked_objects = alive
        self._meta = {o.initializing_id: self._meta[o.initializing_id] for o in alive}
        self._norfair.update(list(detections) or None)
        matched = {id(d): i for i, d in enumerate(detections)}
        if born is not None:       # a newborn of a detection that may not start a track: dropped
            self._norfair.tracked_objects = [
                o for o in self._norfair.tracked_objects
                if o.initializing_id in self._meta or born(matched[id(o.last_detection)])]
        tracks = []
        for obj in self._norfair.tracked_objects:
            if obj.hit_counter < 0:
                continue
            index = matched.get(id(obj.last_detection)) if obj.last_detection is not None else None
            meta = self._meta.get(obj.initializing_id)
            if meta is None:           # born this update
                meta = self._meta[obj.initializing_id] = self._new_meta(stamp)
            elif index is not None:
                meta.last_seen = stamp
                meta.hits += 1
            tracks.append(self._make_track(obj, index, meta))
        self.tracks = sorted(tracks, key=lambda t: t.track_id)
        return self.tracks

    def track(self, track_id: int):
        """The live track ``track_id`` after the last update, or None."""
        return next((t for t in self.tracks if t.track_id == track_id), None)
