"""TrackedIdentity: the target chosen per track (issue 12), for the identity rule ``track``.

Per frame, in two steps around the Re-ID stage:

1. :meth:`TrackedIdentity.plan` (before Re-ID): the frame's people (boxes, map positions) go into
   the :class:`~followme.core.tracking.tracker.PeopleTracker`; it returns the indices of the people
   that need a Re-ID feature: while calibrating only the calibration person
   (:class:`~followme.core.tracking.calibration.CalibrationTrack`), else what
   :meth:`~followme.core.tracking.identity.TargetIdentity.reid_requests` asks for (everybody with
   ``all_features``, e.g. for the adaptation, which learns from every person).
2. :meth:`TrackedIdentity.decide` (after Re-ID): the distances of the featured people go to the
   :class:`~followme.core.tracking.identity.TargetIdentity`; its decision, as an
   :class:`~followme.core.target.model.Identification` whose ``index`` is the target only when
   the identity is *tracking* (held, confirming or searching: nobody, so the filter only predicts).
"""
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence

import numpy as np

from followme.core.target.model import Identification, TargetModel
from followme.core.tracking.calibration import CalibrationDecision, CalibrationTrack
from followme.core.tracking.identity import TRACKING, IdentityResult, TargetIdentity
from followme.core.tracking.identity_params import IdentityParams
from followme.core.tracking.sighting import Sighting, SightingFile
from followme.core.tracking.tracker import PeopleTracker, PersonDetection, Track, TrackerParams


@dataclass(frozen=True)
class TrackFrame:
    """The tracker's view of one frame: its tracks and each person's track id (None: none yet)."""

    stamp: float
    tracks: List[Track]
    track_ids: List[Optional[int]]


class TrackedIdentity:
    """Tracker + track-level identity + calibration track (see the module docstring).

    ``tracker_params`` / ``identity_params``: :class:`TrackerParams` / :class:`IdentityParams`
    fields; ``sighting_path``: where the target's last sighting is kept across restarts (None:
    nowhere; :mod:`followme.core.tracking.sighting`).
    """

    def __init__(self, tracker_params: Optional[dict] = None,
                 identity_params: Optional[dict] = None, sighting_path: Optional[str] = None):
        try:
            self.tracker = PeopleTracker(TrackerParams(**(tracker_params or {})))
            self.identity = TargetIdentity(IdentityParams(**(identity_params or {})))
        except TypeError as exc:  # an unknown name
            raise ValueError(f"tracker / identity parameters: {exc}") from exc
        self.calibration: Optional[CalibrationTrack] = None
        self.frame: Optional[TrackFrame] = None
        self._calibration_decision: Optional[CalibrationDecision] = None
        self.last: Optional[IdentityResult] = None
        self.sightings = SightingFile(sighting_path)
        # a respawned node: resumed at its first frame
        self._saved: Optional[Sighting] = self.sightings.load()

    def start_calibration(self, max_distance: float = 3.5) -> None:
        """Follow one person through a calibration, standing at most ``max_distance`` m away."""
        p = self.identity.params
        self.calibration = CalibrationTrack(max_distance=max_distance,
                                            close_radius=p.ambiguity_radius,
                                            max_overlap=p.max_overlap)

    def stop_calibration(self) -> Optional[CalibrationTrack]:
        calibration, self.calibration = self.calibration, None
        # whoever was followed before, the calibration's person is next
        self.forget_sighting()
        self.reset()
        return calibration

    def reset(self) -> None:
        """Forget the target and every track's evidence (the tracks stay)."""
        self.identity.reset()

    def forget_sighting(self) -> None:
        """Drop the saved last sighting, on disk and the one waiting for the first frame."""
        self._saved = None
        self.sightings.remove()

    def adopt(self, track_id: Optional[int]) -> bool:
        """After a calibration: its person's track (``track_id``) is the target if the tracker still
        has it; False (nothing changes) when it is None or gone."""
        if (track_id is None or self.frame is None
                or all(t.track_id != track_id for t in self.frame.tracks)):
            return False
        self.identity.adopt(track_id)
        return True

    def plan(self, persons: Sequence, positions: Sequence[Optional[Sequence[float]]], stamp: float,
             all_features: bool = False) -> List[int]:
        """Track the frame's ``persons`` (``.instance.box``, ``.centroid_camera``) at map
        ``positions``; the indices of the persons that need a Re-ID feature."""
        if self.frame is not None and stamp < self.frame.stamp:
            self.tracker.reset()         # time went back (a replayed bag, a restarted simulator)
            self.identity.reset()
        detections = [PersonDetection(p.instance.box,
                                      None if pos is None else tuple(float(v) for v in pos))
                      for p, pos in zip(persons, positions)]
        tracks = self.tracker.update(detections, stamp)
        track_ids: List[Optional[int]] = [None] * len(persons)
        for track in tracks:
            if track.matched:
                track_ids[track.detection] = track.track_id
        self.frame = TrackFrame(stamp, tracks, track_ids)
        if self.calibration is not None:
            self._calibration_decision = self.calibration.update(
                tracks, [p.centroid_camera for p in persons])
            index = self._calibration_decision.detection
            return [] if index is None else [index]
        if all_features:
            return list(range(len(persons)))
        wanted = self.identity.reid_requests(tracks)
        return [t.detection for t in tracks if t.track_id in wanted]

    @property
    def calibration_decision(self) -> Optional[CalibrationDecision]:
        """This frame's calibration decision (while calibrating)."""
        return self._calibration_decision

    def decide(self, persons: Sequence, model: TargetModel, stamp: float,
               distances: Optional[np.ndarray] = None) -> Identification:
        """The identity's decision after :meth:`plan`; ``distances`` (one per person, NaN without a
        feature) default to ``model``'s distance of each featured person."""
        if self.frame is None or self.frame.stamp != stamp:
            raise ValueError(f"decide({stamp!r}) without plan() for that frame")
        if distances is None:
            distances = np.array([np.nan if p.feature is None
                                  else float(model.distance(p.feature)[0])
                                  for p in persons])
        by_track: Dict[int, float] = {tid: float(distances[i])
                                      for i, tid in enumerate(self.frame.track_ids)
                                      if tid is not None and np.isfinite(distances[i])}
        # re-acquisition where the target was seen before the restart
        if self._saved is not None:
            self.identity.resume(self._saved)
            self._saved = None
        result = self.last = self.identity.update(self.frame.tracks, by_track, model.threshold,
                                                  stamp)
        sighting = self.identity.reacquisition.sighting          # (only while there is a target)
        if sighting is not None:
            self.sightings.save(sighting)
        # the target's detection, when tracking and not an outlier (a half-hidden view: identity
        # kept, but neither 'seen' nor measured -- its biased position would steer the filter and
        # the last sighting)
        index = result.detection if result.state == TRACKING and not result.outlier else None
        finite = np.where(np.isfinite(distances), distances, np.inf)
        best = int(np.argmin(finite)) if finite.size and np.isfinite(finite.min()) else None
        chosen = index if index is not None else best
        d = None if chosen is None or not np.isfinite(finite[chosen]) else float(finite[chosen])
        return Identification(index, best, np.asarray(distances, float), model.threshold,
                              None if d is None else model.threshold - d,
                              None if d is None else model.confidence(d))
