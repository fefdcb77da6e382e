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

A target whose track dies (left the view for longer than the tracker's ``max_age``) is dropped;
when it comes back it is a new track that must be confirmed again.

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

from followme.core.checks import check_int, check_number, check_positive
from followme.core.tracking.boxes import coverage_matrix
from followme.core.tracking.tracker import Track

log = logging.getLogger(__name__)

SEARCHING, CONFIRMING, TRACKING, HELD = "searching", "confirming", "tracking", "held"
STATES = (SEARCHING, CONFIRMING, TRACKING, HELD)


@dataclass(frozen=True)
class IdentityParams:
    """TargetIdentity parameters (see the module docstring for how each is used).

    window: clean judged frames a track's evidence is summed over.
    confirm_evidence: the evidence (sum of vote weights, <= window) a track needs to become the target.
    agree_margin: how far under lambda (as a fraction of it) a frame's d must be to count a full vote.
    rejudge_votes: clean frames of each involved track before a re-judgement.
    switch_margin: lower median d / lambda another track needs to take the target over.
    rejudge_tolerance: relative rise of the target's median d / lambda still accepted after a hold.
    ambiguity_radius: m, another localised person this close holds the target.
    max_overlap: fraction of a box another visible person's box may cover (more: the target is
        held and the frame's vote of the covered track is not counted).
    rejudge_after_miss: s, a miss of the target this long is re-judged like a crossing.
    max_hold: s, the longest the target is held before it is dropped.
    near_radius: m, tracks this close to the target get features every frame.
    reid_period: frames between features of settled tracks (1 = every track every frame).
    outlier_tolerance: a tracked target's frame with d / lambda above 1 and above (1 + this) times
        the track's median is an outlier: identity kept, position not measured.
    """

    window: int = 12
    confirm_evidence: float = 5.0
    agree_margin: float = 0.15
    rejudge_votes: int = 3
    switch_margin: float = 0.2
    rejudge_tolerance: float = 0.3
    ambiguity_radius: float = 1.0
    max_overlap: float = 0.3
    rejudge_after_miss: float = 0.5
    max_hold: float = 10.0
    near_radius: float = 2.0
    reid_period: int = 5
    outlier_tolerance: float = 0.3

    def __post_init__(self):
        object.__setattr__(self, "window", check_int("window", self.window, low=1, high=1000))
        object.__setattr__(self, "confirm_evidence", check_number("confirm_evidence", self.confirm_evidence,
                                                                  low=0.1, high=self.window))
        object.__setattr__(self, "agree_margin", check_number("agree_margin", self.agree_margin,
                                                              low=0.01, high=1.0))
        object.__setattr__(self, "rejudge_votes", check_int("rejudge_votes", self.rejudge_votes, low=1,
                                                            high=self.window))
        object.__setattr__(self, "reid_period", check_int("reid_period", self.reid_period, low=1, high=1000))
        for name in ("switch_margin", "rejudge_tolerance", "rejudge_after_miss", "outlier_tolerance"):
            object.__setattr__(self, name, check_number(name, getattr(self, name), low=0.0))
        for name in ("ambiguity_radius", "max_hold", "near_radius"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(self, "max_overlap", check_number("max_overlap", self.max_overlap, low=0.0, high=1.0))


@dataclass(frozen=True)
class IdentityResult:
    """One frame's identity decision.

    ``state``: one of :data:`STATES`; ``track_id``: the target track (also while held), None
    without one; ``detection``: this frame's detection index of the target, only when tracking
    (the one measurement to give the target filter); ``candidate``: while confirming, the leading
    track; ``evidence``: the evidence of the target (or candidate), in frames' worth of full
    votes; ``confidence``: max(evidence, 0) / window in [0, 1]; ``ratio``: d / lambda of its
    detection this frame, or None when it got no feature; ``ambiguous``: held because someone is
    close to the target or a rival is in view (or the re-judgement after that is pending), not only
    because the target was missed -- its position must then not be extrapolated; ``outlier``
    (tracking only): this frame's d / lambda is above 1 and more than ``outlier_tolerance`` above the
    track's median -- a partial view (half behind furniture) or a bad crop, whose position is biased:
    the target stays the target but its position is not measured this frame.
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

    def evidence(self, margin: float) -> float:
        """Sum of the window's vote weights w(r) (module docstring) for ``agree_margin`` = ``margin``."""
        if not self.ratios:
            return 0.0
        w = (1.0 - np.asarray(self.ratios)) / margin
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
        self.last = IdentityResult(SEARCHING)

    # -- Re-ID scheduling ----------------------------------------------------------------------------
    def reid_requests(self, tracks: Sequence[Track]) -> Set[int]:
        """Ids of this frame's matched tracks that need a Re-ID feature (call before :meth:`update`)."""
        p = self.params
        frame = self._frame + 1
        target = next((t for t in tracks if t.track_id == self.target), None)
        near = set(self._close(target, tracks, p.near_radius, 0.0)) if target is not None else set()
        wanted = set()
        for track in tracks:
            if not track.matched:
                continue
            tid = track.track_id
            ev = self._evidence.get(tid)
            votes = 0 if ev is None else len(ev.ratios)
            undecided = votes < p.confirm_evidence or \
                (self.target is None and (votes < p.window or ev.evidence(self.params.agree_margin) > 0))
            if tid == self.target or tid in near or tid in self._involved or undecided \
                    or (frame + tid) % p.reid_period == 0:
                wanted.add(tid)
        return wanted

    # -- per frame -----------------------------------------------------------------------------------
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
            log.info("target track %d ended (out of view longer than the tracker keeps it)", self.target)
            self._drop()
        if self.target is None:
            result = self._search(live, ratios)
        else:
            result = self._follow(live, ratios, stamp)
        self.last = result
        return result

    def _search(self, live: Dict[int, Track], ratios: Dict[int, float]) -> IdentityResult:
        p = self.params
        passing = []
        for tid, track in live.items():
            ev = self._evidence.get(tid)
            if ev is None or not track.confirmed or not track.matched or ev.last_vote_frame != self._frame:
                continue
            if ev.evidence(self.params.agree_margin) >= p.confirm_evidence and ev.ratios[-1] <= 1.0 \
                    and not self._close(track, live.values()):
                passing.append(tid)
        if passing:
            best = min(passing, key=lambda tid: self._evidence[tid].median)
            # every other track that looks like the target too (median d <= lambda) must be beaten
            rivals = [ev.median for tid, ev in self._evidence.items() if tid != best and ev.median <= 1.0]
            if all(self._evidence[best].median + p.switch_margin <= m for m in rivals):
                log.info("track %d confirmed as the target (evidence %.1f over %d frames)", best,
                         self._evidence[best].evidence(self.params.agree_margin), len(self._evidence[best].ratios))
                self.target = best
                self._reference = self._evidence[best].median
                return self._result(TRACKING, best, live[best].detection, ratios)
        scored = [(ev.evidence(self.params.agree_margin), tid) for tid, ev in self._evidence.items()]
        leading = max((e for e in scored if e[0] > 0), default=None)
        if leading is None:
            return IdentityResult(SEARCHING)
        evidence, tid = leading
        return IdentityResult(CONFIRMING, candidate=tid, evidence=round(evidence, 3),
                              confidence=min(evidence / float(p.window), 1.0), ratio=ratios.get(tid))

    def _follow(self, live: Dict[int, Track], ratios: Dict[int, float], stamp: float) -> IdentityResult:
        p = self.params
        track = live[self.target]
        missed = not track.matched
        others = list(live.values())
        if missed:      # a track born since the target's last match, not yet confirmed, is not surely someone
            # else: most often the target itself, re-detected off its gate (a half-hidden person's centroid)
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
                        if tid in self._evidence and len(self._evidence[tid].post) >= p.rejudge_votes]
            if target_ev is None or len(target_ev.post) < p.rejudge_votes:
                return self._hold(live, ratios, stamp, clear_post=False, ambiguous=self._ambiguous)
            own = float(np.median(target_ev.post))
            other = min(involved, key=lambda tid: float(np.median(self._evidence[tid].post)), default=None)
            other_median = float(np.median(self._evidence[other].post)) if other is not None else float("inf")
            if other is not None and other_median <= 1.0 and other_median + p.switch_margin <= own:
                log.warning("after a crossing track %d looks like the target (median d/lambda %.2f) and track "
                            "%d does not (%.2f): the target is track %d", other, other_median, self.target, own, other)
                self.target = other
                self._end_hold()
                return self._result(TRACKING, other, live[other].detection, ratios)
            if own <= (1.0 + p.rejudge_tolerance) * max(1.0, self._reference):
                self._end_hold()
            else:
                log.info("target track %d re-judged and rejected (median d/lambda %.2f, %.2f before)",
                         self.target, own, self._reference)
                self._drop()
                return self._search(live, ratios)
        ev = self._evidence.get(self.target)
        if ev is not None and ev.ratios and not self._rejudge:
            self._reference = ev.median
        ratio = ratios.get(self.target)
        outlier = (ratio is not None and ev is not None and ev.ratios and ratio > 1.0
                   and ratio > (1.0 + p.outlier_tolerance) * ev.median)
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
            if ev.evidence(p.agree_margin) >= p.confirm_evidence and not own_median + p.switch_margin <= ev.median:
                rivals.append(tid)
        return rivals

    def _hold(self, live, ratios, stamp: float, clear_post: bool = True, ambiguous: bool = True) -> IdentityResult:
        if self._hold_start is None:
            self._hold_start = stamp
        if stamp - self._hold_start > self.params.max_hold:
            log.info("target track %d held for %.1f s without a clear view: dropped", self.target,
                     stamp - self._hold_start)
            self._drop()
            return self._search(live, ratios)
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

    def _drop(self) -> None:
        self.target = None
        self._end_hold()

    def _result(self, state: str, tid: int, detection: Optional[int], ratios,
                ambiguous: bool = False, outlier: bool = False) -> IdentityResult:
        ev = self._evidence.get(tid)
        evidence = 0.0 if ev is None else ev.evidence(self.params.agree_margin)
        return IdentityResult(state, track_id=tid, detection=detection, evidence=round(evidence, 3),
                              confidence=min(max(evidence, 0.0) / float(self.params.window), 1.0),
                              ratio=ratios.get(tid), ambiguous=ambiguous, outlier=outlier)

    # -- geometry ------------------------------------------------------------------------------------
    def _close(self, track: Track, others, radius: Optional[float] = None,
               overlap: Optional[float] = None) -> List[int]:
        """Ids of the other tracks close to ``track``: within ``radius`` m in the map when both are
        localised, or covering more than ``overlap`` of its box."""
        radius = self.params.ambiguity_radius if radius is None else radius
        overlap = self.params.max_overlap if overlap is None else overlap
        others = [o for o in others if o.track_id != track.track_id]
        if not others:
            return []
        cover = coverage_matrix(np.asarray([track.box], float), np.asarray([o.box for o in others], float))[0]
        close = []
        for other, c in zip(others, cover):
            near = (track.position is not None and other.position is not None
                    and float(np.linalg.norm(track.position - other.position)) < radius)
            if near or c > overlap:
                close.append(other.track_id)
        return close

    @staticmethod
    def _covered(tracks: Sequence[Track]) -> Dict[int, float]:
        """Per matched track, the largest fraction of its box covered by another matched track's box."""
        matched = [t for t in tracks if t.matched]
        if len(matched) < 2:
            return {t.track_id: 0.0 for t in matched}
        boxes = np.asarray([t.box for t in matched], float)
        cover = coverage_matrix(boxes, boxes)
        np.fill_diagonal(cover, 0.0)
        return {t.track_id: float(c) for t, c in zip(matched, cover.max(axis=1))}
