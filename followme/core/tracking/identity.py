"""TargetIdentity: which track is the target, judged over each track's frames, not frame by frame.

The evidence is the paper's per-frame distance, as the ratio r = d / lambda of a track's Re-ID
feature (r <= 1: the paper would accept it). Each track keeps a vote per *clean* judged frame
(its detection's box covered by no other visible person's box by more than ``max_overlap``, so its
masked crop is its own) over the last ``window`` such frames. A vote weighs

    w(r) = clip((1 - r) / agree_margin, -1, 1)

a frame at least ``agree_margin`` under lambda counts 1, one at lambda 0, one beyond lambda
against; a track's *evidence* is the sum of its window's weights. So a look-alike hovering just
under lambda gathers little evidence, a person clearly under lambda in most frames much. (An
earlier weight scaled by r0 = mu_d / lambda asked for the calibration's own typical distance, which
a new view of the target rarely reaches: noise-free renders never confirmed the target at k = 2.)

States (:data:`STATES`):

* ``searching``: no target, no track with an agreeing vote.
* ``confirming``: no target yet; ``candidate`` is the track with the most evidence (> 0). A
  confirmed track (past the tracker's births) becomes the target when its evidence is >=
  ``confirm_evidence``, this frame's vote agrees (r <= 1), no other person is close to it (below),
  and every other track whose median ratio is <= 1 has a median at least ``switch_margin`` higher
  (two look-alikes: nobody is adopted).
* ``tracking``: the target track was matched this frame and nobody is close to it: its detection
  is the target's (feed the target filter with it; ``detection`` is its index). It stays the target
  however its d drifts (at range, from behind): the tracker's gated association carries identity.
  A frame whose d / lambda is above 1 and above (1 + ``outlier_tolerance``) times the track's median
  is flagged ``outlier`` (a half-hidden view: its position is biased and is not to be measured).
  A missed target track with only tracks born since its last match nearby (unconfirmed: most often
  the target itself re-detected off the gate) is a plain miss, not an ambiguous hold.
* ``held``: the target track exists but gives no trusted measurement this frame: it was missed
  (occluded, not detected), or another person is *close*: within ``ambiguity_radius`` m in the map
  when both are localised, or covering more than ``max_overlap`` of its box, or a *rival* is in
  view anywhere: another confirmed track whose evidence would confirm it as the target on its own
  and whose median d / lambda is not ``switch_margin`` above the target track's (a twin, or the
  real target coming back while a look-alike was taken for it). Prediction only, no
  new measurement. After a closeness (a crossing, an occlusion) or a miss longer than
  ``rejudge_after_miss`` s, identity is re-judged from appearance once the target is clear again,
  on ``rejudge_votes`` clean frames of the target track and of every track that was close to it:
  another such track takes the target over only if its median ratio is <= 1 and lower than the
  target track's by ``switch_margin`` (the tracker swapped them); else the target track stays the
  target if its median ratio is within ``(1 + rejudge_tolerance)`` times max(1, its median before
  the hold) (the same person, drift allowed); else the target is dropped. Held longer than
  ``max_hold`` s: dropped.

:meth:`TargetIdentity.adopt` makes a track the target without confirmation: the calibration's own
person, who is the target by definition, is followed from the first frame after the calibration.

A target whose track dies (left the view for longer than the tracker's ``max_age``) is dropped; when
it comes back it is a new track that must be confirmed again. *Re-acquisition*: for
``reacquire_time`` s after the loss, a track born since the target's last sighting and localised
within ``ambiguity_radius + reacquire_speed * (elapsed s)`` m of it (where the target can have
walked to) is confirmed on votes against a larger lambda: 1 + ``reacquire_slack`` x m times it, m
the lost track's own median d / lambda clipped to [1, 2] (the target comes back looking as it left:
at range, from behind, d above lambda), with the same conditions (nobody close, every other track
whose median is under that limit beaten by ``switch_margin``). A person who was in view beside the
target, or anyone unlocalised (RGB only), still needs the full evidence; a localised person beyond
that reach is not confirmed at all while re-acquisition is open (a twin across the room).

Re-ID scheduling (:meth:`TargetIdentity.reid_requests`): features every frame for the target, for
tracks near it (``near_radius`` m, or any box overlap), for the tracks involved in a re-judgement,
and for every track that is still undecided (fewer than ``confirm_evidence`` votes, or, without a
target, positive evidence or a window not yet full); every other track every ``reid_period``
frames, staggered by id so the work spreads over frames.
"""
import collections
import logging
from dataclasses import dataclass
from typing import Deque, Dict, List, Mapping, Optional, Sequence, Set

import numpy as np

from followme.core.checks import check_number, check_positive
from followme.core.tracking.boxes import coverage_matrix
from followme.core.tracking.identity_params import IdentityParams
from followme.core.tracking.reacquisition import Reacquisition
from followme.core.tracking.tracker import Track

log = logging.getLogger(__name__)

SEARCHING, CONFIRMING, TRACKING, HELD = "searching", "confirming", "tracking", "held"
STATES = (SEARCHING, CONFIRMING, TRACKING, HELD)


@dataclass(frozen=True)
class IdentityResult:
    """One frame's identity decision.

    ``state``: one of :data:`STATES`; ``track_id``: the target track (also while held), None without
    one; ``detection``: this frame's detection index of the target, only when tracking (the one
    measurement to give the target filter); ``candidate``: while confirming, the leading track;
    ``evidence``: the evidence of the target (or candidate), in frames' worth of full votes;
    ``confidence``: max(evidence, 0) / window in [0, 1]; ``ratio``: d / lambda of its detection this
    frame, or None when it got no feature; ``ambiguous``: held because someone is close to the
    target or a rival is in view (or the re-judgement after that is pending), not only because the
    target was missed -- its position must then not be extrapolated; ``outlier`` (tracking only):
    this frame's d / lambda is above 1 and more than ``outlier_tolerance`` above the track's
    median -- a partial view (half behind furniture) or a bad crop, whose position is biased: the
    target stays the target but its position is not measured this frame.
    """

    state: str
    track_id: Optional[int] = None
    detection: Optional[int] = None
    candidate: Optional[int] = None
    evidence: float = 0.0
    confidence: float = 0.0
    ratio: Optional[float] = None
    ambiguous: bool = False
    outlier: bool = False


class _Evidence:
    """One track's clean votes (d / lambda ratios) and its post-hold samples."""

    def __init__(self, window: int):
        self.ratios: Deque[float] = collections.deque(maxlen=window)
        self.post: List[float] = []
        self.last_vote_frame = -1
        self.judged = 0

    def evidence(self, margin: float, limit: float = 1.0) -> float:
        """Sum of the window's vote weights w(r) (module docstring) for
        ``agree_margin`` = ``margin``, against ``limit`` times lambda (1: lambda itself)."""
        if not self.ratios:
            return 0.0
        w = (limit - np.asarray(self.ratios)) / margin
        return float(np.clip(w, -1.0, 1.0).sum())

    @property
    def median(self) -> float:
        return float(np.median(self.ratios)) if self.ratios else float("inf")


class TargetIdentity:
    """Decides per frame which track is the target from the tracks and their Re-ID distances."""

    def __init__(self, params: Optional[IdentityParams] = None, **overrides):
        if params is None:
            params = IdentityParams(**overrides)
        elif overrides:
            params = IdentityParams(**{**params.__dict__, **overrides})
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Forget the target and every track's evidence (e.g. after a new calibration)."""
        self._evidence: Dict[int, _Evidence] = {}
        self._frame = 0
        self.target: Optional[int] = None
        self._hold_start: Optional[float] = None
        self._rejudge = False
        self._involved: Set[int] = set()
        self._ambiguous = False
        self._reference = 1.0
        self.reacquisition = Reacquisition(lambda: self.params)
        self.last = IdentityResult(SEARCHING)

    def adopt(self, track_id: int) -> None:
        """Make ``track_id`` the target now, unconfirmed (the calibration's person). A track that is
        gone at the next :meth:`update` is dropped there like any ended target."""
        self._end_hold()
        self.target = int(track_id)
        self._reference = 1.0
        self.reacquisition.close()
        log.info("track %d is the target (the calibration's person)", self.target)

    def resume(self, sighting) -> None:
        """Open re-acquisition at a :class:`~followme.core.tracking.sighting.Sighting` from before
        this object existed (a respawned node: the one it saved); ignored while there is a target.
        Closed at the next frames if more than ``reacquire_time`` old (or in the future)."""
        if self.target is None:
            self.reacquisition.resume(sighting)

    # -- Re-ID scheduling --------------------------------------------------------------------------
    def reid_requests(self, tracks: Sequence[Track]) -> Set[int]:
        """Ids of this frame's matched tracks that need a Re-ID feature
        (call before :meth:`update`)."""
        p = self.params
        frame = self._frame + 1
        target = next((t for t in tracks if t.track_id == self.target), None)
        near = set(self._close(target, tracks, p.near_radius, 0.0)) if target is not None else set()
        limit = self.reacquisition.limit()          # (1 unless re-acquisition is open)
        wanted = set()
        for track in tracks:
            if not track.matched:
                continue
            tid = track.track_id
            ev = self._evidence.get(tid)
            votes = 0 if ev is None else len(ev.ratios)
            undecided = votes < p.confirm_evidence or \
                (self.target is None
                 and (votes < p.window or ev.evidence(p.agree_margin, limit) > 0))
            if tid == self.target or tid in near or tid in self._involved or undecided \
                    or (frame + tid) % p.reid_period == 0:
                wanted.add(tid)
        return wanted

    # -- per frame ---------------------------------------------------------------------------------
    def update(self, tracks: Sequence[Track], distances: Mapping[int, float], threshold: float,
               stamp: float) -> IdentityResult:
        """This frame's decision from the tracker's ``tracks`` and ``distances`` (track id -> Re-ID
        distance d, for the tracks that got a feature), with the model's lambda ``threshold``."""
        threshold = check_positive("threshold", threshold)
        stamp = check_number("stamp", stamp)
        self._frame += 1
        live = {t.track_id: t for t in tracks}
        self._evidence = {tid: ev for tid, ev in self._evidence.items() if tid in live}
        self._involved &= set(live)
        covered = self._covered(tracks)
        ratios = {}
        for tid, d in distances.items():
            track = live.get(tid)
            if track is None or not track.matched:
                raise ValueError(f"distances: track {tid!r} is not a track matched in this frame")
            d = check_number(f"distances[{tid}]", d, low=0.0)
            ratios[tid] = d / threshold
            ev = self._evidence.setdefault(tid, _Evidence(self.params.window))
            ev.judged += 1
            if covered.get(tid, 0.0) <= self.params.max_overlap:
                ev.ratios.append(ratios[tid])
                ev.post.append(ratios[tid])
                ev.last_vote_frame = self._frame
        if self.target is not None and self.target not in live:
            log.info("target track %d ended (out of view longer than the tracker keeps it)",
                     self.target)
            self._drop(lost=True)
        if self.target is None:
            result = self._search(live, ratios, stamp)
        else:
            result = self._follow(live, ratios, stamp)
        self.last = result
        return result

    def _search(self, live: Dict[int, Track], ratios: Dict[int, float],
                stamp: float) -> IdentityResult:
        p = self.params
        self.reacquisition.expire(stamp)
        for loose in (False, True):
            if loose and not self.reacquisition.open:
                continue
            limit = self.reacquisition.limit() if loose else 1.0
            passing = []
            for tid, track in live.items():
                ev = self._evidence.get(tid)
                if ev is None or not track.confirmed or not track.matched \
                        or ev.last_vote_frame != self._frame:
                    continue
                if not loose and self.reacquisition.excludes(track, stamp):
                    continue                # beyond where the lost target can have walked: not it
                if loose and not self.reacquisition.reachable(track, stamp):
                    continue
                if ev.evidence(p.agree_margin, limit) >= p.confirm_evidence \
                        and ev.ratios[-1] <= limit and not self._close(track, live.values()):
                    passing.append(tid)
            if not passing:
                continue
            best = min(passing, key=lambda tid: self._evidence[tid].median)
            # every other track that looks like the target too (median d under the limit)
            # must be beaten
            rivals = [ev.median for tid, ev in self._evidence.items()
                      if tid != best and ev.median <= limit]
            if all(self._evidence[best].median + p.switch_margin <= m for m in rivals):
                log.info("track %d %s (evidence %.1f over %d frames)", best,
                         "is the target again, re-acquired where it was lost" if loose
                         else "confirmed as the target",
                         self._evidence[best].evidence(p.agree_margin, limit),
                         len(self._evidence[best].ratios))
                self.target = best
                self.reacquisition.close()
                self._reference = self._evidence[best].median
                return self._result(TRACKING, best, live[best].detection, ratios)
        scored = [(ev.evidence(self.params.agree_margin), tid)
                  for tid, ev in self._evidence.items()]
        leading = max((e for e in scored if e[0] > 0), default=None)
        if leading is None:
            return IdentityResult(SEARCHING)
        evidence, tid = leading
        return IdentityResult(CONFIRMING, candidate=tid, evidence=round(evidence, 3),
                              confidence=min(evidence / float(p.window), 1.0),
                              ratio=ratios.get(tid))

    def _follow(self, live: Dict[int, Track], ratios: Dict[int, float],
                stamp: float) -> IdentityResult:
        p = self.params
        track = live[self.target]
        missed = not track.matched
        others = list(live.values())
        if missed:
            # a track born since the target's last match, not yet confirmed, is not surely
            # someone else: most often the target itself, re-detected off its gate
            # (a half-hidden person's centroid)
            others = [o for o in others if o.confirmed or o.first_seen <= track.last_seen]
        close = self._close(track, others)
        if close:
            self._involved |= set(close)
            self._rejudge = True
        if missed and stamp - track.last_seen > p.rejudge_after_miss:
            self._rejudge = True
        rivals = self._rivals(live)
        if rivals:
            self._involved |= set(rivals)
            self._rejudge = True
        if close or rivals or (missed and self._close(track, others, p.near_radius, 0.0)):
            self._ambiguous = True          # (a miss with someone near: an occlusion)
        if close or missed or rivals:
            return self._hold(live, ratios, stamp, ambiguous=self._ambiguous)
        if self._rejudge:
            target_ev = self._evidence.get(self.target)
            involved = [tid for tid in self._involved
                        if tid in self._evidence
                        and len(self._evidence[tid].post) >= p.rejudge_votes]
            if target_ev is None or len(target_ev.post) < p.rejudge_votes:
                return self._hold(live, ratios, stamp, clear_post=False, ambiguous=self._ambiguous)
            own = float(np.median(target_ev.post))
            other = min(involved, key=lambda tid: float(np.median(self._evidence[tid].post)),
                        default=None)
            other_median = (float(np.median(self._evidence[other].post)) if other is not None
                            else float("inf"))
            if other is not None and other_median <= 1.0 and other_median + p.switch_margin <= own:
                log.warning("after a crossing track %d looks like the target "
                            "(median d/lambda %.2f) and track %d does not (%.2f): "
                            "the target is track %d",
                            other, other_median, self.target, own, other)
                self.target = other
                self._end_hold()
                return self._result(TRACKING, other, live[other].detection, ratios)
            if own <= (1.0 + p.rejudge_tolerance) * max(1.0, self._reference):
                self._end_hold()
            else:
                log.info("target track %d re-judged and rejected "
                         "(median d/lambda %.2f, %.2f before)", self.target, own, self._reference)
                self._drop()
                return self._search(live, ratios, stamp)
        ev = self._evidence.get(self.target)
        if ev is not None and ev.ratios and not self._rejudge:
            self._reference = ev.median
        ratio = ratios.get(self.target)
        outlier = (ratio is not None and ev is not None and ev.ratios and ratio > 1.0
                   and ratio > (1.0 + p.outlier_tolerance) * ev.median)
        if track.position is not None and not outlier:
            self.reacquisition.seen(track.position, track.last_seen, ev.median)
        return self._result(TRACKING, self.target, track.detection, ratios, outlier=bool(outlier))

    def _rivals(self, live: Dict[int, Track]) -> List[int]:
        """Other confirmed tracks that would be confirmed as the target themselves (evidence >=
        ``confirm_evidence``) and that the target track does not clearly out-look (its median d /
        lambda is not ``switch_margin`` below theirs): the target is ambiguous anywhere in view."""
        p = self.params
        own = self._evidence.get(self.target)
        own_median = own.median if own is not None and own.ratios else float("inf")
        rivals = []
        for tid, ev in self._evidence.items():
            track = live.get(tid)
            if tid == self.target or track is None or not track.confirmed or not ev.ratios:
                continue
            if ev.evidence(p.agree_margin) >= p.confirm_evidence \
                    and not own_median + p.switch_margin <= ev.median:
                rivals.append(tid)
        return rivals

    def _hold(self, live, ratios, stamp: float, clear_post: bool = True,
              ambiguous: bool = True) -> IdentityResult:
        if self._hold_start is None:
            self._hold_start = stamp
        if stamp - self._hold_start > self.params.max_hold:
            log.info("target track %d held for %.1f s without a clear view: dropped", self.target,
                     stamp - self._hold_start)
            self._drop(lost=True)
            return self._search(live, ratios, stamp)
        if clear_post:              # only frames after the separation count for the re-judgement
            for tid in self._involved | {self.target}:
                if tid in self._evidence:
                    self._evidence[tid].post.clear()
        return self._result(HELD, self.target, None, ratios, ambiguous)

    def _end_hold(self) -> None:
        self._ambiguous = False
        self._hold_start = None
        self._rejudge = False
        self._involved = set()

    def _drop(self, lost: bool = False) -> None:
        """No target; ``lost`` (its track ended, or held too long): re-acquisition looks
        where it was last seen (not after a re-judgement rejected it: that sighting may be
        someone else's)."""
        self.target = None
        self.reacquisition.lose(lost)
        self._end_hold()

    def _result(self, state: str, tid: int, detection: Optional[int], ratios,
                ambiguous: bool = False, outlier: bool = False) -> IdentityResult:
        ev = self._evidence.get(tid)
        evidence = 0.0 if ev is None else ev.evidence(self.params.agree_margin)
        return IdentityResult(state, track_id=tid, detection=detection, evidence=round(evidence, 3),
                              confidence=min(max(evidence, 0.0) / float(self.params.window), 1.0),
                              ratio=ratios.get(tid), ambiguous=ambiguous, outlier=outlier)

    # -- geometry ----------------------------------------------------------------------------------
    def _close(self, track: Track, others, radius: Optional[float] = None,
               overlap: Optional[float] = None) -> List[int]:
        """Ids of the other tracks close to ``track``: within ``radius`` m in the map when both are
        localised, or covering more than ``overlap`` of its box."""
        radius = self.params.ambiguity_radius if radius is None else radius
        overlap = self.params.max_overlap if overlap is None else overlap
        others = [o for o in others if o.track_id != track.track_id]
        if not others:
            return []
        cover = coverage_matrix(np.asarray([track.box], float),
                                np.asarray([o.box for o in others], float))[0]
        close = []
        for other, c in zip(others, cover):
            near = (track.position is not None and other.position is not None
                    and float(np.linalg.norm(track.position - other.position)) < radius)
            if near or c > overlap:
                close.append(other.track_id)
        return close

    @staticmethod
    def _covered(tracks: Sequence[Track]) -> Dict[int, float]:
        """Per matched track, the largest fraction of its box covered by another matched
        track's box."""
        matched = [t for t in tracks if t.matched]
        if len(matched) < 2:
            return {t.track_id: 0.0 for t in matched}
        boxes = np.asarray([t.box for t in matched], float)
        cover = coverage_matrix(boxes, boxes)
        np.fill_diagonal(cover, 0.0)
        return {t.track_id: float(c) for t, c in zip(matched, cover.max(axis=1))}
