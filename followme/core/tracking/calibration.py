"""CalibrationTrack: the one person a calibration follows, chosen and kept by the tracker.

At the first frame with a candidate, the person nearest in front of the camera is chosen: among the
matched tracks localised within ``max_distance`` m (camera range) and ``max_bearing`` rad of the
optical axis, the nearest. From then on only that track's frames are calibration samples:

* ``used``: the track was matched and nobody is close to it;
* ``skipped_close``: another person is close: within ``close_radius`` m of it (both localised), or
  their box covers more than ``max_overlap`` of its box (an occlusion: its crop is not its own).
  Such a person could be confused with the target, so the frame is left out;
* ``skipped_lost``: the chosen track was not matched this frame (or has ended);
* ``skipped_none``: nobody qualified to be chosen yet.

Bystanders anywhere else, localised or not (beyond the depth range, no valid depth), neither
spoil nor block the calibration.
"""
import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from followme.core.checks import check_number, check_positive
from followme.core.tracking.boxes import coverage_matrix
from followme.core.tracking.tracker import Track

USED, NONE, CLOSE, LOST = "used", "none", "close", "lost"


@dataclass(frozen=True)
class CalibrationDecision:
    """One frame: ``outcome`` (used / none / close / lost), the chosen ``track_id`` (None before
    one is chosen) and, when used, ``detection``: the index of its detection in the frame."""

    outcome: str
    track_id: Optional[int] = None
    detection: Optional[int] = None


class CalibrationTrack:
    """Chooses the calibration's person and says, per frame, whether its detection is a sample."""

    def __init__(self, max_distance: float = 3.5, max_bearing: float = math.radians(30.0),
                 close_radius: float = 1.0, max_overlap: float = 0.3):
        self.max_distance = check_positive("max_distance", max_distance)
        self.max_bearing = check_number("max_bearing", max_bearing, low=0.0, high=math.pi)
        self.close_radius = check_positive("close_radius", close_radius)
        self.max_overlap = check_number("max_overlap", max_overlap, low=0.0, high=1.0)
        self.track_id: Optional[int] = None
        self.counts = {USED: 0, NONE: 0, CLOSE: 0, LOST: 0}

    def update(self, tracks: Sequence[Track], centroids_camera: Sequence[Optional[Sequence[float]]]
               ) -> CalibrationDecision:
        """This frame's decision; ``centroids_camera[i]`` is detection i's centroid in the camera
        optical frame (x right, z forward; None when not localised), used to choose the person."""
        if self.track_id is None:
            self.track_id = self._choose(tracks, centroids_camera)
            if self.track_id is None:
                return self._count(CalibrationDecision(NONE))
        track = next((t for t in tracks if t.track_id == self.track_id), None)
        if track is None or not track.matched:
            return self._count(CalibrationDecision(LOST, self.track_id))
        if self._someone_close(track, tracks):
            return self._count(CalibrationDecision(CLOSE, self.track_id))
        return self._count(CalibrationDecision(USED, self.track_id, track.detection))

    def summary(self) -> str:
        """One line for logs and the calibrate service."""
        c = self.counts
        who = "no person chosen" if self.track_id is None else f"track {self.track_id}"
        return (f"{who}: {c[USED]} frames used, {c[NONE]} skipped with nobody in front, "
                f"{c[CLOSE]} skipped with someone close, "
                f"{c[LOST]} skipped with the person not seen")

    def _count(self, decision: CalibrationDecision) -> CalibrationDecision:
        self.counts[decision.outcome] += 1
        return decision

    def _choose(self, tracks, centroids) -> Optional[int]:
        best = None
        for track in tracks:
            if (not track.matched or track.detection >= len(centroids)
                    or centroids[track.detection] is None):
                continue
            x, _, z = (float(v) for v in centroids[track.detection])
            distance, bearing = math.hypot(x, z), math.atan2(x, z)
            if z > 0 and distance <= self.max_distance and abs(bearing) <= self.max_bearing:
                if best is None or distance < best[0]:
                    best = (distance, track.track_id)
        return None if best is None else best[1]

    def _someone_close(self, track: Track, tracks: Sequence[Track]) -> bool:
        others = [t for t in tracks if t.track_id != track.track_id and t.matched]
        if not others:
            return False
        cover = coverage_matrix(np.asarray([track.box], float),
                                np.asarray([o.box for o in others], float))[0]
        for other, c in zip(others, cover):
            if c > self.max_overlap:
                return True
            if track.position is not None and other.position is not None and \
                    float(np.linalg.norm(track.position - other.position)) < self.close_radius:
                return True
        return False
