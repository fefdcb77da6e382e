"""TargetState(identity="track"): the tracker and track-level identity inside the
per-target state (real norfair tracker, real TargetModel, real filter): calibration in a
crowd, Re-ID only where asked, confirmation, drift above lambda, a hold when someone comes
close, the paper mode untouched."""
import numpy as np

from followme.core.perception.pipeline import FrameResult, PersonObservation
from followme.core.perception.segmentation.base import PersonInstance
from followme.core.target.model import TargetModel
from followme.core.target.state import TargetState
from followme.core.tracking.identity import CONFIRMING, HELD, TRACKING

D = 16
RNG = np.random.default_rng(0)
TARGET_MU = RNG.normal(size=D)
OTHER_MU = TARGET_MU + 6.0


class Person:
    """A scripted person: map floor position (x, y) seen by a camera at the origin facing +x."""

    def __init__(self, x, y, mu, localised=True):
        self.x, self.y, self.mu, self.localised = x, y, mu, localised

    def observe(self, rng, feature=True):
        u, half = 320 - 500 * self.y / self.x, 125 / self.x
        instance = PersonInstance(np.zeros((1, 1), bool),
                                  (u - half, 240 - 250 / self.x, u + half, 240 + 600 / self.x),
                                  1.0)
        centroid = np.array([-self.y, 0.0, self.x]) if self.localised else None
        return PersonObservation(instance,
                                 self.mu + rng.normal(scale=0.3, size=D) if feature else None,
                                 None, centroid)


def run_frame(state, people, stamp, rng):
    """A frame as perception_node runs it: plan (before Re-ID), features only where asked, step."""
    persons = [p.observe(rng, feature=False) for p in people]
    positions = [None if not p.localised else (p.x, p.y, 1.0) for p in people]
    wanted = state.plan(persons, positions, stamp)
    for i in wanted:
        persons[i].feature = people[i].mu + rng.normal(scale=0.3, size=D)
    update = state.step(FrameResult(stamp, persons, None, None, {}), positions, stamp)
    return wanted, update


def calibrated_state():
    state = TargetState("synthetic", D, identity="track")
    rng = np.random.default_rng(1)
    state.set_model(TargetModel.calibrate(TARGET_MU + rng.normal(scale=0.3, size=(40, D)),
                                          extractor="synthetic"))
    return state


def test_calibration_follows_the_person_in_front_whatever_the_bystanders():
    state = TargetState("synthetic", D, identity="track")
    rng = np.random.default_rng(2)
    people = [Person(2.0, 0.1, TARGET_MU),
              Person(9.5, 2.5, OTHER_MU, localised=False),   # beyond depth
              Person(6.0, -3.0, OTHER_MU + 3.0)]
    assert state.start_calibration(20)
    requested = []
    for k in range(25):
        wanted, update = run_frame(state, people, 0.1 * k, rng)
        requested.append(wanted)
        assert update.calibrating and update.result.target_index is None
    assert all(w == [0] for w in requested)                 # Re-ID for the calibration person only
    outcome = state.finish_calibration()
    assert outcome.success and outcome.used == 20 and outcome.skipped == 0
    assert outcome.model.distance(TARGET_MU)[0] < outcome.model.threshold


def test_the_calibration_person_is_the_target_from_the_first_frame_after_it():
    """No confirmation after a calibration: its track is the target at once, even at d above lambda
    (turned away); a bystander who looks like the target is not adopted in its place."""
    state = TargetState("synthetic", D, identity="track")
    rng = np.random.default_rng(6)
    target, lookalike = Person(2.0, 0.1, TARGET_MU), Person(4.0, -1.5, TARGET_MU + 0.05)
    state.start_calibration(15)
    for k in range(15):
        run_frame(state, [target, lookalike], 0.1 * k, rng)
    assert state.finish_calibration().success
    target.mu = TARGET_MU + 1.5                              # the target turns away: d above lambda
    _, update = run_frame(state, [target, lookalike], 1.5, rng)
    assert update.identity.state == TRACKING and update.track_ids[0] == update.identity.track_id
    assert update.result.persons[0].distance > update.threshold


def test_a_calibration_whose_person_is_gone_leaves_the_target_to_be_confirmed():
    state = TargetState("synthetic", D, identity="track", tracker_params={"max_age": 0.3})
    rng = np.random.default_rng(7)
    target = Person(2.0, 0.1, TARGET_MU)
    state.start_calibration(0)
    for k in range(15):
        run_frame(state, [target], 0.1 * k, rng)
    for k in range(15, 25):                                  # it leaves the view: its track ends
        run_frame(state, [], 0.1 * k, rng)
    assert state.finish_calibration().success
    states = [run_frame(state, [Person(2.2, 0.0, TARGET_MU)], 0.1 * k, rng)[1].identity.state
              for k in range(25, 35)]
    assert states[0] != TRACKING and TRACKING in states       # a new track: confirmed first


def test_a_second_person_close_to_the_calibration_person_is_skipped():
    state = TargetState("synthetic", D, identity="track")
    rng = np.random.default_rng(3)
    target, visitor = Person(2.5, 0.0, TARGET_MU), Person(6.0, -3.0, OTHER_MU)
    state.start_calibration(0)
    for k in range(30):
        visitor.x, visitor.y = (2.6, -0.5) if 10 <= k < 20 else (6.0, -3.0)
        run_frame(state, [target, visitor], 0.1 * k, rng)
    progress = state.calibration_progress()
    assert progress.skipped_many == 10 and progress.used == 20
    assert state.finish_calibration().success


def test_the_target_is_confirmed_then_tracked_through_drift_and_held_when_someone_is_close():
    state = calibrated_state()
    rng = np.random.default_rng(4)
    target, other = Person(3.0, 0.5, TARGET_MU), Person(4.0, -1.5, OTHER_MU)
    states, measured, calls, held_at = [], [], [], []
    for k in range(60):
        t = 0.1 * k
        if k >= 20:
            target.mu = TARGET_MU + 2.0   # viewpoint / range drift: d far above lambda
        if 40 <= k < 46:
            other.x, other.y = 3.2, 0.2   # walks up to 0.36 m of the target
        elif k >= 46:
            other.x, other.y = 4.0, -1.5
        wanted, update = run_frame(state, [target, other], t, rng)
        states.append(update.identity.state)
        measured.append(update.measured)
        calls.append(len(wanted))
        if update.identity.state == HELD:
            assert update.identity.ambiguous               # someone close: frozen, not extrapolated
            held_at.append(update.position)
        if update.identity.state == TRACKING:
            assert update.result.target_index == (None if update.identity.outlier else 0)
            assert update.track_ids[0] == update.identity.track_id
            assert update.result.persons[0].distance is not None
    first = states.index(TRACKING)
    assert 3 <= first <= 8 and CONFIRMING in states[:first] and not any(measured[:first])
    assert all(s == TRACKING for s in states[first:40]) and all(measured[first:20])   # drift: kept
    # the step at k = 20 makes the next frames outliers against the track's median (not measured,
    # the position predicted) until the median has caught up: then measured again
    assert 1 <= sum(not m for m in measured[20:30]) <= 7 and all(measured[30:40])
    assert all(s == HELD for s in states[40:46]) and not any(measured[40:46])          # close: held
    assert states[-1] == HELD or states[-1] == TRACKING
    # not extrapolated
    assert held_at and all(p is not None and np.allclose(p, held_at[0]) for p in held_at)
    assert min(calls[30:40]) == 1   # settled: the other person not every frame


def test_step_without_plan_still_tracks():
    state = calibrated_state()
    rng = np.random.default_rng(5)
    people = [Person(3.0, 0.5, TARGET_MU)]
    for k in range(10):
        persons = [p.observe(rng) for p in people]
        update = state.step(FrameResult(0.1 * k, persons, None, None, {}),
                            [(3.0, 0.5, 1.0)], 0.1 * k)
    assert update.identity.state == TRACKING and update.measured


def test_the_paper_mode_gives_no_identity_and_asks_for_everybody():
    state = TargetState("synthetic", D)
    persons = [Person(3.0, 0.5, TARGET_MU).observe(RNG), Person(4.0, -1.5, OTHER_MU).observe(RNG)]
    assert state.plan(persons, [None, None], 0.0) == [0, 1]
    assert state.tracked is None



def test_a_frame_with_nobody_is_a_miss_of_the_target_not_a_stale_tracking_state():
    state = calibrated_state()
    rng = np.random.default_rng(4)
    target = Person(3.0, 0.5, TARGET_MU)
    for k in range(20):
        _, update = run_frame(state, [target], 0.1 * k, rng)
    assert update.identity.state == TRACKING
    _, update = run_frame(state, [], 2.0, rng)             # nobody in view (left, camera covered)
    assert update.identity.state == HELD and not update.measured
    assert not update.identity.ambiguous                   # merely missed: the filter extrapolates
    states = [run_frame(state, [], 2.1 + 0.1 * k, rng)[1].identity.state for k in range(30)]
    assert TRACKING not in states and states[-1] != HELD   # the track ended: the target is dropped


def test_with_adapt_the_adapter_learns_only_from_the_confirmed_target_track():
    state = TargetState("synthetic", D, identity="track", adapt=True,
                        adapt_params={"min_change": 0.0})
    rng = np.random.default_rng(1)
    calibration = TARGET_MU + rng.normal(scale=0.3, size=(40, D))
    state.set_model(TargetModel.calibrate(calibration, extractor="synthetic"),
                    calibration_features=calibration)
    target, other = Person(2.5, 0.0, TARGET_MU), Person(4.0, -2.0, OTHER_MU)
    rng = np.random.default_rng(7)
    states, updates = [], []
    for k in range(20):
        wanted, update = run_frame(state, [target, other], 0.1 * k, rng)
        assert sorted(wanted) == [0, 1]                       # the adapter sees everybody
        states.append(update.identity.state)
        updates.append(state.adapter.updates)
    first_tracking = states.index(TRACKING)
    assert first_tracking > 0 and set(states[:first_tracking]) == {CONFIRMING}
    # clear frames, but not yet the target: nothing learnt
    assert updates[first_tracking - 1] == 0
    assert updates[-1] > 0 and len(state.adapter.discriminator.negatives) > 0
    assert update.result.target_index == 0


def test_an_outlier_frame_of_the_tracked_target_is_kept_but_neither_seen_nor_measured():
    state = calibrated_state()
    target = Person(2.5, 0.0, TARGET_MU)
    rng = np.random.default_rng(8)
    for k in range(15):
        _, update = run_frame(state, [target], 0.1 * k, rng)
    assert update.identity.state == TRACKING and update.measured
    target.mu = OTHER_MU   # one frame unlike the target (a partial view)
    _, update = run_frame(state, [target], 1.5, rng)
    assert update.identity.state == TRACKING and update.identity.outlier
    assert update.result.target_index is None and not update.measured          # kept, but not seen
    assert update.identity.detection == 0
    target.mu = TARGET_MU
    _, update = run_frame(state, [target], 1.6, rng)
    assert update.measured and not update.identity.outlier
