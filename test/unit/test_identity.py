"""followme.core.tracking.identity: track-level identity with the real tracker (norfair)
and a real TargetModel calibrated on synthetic Re-ID features: crossing, occlusion,
look-alike, re-entry, drift."""
import math
from dataclasses import dataclass, field
from typing import Callable, List, Optional

import numpy as np
import pytest

from followme.core.target.model import TargetModel
from followme.core.tracking.identity import CONFIRMING, HELD, SEARCHING, TRACKING, TargetIdentity
from followme.core.tracking.identity_params import IdentityParams
from followme.core.tracking.tracker import PeopleTracker, PersonDetection, Track

F, CX, CY, WIDTH = 500.0, 320.0, 240.0, 640
DIM = 64
FPS = 10.0


@dataclass
class Person:
    """A scripted person: ``path(t)`` -> map (x, y) or None (gone); ``look(t)`` -> feature mean."""

    name: str
    path: Callable[[float], Optional[tuple]]
    look: Callable[[float], np.ndarray]
    height: float = 1.7


@dataclass
class Frame:
    t: float
    names: List[str]                          # who each detection is
    detections: List[PersonDetection]
    features: np.ndarray


def box_of(x, y, height):
    u = CX - F * y / x
    half = F * 0.25 / x
    return (u - half, CY - F * (height - 1.2) / x, u + half, CY + F * 1.2 / x)


def render(people, t, rng, max_depth=8.0, noise=1.0):
    """Who the camera (origin, looking along +x) detects at ``t``: in view, not hidden behind a
    nearer person's box by more than 70 %; features = the look + N(0, noise)."""
    visible = []
    for person in people:
        at = person.path(t)
        if at is None or at[0] <= 0.5:
            continue
        box = box_of(at[0], at[1], person.height)
        if box[2] <= 0 or box[0] >= WIDTH:
            continue
        visible.append((at, box, person))
    frame = Frame(t, [], [], np.zeros((0, DIM)))
    feats = []
    for at, box, person in visible:
        hidden = 0.0
        for at2, box2, _ in visible:
            if at2[0] < at[0]:
                w = max(0.0, min(box[2], box2[2]) - max(box[0], box2[0]))
                hidden = max(hidden, w / (box[2] - box[0]))
        if hidden > 0.7:
            continue
        frame.names.append(person.name)
        frame.detections.append(PersonDetection(box, at if at[0] < max_depth else None))
        feats.append(person.look(t) + rng.normal(0.0, noise, DIM))
    frame.features = np.array(feats).reshape(-1, DIM)
    return frame


def looks(seed, n):
    rng = np.random.default_rng(seed)
    return [rng.normal(0.0, 1.0, DIM) * 1.5 for _ in range(n)]


TARGET_LOOK, OTHER_LOOK, THIRD_LOOK = looks(1, 3)
#: a look-alike: the target's look plus a small offset (under lambda in some frames, not in most)
LOOKALIKE_LOOK = TARGET_LOOK + np.random.default_rng(7).normal(0.0, 1.0, DIM) * 0.8


def calibrate(rng, look=TARGET_LOOK, n=60, noise=1.0):
    return TargetModel.calibrate(look + rng.normal(0.0, noise, (n, DIM)), k=2.0,
                                 extractor="synthetic")


@dataclass
class Run:
    """Per frame: the identity result, who its chosen detection is, and the paper's choice."""

    results: list = field(default_factory=list)
    chosen: list = field(default_factory=list)
    paper: list = field(default_factory=list)
    requests: list = field(default_factory=list)
    frames: list = field(default_factory=list)
    track_of: list = field(default_factory=list)

    def wrong(self, name="target"):
        return sum(c is not None and c != name for c in self.chosen)

    def paper_wrong(self, name="target"):
        return sum(c is not None and c != name for c in self.paper)


def run(people, duration, seed=0, model=None, identity=None, all_features=False, max_depth=8.0,
        noise=1.0):
    rng = np.random.default_rng(seed)
    model = model or calibrate(np.random.default_rng(seed + 100))
    tracker = PeopleTracker()
    identity = identity or TargetIdentity()
    out = Run()
    for k in range(int(duration * FPS)):
        t = k / FPS
        frame = render(people, t, rng, max_depth=max_depth, noise=noise)
        tracks = tracker.update(frame.detections, t)
        wanted = ({t_.track_id for t_ in tracks if t_.matched} if all_features
                  else identity.reid_requests(tracks))
        distances = {tr.track_id: float(model.distance(frame.features[tr.detection])[0])
                     for tr in tracks if tr.track_id in wanted}
        result = identity.update(tracks, distances, model.threshold, t)
        out.results.append(result)
        out.chosen.append(frame.names[result.detection] if result.detection is not None else None)
        ident = model.identify(frame.features) if len(frame.names) else None
        out.paper.append(frame.names[ident.index]
                         if ident is not None and ident.index is not None else None)
        out.requests.append(len(wanted))
        out.frames.append(frame)
        out.track_of.append({tr.track_id: frame.names[tr.detection] for tr in tracks if tr.matched})
    return out


def standing(x, y):
    return lambda t: (x, y)


def walking(start, end, t0, t1):
    def path(t):
        f = min(max((t - t0) / (t1 - t0), 0.0), 1.0)
        return (start[0] + f * (end[0] - start[0]), start[1] + f * (end[1] - start[1]))
    return path


def constant(look):
    return lambda t: look


# -- the scenarios ---------------------------------------------------------------------------------

def test_the_target_is_confirmed_after_enough_agreeing_frames_and_then_tracked():
    people = [Person("target", standing(3.0, 0.3), constant(TARGET_LOOK)),
              Person("other", standing(4.0, -1.5), constant(OTHER_LOOK))]
    r = run(people, 5.0)
    first = next(i for i, res in enumerate(r.results) if res.state == TRACKING)
    assert first >= 4                                        # min_hits and confirm_votes frames
    assert all(res.state in (SEARCHING, CONFIRMING) for res in r.results[:first])
    assert any(res.state == CONFIRMING for res in r.results[:first])
    assert r.wrong() == 0
    tracked = [res for res in r.results[first:]]
    assert all(res.state == TRACKING for res in tracked)
    assert len({res.track_id for res in tracked}) == 1
    assert tracked[-1].confidence > 0.5 and tracked[-1].evidence >= 5


def test_a_person_crossing_in_front_holds_the_target_and_identity_comes_back():
    """Another person walks between camera and target: the target is occluded for ~0.6 s."""
    people = [Person("target", standing(3.5, 0.0), constant(TARGET_LOOK)),
              Person("crosser", walking((2.0, 2.5), (2.0, -2.5), 3.0, 8.0), constant(OTHER_LOOK))]
    r = run(people, 10.0)
    assert r.wrong() == 0
    states = [res.state for res in r.results]
    crossing = [i for i, f in enumerate(r.frames) if "target" not in f.names and i > 20]
    assert crossing, "the crosser must hide the target for some frames"
    assert all(states[i] == HELD for i in crossing)
    assert states[-1] == TRACKING and r.chosen[-1] == "target"
    tracked_ids = {res.track_id for res in r.results if res.state in (TRACKING, HELD)}
    assert len(tracked_ids) == 1                            # the same track before and after


def test_a_target_re_detected_off_its_gate_is_a_plain_miss_not_an_ambiguous_hold():
    """The target's detection jumps 1.5 m (beyond the tracker's gate: a half-hidden person's depth)
    and is born as a new track: while that track is unconfirmed the hold is a plain miss (the
    position extrapolated), not an occlusion by someone else (frozen); a confirmed person near the
    missed target is."""
    people = [Person("target", lambda t: (3.0, 0.0) if t < 3.0 else (3.0, 1.5),
                     constant(TARGET_LOOK))]
    r = run(people, 3.3)
    jump = int(3.0 * FPS)
    assert r.results[jump - 1].state == TRACKING
    assert (r.results[jump].state == HELD
            and r.results[jump].track_id == r.results[jump - 1].track_id)
    assert not any(res.ambiguous for res in r.results[jump:jump + 2])
    people = [Person("target", lambda t: (3.0, 0.0) if t < 3.0 else None, constant(TARGET_LOOK)),
              Person("other", standing(3.5, 1.0), constant(OTHER_LOOK))]
    r = run(people, 3.3)
    assert r.results[jump].state == HELD and r.results[jump].ambiguous      # someone known is near


def test_a_tracked_target_frame_that_looks_unlike_it_is_kept_but_flagged_as_an_outlier():
    """One frame of the target looks unlike it (half behind furniture, a bad crop): still the target
    (no hold, no switch) but flagged, so its biased position is not measured; drift is not."""
    people = [Person("target", standing(3.0, 0.0),
                     lambda t: OTHER_LOOK if 3.0 <= t < 3.15 else TARGET_LOOK)]
    r = run(people, 4.0)
    odd = [i for i in range(len(r.results)) if 3.0 <= i / FPS < 3.15]
    assert odd and all(r.results[i].state == TRACKING and r.results[i].outlier for i in odd)
    assert r.results[odd[0]].ratio > 1.0
    assert not any(res.outlier for i, res in enumerate(r.results) if i not in odd)
    assert r.results[-1].state == TRACKING and r.chosen[-1] == "target"
    with pytest.raises(ValueError, match="outlier_tolerance"):
        IdentityParams(outlier_tolerance=-0.1)


def test_a_look_alike_crossing_never_gets_chosen_while_the_paper_rule_does():
    people = [Person("target", standing(3.5, 0.4), constant(TARGET_LOOK)),
              Person("lookalike", walking((2.2, 3.0), (2.2, -3.0), 3.0, 10.0),
                     constant(LOOKALIKE_LOOK))]
    r = run(people, 13.0, all_features=True)
    assert r.paper_wrong() > 0, "the look-alike must fool the paper's per-frame rule sometimes"
    assert r.wrong() == 0
    assert r.chosen[-1] == "target"


def test_a_look_alike_staying_while_the_target_is_away_is_never_adopted():
    """The target leaves the view for 8 s and comes back; a look-alike stands in view all along."""
    def target_path(t):
        if t < 4.0:
            return (3.0, 0.5)
        if t < 12.0:
            return None                                      # out of view
        return (3.0, 0.5)
    people = [Person("target", target_path, constant(TARGET_LOOK)),
              Person("lookalike", standing(3.5, -1.2), constant(LOOKALIKE_LOOK))]
    r = run(people, 16.0, all_features=True)
    away = range(int(4.0 * FPS), int(12.0 * FPS))
    assert sum(r.paper[i] == "lookalike" for i in away) > 0
    assert r.wrong() == 0
    assert all(r.results[i].state != TRACKING for i in away)
    # back: a new track, confirmed again (not before confirm_votes frames), then tracked
    back = [i for i in range(int(12.0 * FPS), len(r.results)) if r.results[i].state == TRACKING]
    assert back and back[0] >= int(12.0 * FPS) + 4
    before = r.results[int(3.5 * FPS)].track_id
    assert r.results[back[-1]].track_id != before
    assert r.chosen[back[-1]] == "target"


def test_the_target_stays_the_target_when_its_distance_drifts_above_lambda():
    """Walking from 2.5 to 7 m, the target's look drifts (range, viewpoint): d rises past lambda."""
    drift = np.random.default_rng(3).normal(0.0, 1.0, DIM)

    def look(t):
        return TARGET_LOOK + drift * min(max(t - 3.0, 0.0) / 10.0, 1.0) * 1.2

    people = [Person("target", walking((2.5, 0.0), (7.0, 0.5), 3.0, 13.0), look),
              Person("other", standing(4.0, -2.0), constant(OTHER_LOOK))]
    r = run(people, 15.0, all_features=True)
    late = range(int(11.0 * FPS), len(r.results))
    assert all(r.results[i].ratio is None or r.results[i].ratio > 1.0 for i in late[-5:])
    assert sum(r.paper[i] == "target" for i in late) < 0.5 * len(late)   # the paper loses it
    assert all(r.chosen[i] == "target" for i in late)                     # the track keeps it
    assert r.wrong() == 0


def test_two_people_walking_through_each_other_are_re_judged_by_appearance():
    """Target and another person cross in the map (0.3 m apart at the closest), no depth
    ordering helps: the target is held while they are close, then judged again."""
    people = [Person("target", walking((3.0, 1.5), (3.3, -1.5), 3.0, 9.0), constant(TARGET_LOOK)),
              Person("other", walking((3.3, -1.5), (3.0, 1.5), 3.0, 9.0), constant(OTHER_LOOK))]
    r = run(people, 12.0)
    assert r.wrong() == 0
    middle = int(6.0 * FPS)
    assert r.results[middle].state == HELD
    assert r.results[-1].state == TRACKING and r.chosen[-1] == "target"


def test_two_identical_people_side_by_side_are_never_adopted():
    """Two people dressed exactly alike, neither can be told apart: nobody becomes the target."""
    people = [Person("target", standing(3.0, 0.8), constant(TARGET_LOOK)),
              Person("twin", standing(3.0, -0.8), constant(TARGET_LOOK))]
    r = run(people, 5.0)
    assert all(res.state in (SEARCHING, CONFIRMING) for res in r.results)


# -- re-judgement logic on hand-made tracks --------------------------------------------------------

def track(tid, box, position=None, detection=0, t=0.0):
    return Track(track_id=tid, box=box,
                 position=None if position is None else np.asarray(position, float),
                 velocity=None, detection=detection, confirmed=True, first_seen=0.0,
                 last_seen=t, hits=10)


def test_a_swap_during_a_crossing_is_undone_by_appearance():
    """The tracker swapped ids while two people were close: after they separate, the track that
    now carries the target's appearance becomes the target."""
    identity = TargetIdentity(agree_margin=0.2)
    a_box, b_box = (100, 100, 180, 300), (400, 100, 480, 300)
    t = 0.0
    for _ in range(6):                                     # a is the target, b is someone else
        result = identity.update([track(1, a_box, (3, 1), 0, t), track(2, b_box, (3, -1), 1, t)],
                                 {1: 0.8, 2: 3.0}, 1.0, t)
        t += 0.1
    assert result.state == TRACKING and result.track_id == 1
    for _ in range(5):                                     # close together (0.4 m)
        result = identity.update([track(1, a_box, (3, 0.2), 0, t),
                                  track(2, b_box, (3, -0.2), 1, t)],
                                 {1: 2.0, 2: 2.0}, 1.0, t)
        t += 0.1
        assert result.state == HELD and result.detection is None
    states = []
    for _ in range(4):                                     # apart again, but ids swapped
        result = identity.update([track(1, a_box, (3, 1), 0, t), track(2, b_box, (3, -1), 1, t)],
                                 {1: 3.0, 2: 0.8}, 1.0, t)
        states.append((result.state, result.track_id))
        t += 0.1
    assert states[0] == (HELD, 1) and states[1] == (HELD, 1)
    assert states[2] == (TRACKING, 2) and result.detection == 1


def test_a_twin_that_looks_like_the_target_holds_it_until_it_leaves_then_continuity_decides():
    identity = TargetIdentity(agree_margin=0.2)
    a_box, b_box = (100, 100, 180, 300), (400, 100, 480, 300)
    t = 0.0
    states = []
    for step in range(16):
        apart = step < 6 or step >= 10
        pa, pb = ((3, 1), (3, -1)) if apart else ((3, 0.2), (3, -0.2))
        twin = 3.0 if step < 6 else 0.85          # the twin came from behind, then turned
        result = identity.update([track(1, a_box, pa, 0, t), track(2, b_box, pb, 1, t)],
                                 {1: 0.8, 2: twin}, 1.0, t)
        states.append(result.state)
        t += 0.1
    assert states[5] == TRACKING                  # confirmed on its own appearance first
    # ambiguous: no guess
    assert result.state == HELD and result.track_id == 1 and result.detection is None
    for _ in range(4):                            # the twin walked out of view
        result = identity.update([track(1, a_box, (3, 1), 0, t)], {1: 0.8}, 1.0, t)
        t += 0.1
    assert result.state == TRACKING and result.track_id == 1


def test_a_rival_anywhere_in_view_that_looks_as_much_like_the_target_holds_it():
    identity = TargetIdentity(agree_margin=0.2)
    a_box, b_box = (100, 100, 180, 300), (400, 100, 480, 300)
    t = 0.0
    for _ in range(8):                            # the target alone, confirmed
        result = identity.update([track(1, a_box, (3, 1), 0, t)], {1: 0.7}, 1.0, t)
        t += 0.1
    assert result.state == TRACKING
    states = []
    for _ in range(12):                           # far from it, someone who looks as much like it
        result = identity.update([track(1, a_box, (3, 1), 0, t), track(2, b_box, (3, -2), 1, t)],
                                 {1: 0.7, 2: 0.65}, 1.0, t)
        states.append(result.state)
        t += 0.1
    # held once the rival's evidence is complete
    assert states[0] == TRACKING and states[-1] == HELD
    identity = TargetIdentity(agree_margin=0.2)
    for _ in range(8):
        identity.update([track(1, a_box, (3, 1), 0, t)], {1: 0.5}, 1.0, t)
        t += 0.1
    for _ in range(12):                           # a weaker look-alike (d clearly higher): no hold
        result = identity.update([track(1, a_box, (3, 1), 0, t), track(2, b_box, (3, -2), 1, t)],
                                 {1: 0.5, 2: 0.75}, 1.0, t)
        assert result.state == TRACKING
        t += 0.1


def test_a_target_whose_appearance_is_gone_after_a_crossing_is_dropped():
    identity = TargetIdentity(agree_margin=0.2)
    a_box, b_box = (100, 100, 180, 300), (400, 100, 480, 300)
    t = 0.0
    for step in range(14):
        apart = step < 6 or step >= 9
        pa, pb = ((3, 1), (3, -1)) if apart else ((3, 0.2), (3, -0.2))
        ra = 0.8 if step < 6 else 4.0
        result = identity.update([track(1, a_box, pa, 0, t), track(2, b_box, pb, 1, t)],
                                 {1: ra, 2: 3.0}, 1.0, t)
        t += 0.1
    assert result.state == SEARCHING and result.track_id is None


def test_an_adopted_track_is_tracked_at_once_and_an_adopted_track_that_is_gone_is_dropped():
    identity = TargetIdentity()
    identity.adopt(4)
    result = identity.update([track(4, (100, 100, 180, 300), (3, 1))], {4: 1.4}, 1.0, 0.0)
    # d above lambda: kept
    assert result.state == TRACKING and result.track_id == 4 and result.detection == 0
    identity.adopt(9)
    assert identity.update([track(4, (100, 100, 180, 300), (3, 1))],
                           {4: 0.5}, 1.0, 0.1).state != TRACKING
    assert identity.target is None
    with pytest.raises(ValueError):
        identity.adopt("not a track id")


def lose_target_then_show(identity, newcomer_at, ratio, born=2.0, frames=10, start=2.0, before=0.5):
    """Track 1 is the target at (3, 1) with d / lambda ``before`` until 1.0 s (adopted), then
    gone; from ``start`` s a track 2 born at ``born`` s stands at ``newcomer_at`` (None:
    unlocalised) with d / lambda ``ratio``. Its states."""
    t = 0.0
    identity.adopt(1)
    while t < 1.0:
        assert identity.update([track(1, (100, 100, 180, 300), (3, 1), 0, t)],
                               {1: before}, 1.0, t).state == TRACKING
        t += 0.1
    assert identity.target == 1
    identity.update([], {}, 1.0, 1.5)                        # its track ended: lost
    assert identity.target is None
    states = []
    for k in range(frames):
        t = start + 0.1 * k
        newcomer = Track(2, (300, 100, 380, 300),
                         None if newcomer_at is None else np.asarray(newcomer_at, float),
                         None, 0, True, born, t, 10)
        states.append(identity.update([newcomer], {2: ratio}, 1.0, t).state)
    return states


def test_the_target_back_where_it_was_lost_at_d_near_lambda_is_re_acquired():
    states = lose_target_then_show(TargetIdentity(), (4.0, 1.5), 1.1)
    assert TRACKING in states and states.index(TRACKING) >= 4    # on agreeing frames, not the first
    assert TRACKING not in lose_target_then_show(TargetIdentity(reacquire_slack=0.0),
                                                 (4.0, 1.5), 1.1)
    # too near the limit (1.5)
    assert TRACKING not in lose_target_then_show(TargetIdentity(), (4.0, 1.5), 1.45)


def test_a_target_lost_at_range_is_re_acquired_as_it_left_not_as_calibrated():
    """It left with d at 1.6 lambda (far, from behind): it may come back at 1.6 (limit 1.8), not at
    2.0; a target that left at 0.5 lambda is judged against 1.5."""
    assert TRACKING in lose_target_then_show(TargetIdentity(), (4.0, 1.5), 1.6, before=1.6)
    assert TRACKING not in lose_target_then_show(TargetIdentity(), (4.0, 1.5), 2.0, before=1.6)
    assert TRACKING not in lose_target_then_show(TargetIdentity(), (4.0, 1.5), 1.6, before=0.5)
    # m <= 2
    assert TRACKING not in lose_target_then_show(TargetIdentity(), (4.0, 1.5), 2.1, before=5.0)


def test_re_acquisition_takes_only_a_new_localised_track_where_the_target_can_be_for_a_while():
    # 7 m away after 1 s
    assert TRACKING not in lose_target_then_show(TargetIdentity(), (9.0, -3.0), 1.1)
    # beside the target
    assert TRACKING not in lose_target_then_show(TargetIdentity(), (4.0, 1.5), 1.1, born=0.2)
    # RGB only: no gate
    assert TRACKING not in lose_target_then_show(TargetIdentity(), None, 1.1)
    assert TRACKING not in lose_target_then_show(TargetIdentity(reacquire_time=5.0), (4.0, 1.5),
                                                 1.1, born=8.0, start=8.0)
    assert TRACKING in lose_target_then_show(TargetIdentity(), (4.0, 1.5), 1.1, born=8.0, start=8.0)
    far_later = lose_target_then_show(TargetIdentity(), (9.0, -3.0), 1.1, born=6.0, start=6.0)
    assert TRACKING in far_later                             # 5 s later 7 m is within reach


def test_while_re_acquisition_is_open_nobody_beyond_reach_is_confirmed_however_alike():
    """A twin 7 m from where the target left the view 1 s ago is not it; unlocalised it may be;
    once the window closed, evidence alone decides again."""
    assert TRACKING not in lose_target_then_show(TargetIdentity(), (9.0, -3.0), 0.5)
    assert TRACKING in lose_target_then_show(TargetIdentity(), (4.0, 1.5), 0.5)       # within reach
    assert TRACKING in lose_target_then_show(TargetIdentity(), None, 0.5)   # no position: evidence
    assert TRACKING in lose_target_then_show(TargetIdentity(reacquire_time=3.0), (9.0, -3.0), 0.5,
                                             born=5.0, start=5.0)


def test_a_hold_longer_than_max_hold_drops_the_target():
    identity = TargetIdentity(max_hold=1.0, agree_margin=0.2)
    t = 0.0
    for _ in range(6):
        identity.update([track(1, (100, 100, 180, 300), (3, 1), 0, t)], {1: 0.5}, 1.0, t)
        t += 0.1
    last_seen = t - 0.1
    states = []
    for _ in range(15):                                    # missed (occluded) for 1.5 s
        lost = Track(1, (100, 100, 180, 300), np.array([3.0, 1.0]), None, None, True, 0.0,
                     last_seen, 6)
        states.append(identity.update([lost], {}, 1.0, t).state)
        t += 0.1
    assert states[:10] == [HELD] * 10
    assert states[-1] != HELD and identity.target is None


# -- Re-ID scheduling ------------------------------------------------------------------------------

def test_reid_runs_where_it_is_needed_not_for_every_person_every_frame():
    """Nine people standing apart: once the target is tracked and the others are settled, the
    features per frame drop well below nine; the target gets one every frame."""
    looks_ = looks(11, 8)
    people = [Person("target", standing(3.0, 0.0), constant(TARGET_LOOK))]
    people += [Person(f"p{i}", standing(6.5, y), constant(looks_[i]))
               for i, y in enumerate((-3.6, -2.8, -2.0, -1.2, 1.2, 2.0, 2.8, 3.6))]
    r = run(people, 8.0)
    assert all(len(f.names) == 9 for f in r.frames)
    assert r.requests[0] == 9                                  # new tracks: everybody
    settled = r.requests[int(3.0 * FPS):]
    assert max(settled) < 9 and np.mean(settled) <= 1 + 8 / 5.0 + 0.5
    assert all(res.state == TRACKING and res.ratio is not None
               for res in r.results[int(3.0 * FPS):])
    target_ids = {res.track_id for res in r.results[int(3.0 * FPS):]}
    assert len(target_ids) == 1 and r.wrong() == 0


def test_a_new_track_gets_features_at_once():
    identity = TargetIdentity()
    tracks = [track(1, (100, 100, 180, 300), (3, 1), 0)]
    for k in range(12):
        identity.update(tracks, {1: 0.5} if 1 in identity.reid_requests(tracks) else {},
                        1.0, 0.1 * k)
    newcomer = [tracks[0], track(9, (400, 100, 480, 300), (6, -2), 1)]
    assert identity.reid_requests(newcomer) == {1, 9}


def test_bad_input_is_a_value_error():
    identity = TargetIdentity()
    tracks = [track(1, (100, 100, 180, 300), (3, 1), 0)]
    with pytest.raises(ValueError, match="threshold"):
        identity.update(tracks, {1: 0.5}, 0.0, 0.0)
    with pytest.raises(ValueError, match="not a track matched"):
        identity.update(tracks, {5: 0.5}, 1.0, 0.0)
    with pytest.raises(ValueError, match="distances"):
        identity.update(tracks, {1: math.nan}, 1.0, 0.0)
    with pytest.raises(ValueError, match="confirm_evidence"):
        IdentityParams(window=4, confirm_evidence=5)
    assert TargetIdentity(reid_period=1).params.reid_period == 1
