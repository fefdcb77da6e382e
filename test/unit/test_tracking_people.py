"""followme.core.tracking.tracker: PeopleTracker (real norfair) on synthetic detections."""
import numpy as np
import pytest

from followme.core.tracking.boxes import coverage_matrix, iou, iou_matrix
from followme.core.tracking.tracker import PeopleTracker, PersonDetection, TrackerParams

F, CX, CY = 500.0, 320.0, 240.0


def seen(x, y, height=1.7, localised=True, pan=0.0):
    """A person at map (x, y) seen by a camera at the origin facing +x, turned by ``pan`` px."""
    u = CX - F * y / x + pan
    half = F * 0.25 / x
    box = (u - half, CY - F * (height - 1.2) / x, u + half, CY + F * 1.2 / x)
    return PersonDetection(box, (x, y) if localised else None)


def ids(tracks, confirmed_only=True):
    return [t.track_id for t in tracks if t.confirmed or not confirmed_only]


def test_box_overlaps():
    assert iou((0, 0, 10, 10), (0, 0, 10, 10)) == pytest.approx(1.0)
    assert iou((0, 0, 10, 10), (5, 0, 15, 10)) == pytest.approx(50 / 150)
    assert iou((0, 0, 10, 10), (20, 0, 30, 10)) == 0.0
    small, big = np.array([[4, 4, 6, 6]], float), np.array([[0, 0, 10, 10]], float)
    assert coverage_matrix(small, big)[0, 0] == pytest.approx(1.0)
    assert coverage_matrix(big, small)[0, 0] == pytest.approx(0.04)
    assert iou_matrix(small, big).shape == (1, 1)


def test_births_are_confirmed_after_min_hits_and_ids_stay():
    tracker = PeopleTracker(min_hits=3)
    history = []
    for k in range(10):
        t = 0.1 * k
        tracks = tracker.update([seen(3.0, -1.0 + 0.5 * t), seen(4.0, 1.0 - 0.5 * t)], t)
        history.append([(tr.track_id, tr.confirmed, tr.detection) for tr in tracks])
    assert [c for _, c, _ in history[0]] == [False, False]
    assert [c for _, c, _ in history[1]] == [False, False]
    assert [c for _, c, _ in history[2]] == [True, True]
    first_ids = {tid for tid, _, _ in history[0]}
    assert all({tid for tid, _, _ in frame} == first_ids for frame in history)
    # each track keeps its own detection index (the first detection stays the first track)
    assert all(frame[0][2] == 0 and frame[1][2] == 1 for frame in history)


def test_a_single_false_detection_never_becomes_a_track():
    tracker = PeopleTracker(min_hits=3)
    tracker.update([seen(3.0, 0.0), seen(6.0, 2.0)], 0.0)
    for k in range(1, 8):
        tracks = tracker.update([seen(3.0, 0.0)], 0.1 * k)
    assert len(tracks) == 1 and tracks[0].confirmed


def test_tracks_survive_short_misses_and_die_after_max_age():
    tracker = PeopleTracker(max_age=1.0)
    for k in range(10):
        tracks = tracker.update([seen(3.0, 0.0)], 0.1 * k)
    (tid,) = ids(tracks)
    for k in range(10, 18):                               # 0.8 s without a detection
        tracks = tracker.update([], 0.1 * k)
        assert ids(tracks) == [tid] and not tracks[0].matched
    tracks = tracker.update([seen(3.0, 0.0)], 1.8)
    assert ids(tracks) == [tid] and tracks[0].matched
    for k in range(19, 30):
        tracks = tracker.update([], 0.1 * k)
    assert tracks == []                                  # 1.1 s after the last match: gone
    tracks = tracker.update([seen(3.0, 0.0)], 3.0)
    assert tracks[0].track_id != tid                     # a re-entering person is a new track


def test_map_position_keeps_ids_when_the_camera_turns():
    """The robot turns: every box jumps 250 px between frames, the map positions do not move."""
    tracker = PeopleTracker()
    for k in range(6):
        tracks = tracker.update([seen(3.0, 0.3), seen(3.2, -0.4)], 0.1 * k)
    before = {t.detection: t.track_id for t in tracks}
    tracks = tracker.update([seen(3.0, 0.3, pan=250), seen(3.2, -0.4, pan=250)], 0.6)
    assert {t.detection: t.track_id for t in tracks if t.matched} == before


def test_without_depth_the_image_box_associates():
    tracker = PeopleTracker()
    for k in range(8):
        tracks = tracker.update([seen(3.0, -1.0 + 0.4 * k * 0.1, localised=False),
                                 seen(5.0, 1.5, localised=False)], 0.1 * k)
    assert len(ids(tracks)) == 2 and all(t.position is None for t in tracks)
    before = {t.detection: t.track_id for t in tracks}
    # a detection far from every predicted box (no overlap) starts a new track
    tracks = tracker.update([seen(3.0, -0.68, localised=False), seen(5.0, 1.5, localised=False),
                             seen(2.0, -2.5, localised=False)], 0.8)
    after = {t.detection: t.track_id for t in tracks if t.matched}
    assert after[0] == before[0] and after[1] == before[1] and after[2] not in before.values()


def test_the_position_gate_refuses_a_jump():
    tracker = PeopleTracker(position_gate=0.8)
    for k in range(6):
        tracks = tracker.update([seen(3.0, 0.0)], 0.1 * k)
    (tid,) = ids(tracks)
    tracks = tracker.update([seen(4.5, 0.0)], 0.6)       # 1.5 m in 0.1 s: another person
    assert [t.track_id for t in tracks if t.matched] != [tid]


def test_a_person_leaving_the_depth_range_keeps_its_track():
    tracker = PeopleTracker()
    tid = None
    for k in range(30):
        x = 6.0 + 0.1 * k                                 # walks away, no depth beyond 8 m
        tracks = tracker.update([seen(x, 0.0, localised=x < 8.0)], 0.1 * k)
        confirmed = ids(tracks)
        if confirmed:
            tid = confirmed[0] if tid is None else tid
            assert confirmed == [tid]
    assert tracks[0].position is None   # no position measured for > position_max_age


def test_velocity_uses_real_time_between_frames():
    tracker = PeopleTracker()
    stamps = np.cumsum([0.0, 0.05, 0.2, 0.1, 0.15, 0.05, 0.25, 0.1, 0.1, 0.2, 0.1, 0.15])
    for t in stamps:
        tracks = tracker.update([seen(3.0 + 0.8 * t, 0.0)], float(t))   # 0.8 m/s away
    assert tracks[0].velocity[0] == pytest.approx(0.8, abs=0.15)
    assert tracks[0].position[0] == pytest.approx(3.0 + 0.8 * stamps[-1], abs=0.1)


def test_bad_input_is_a_value_error():
    tracker = PeopleTracker()
    tracker.update([seen(3.0, 0.0)], 1.0)
    with pytest.raises(ValueError, match="time order"):
        tracker.update([], 0.5)
    with pytest.raises(ValueError, match="box"):
        tracker.update([PersonDetection((10, 10, 5, 20))], 2.0)
    with pytest.raises(ValueError, match="position"):
        tracker.update([PersonDetection((0, 0, 5, 20), (1.0, float("nan")))], 2.0)
    with pytest.raises(ValueError, match="PersonDetection"):
        tracker.update([(0, 0, 5, 20)], 2.0)
    with pytest.raises(ValueError, match="min_hits"):
        TrackerParams(min_hits=0)
    with pytest.raises(ValueError, match="min_iou"):
        PeopleTracker(min_iou=1.0)
    tracker.reset()
    assert tracker.update([seen(3.0, 0.0)], 0.0)[0].track_id >= 1
