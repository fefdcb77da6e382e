"""followme.core.laser.fusion: the camera's target and the laser tracks, edge by edge; and end to
end on scans of the simulator's laser (a walker passing the robot, the shipped leg model)."""
import math

import pytest

from followme.core.camera_view import CameraView
from followme.core.laser.classifier import LegClassifier
from followme.core.laser.detector import LegDetector
from followme.core.laser.fusion import FusionParams, TargetFusion, in_camera_view
from followme.core.laser.scan import Scan
from followme.core.laser.tracker import LaserPeople, LaserTrack
from followme.package_data import share_path


def track(track_id, x, y, vx=0.0, vy=0.0, confirmed=True, t=0.0):
    return LaserTrack(track_id, (x, y), (vx, vy), 0, confirmed, 5, t - 1.0, t)


def alive(fusion, start, end, period=0.1):
    """perception processed frames (target_status) from ``start`` to ``end`` s."""
    for k in range(int(round((end - start) / period)) + 1):
        fusion.perception_alive(start + k * period)


def test_no_camera_confirmation_no_target():
    fusion = TargetFusion()
    assert fusion.update([track(1, 2.0, 0.0)], 1.0) is None


def test_a_confirmation_takes_the_nearest_confirmed_track_within_the_gate_and_the_laser_position():
    fusion = TargetFusion(gate=0.6)
    fusion.confirm((2.1, 0.1), 1.0)
    out = fusion.update([track(1, 2.0, 0.0), track(2, 2.3, 0.2, confirmed=False),
                         track(3, 4.0, 0.0)], 1.05)
    assert out.track_id == 1 and out.source == "fused" and out.position == (2.0, 0.0)
    assert out.stamp == 1.05 and out.camera_age == pytest.approx(0.05)


def test_camera_weight_mixes_the_positions():
    fusion = TargetFusion(camera_weight=0.5)
    fusion.confirm((2.2, 0.0), 1.0)
    assert fusion.update([track(1, 2.0, 0.0)], 1.0).position == pytest.approx((2.1, 0.0))


def test_the_track_is_taken_back_to_the_cameras_stamp_with_its_velocity():
    fusion = TargetFusion(gate=0.3)
    fusion.confirm((2.0, 0.0), 1.0)       # the track, moving 1 m/s, was there at 1.0 s; now at 2.5
    assert fusion.update([track(1, 2.5, 0.0, vx=1.0), track(2, 2.25, 0.0)], 1.5).track_id == 1


def test_the_camera_wins_when_no_track_is_near_its_target():
    fusion = TargetFusion(gate=0.6)
    fusion.confirm((2.0, 0.0), 1.0)
    assert fusion.update([track(1, 2.0, 0.0)], 1.0).track_id == 1
    fusion.confirm((2.0, 2.0), 1.1)                 # the camera's target is elsewhere now
    assert fusion.update([track(1, 2.0, 0.0)], 1.1) is None and "gate" in fusion.released


def test_out_of_view_the_laser_track_keeps_the_target_until_max_hold():
    fusion = TargetFusion(camera_timeout=0.5, max_hold=5.0)
    fusion.confirm((2.0, 0.0), 1.0)
    fusion.update([track(1, 2.0, 0.0)], 1.0)
    alive(fusion, 1.0, 6.2)                         # perception runs on, without the target in view
    out = fusion.update([track(1, 0.0, 2.0)], 3.0)  # walked past, out of the camera's view
    assert (out.source == "laser" and out.position == (0.0, 2.0)
            and out.camera_age == pytest.approx(2.0))
    assert fusion.update([track(1, -1.0, 2.0)], 5.9).source == "laser"
    assert fusion.update([track(1, -1.0, 2.0)], 6.1) is None and "5 s" in fusion.released
    assert fusion.update([track(1, -1.0, 2.0)], 6.2) is None          # stays released


def test_another_track_within_the_ambiguity_radius_ends_the_hold():
    fusion = TargetFusion(ambiguity_radius=0.6)
    fusion.confirm((2.0, 0.0), 1.0)
    fusion.update([track(1, 2.0, 0.0)], 1.0)
    alive(fusion, 1.0, 2.2)
    assert fusion.update([track(1, 0.0, 2.0), track(2, 0.0, 2.7),
                          track(3, 0.3, 2.3, confirmed=False)], 2.0).source == "laser"
    assert fusion.update([track(1, 0.0, 2.0), track(2, 0.0, 2.5)], 2.1) is None
    assert "ambiguous" in fusion.released
    # until re-confirmed
    assert fusion.update([track(1, 0.0, 2.0), track(2, 0.0, 4.0)], 2.2) is None


def test_while_the_camera_sees_it_a_close_track_is_no_ambiguity():
    fusion = TargetFusion(ambiguity_radius=0.6)
    fusion.confirm((2.0, 0.0), 1.0)
    assert fusion.update([track(1, 2.0, 0.0), track(2, 2.3, 0.0)], 1.0).source == "fused"


def test_a_dead_track_ends_the_association_and_a_new_confirmation_starts_another():
    fusion = TargetFusion()
    fusion.confirm((2.0, 0.0), 1.0)
    fusion.update([track(1, 2.0, 0.0)], 1.0)
    assert fusion.update([track(2, 3.0, 0.0)], 2.0) is None and "ended" in fusion.released
    fusion.confirm((3.0, 0.1), 2.5)
    assert fusion.update([track(2, 3.0, 0.0)], 2.5).track_id == 2


def test_standing_in_view_without_a_confirmation_ends_the_hold():
    fusion = TargetFusion(view_timeout=1.0, camera_timeout=0.5)
    fusion.confirm((2.0, 0.0), 1.0)
    fusion.update([track(1, 2.0, 0.0)], 1.0)
    alive(fusion, 1.0, 2.7)
    view = in_camera_view((0.0, 0.0, 0.0), CameraView(math.radians(60.0), 8.0))
    assert fusion.update([track(1, 2.0, 0.0)], 1.6, view).source == "laser"      # in view since 1.6
    assert fusion.update([track(1, 2.0, 0.0)], 2.5, view).source == "laser"
    assert fusion.update([track(1, 2.0, 0.0)], 2.7, view) is None and "view" in fusion.released


def test_perception_silent_ends_the_hold_until_the_camera_confirms_again():
    """perception killed, or its camera out: no target_status;
    the laser does not hold the target on its own."""
    fusion = TargetFusion(camera_timeout=0.5, perception_timeout=0.5)
    fusion.confirm((2.0, 0.0), 1.0)
    assert fusion.update([track(1, 2.0, 0.0)], 1.0).source == "fused"
    alive(fusion, 1.0, 3.0)                          # the target out of view, perception alive
    assert fusion.update([track(1, 0.0, 2.0)], 3.0).source == "laser"
    assert fusion.update([track(1, 0.0, 2.0)], 3.5).source == "laser"    # 0.5 s of silence
    assert fusion.update([track(1, 0.0, 2.0)], 3.6) is None and "silent" in fusion.released
    alive(fusion, 3.7, 4.0)                          # back, but it has not seen the target since
    assert fusion.update([track(1, 0.0, 2.0)], 4.0) is None
    fusion.confirm((0.1, 2.0), 4.1)
    assert fusion.update([track(1, 0.0, 2.0)], 4.1).source == "fused"


def test_a_silent_perception_stops_the_fused_target_too():
    fusion = TargetFusion(camera_timeout=2.0, perception_timeout=0.5)
    fusion.confirm((2.0, 0.0), 1.0)
    assert fusion.update([track(1, 2.0, 0.0)], 1.4).source == "fused"
    assert fusion.update([track(1, 2.0, 0.0)], 1.6) is None and "silent" in fusion.released


def test_perception_in_error_ends_the_association_until_it_is_well_and_confirms_again():
    fusion = TargetFusion()
    fusion.confirm((2.0, 0.0), 1.0)
    fusion.perception_error("perception: target: tf to map failing")
    assert (fusion.update([track(1, 2.0, 0.0)], 1.1) is None
            and "tf to map failing" in fusion.released)
    fusion.confirm((2.0, 0.0), 1.2)
    assert fusion.update([track(1, 2.0, 0.0)], 1.2) is None             # still in error
    fusion.perception_error(None)
    # released: needs a confirmation
    assert fusion.update([track(1, 2.0, 0.0)], 1.3) is None
    fusion.confirm((2.0, 0.0), 1.4)
    assert fusion.update([track(1, 2.0, 0.0)], 1.4).source == "fused"


def test_in_camera_view():
    camera = CameraView(math.radians(60.0), 5.0)
    view = in_camera_view((1.0, 1.0, math.pi / 2), camera)
    assert view(1.0, 3.0) and view(1.5, 3.0) and not view(3.0, 1.5) and not view(1.0, -1.0)
    assert not view(1.0, 7.0)
    narrow = in_camera_view((1.0, 1.0, math.pi / 2), CameraView(math.radians(20.0), 5.0))
    assert narrow(1.0, 3.0) and not narrow(1.5, 3.0)          # 14 deg off the heading
    with pytest.raises(ValueError, match="camera"):
        in_camera_view((0.0, 0.0, 0.0), math.radians(60.0))
    with pytest.raises(ValueError, match="robot"):
        in_camera_view((0.0, math.nan, 0.0), camera)


def test_an_older_confirmation_is_ignored_and_bad_values_are_refused():
    fusion = TargetFusion()
    fusion.confirm((2.0, 0.0), 2.0)
    fusion.confirm((5.0, 0.0), 1.0)
    assert fusion.update([track(1, 2.0, 0.0)], 2.0).track_id == 1
    with pytest.raises(ValueError, match="position"):
        fusion.confirm((math.nan, 0.0), 3.0)
    with pytest.raises(ValueError, match="gate"):
        FusionParams(gate=0.0)
    with pytest.raises(ValueError, match="perception_timeout"):
        FusionParams(perception_timeout=-1.0)
    with pytest.raises(ValueError, match="camera_weight"):
        TargetFusion(camera_weight=1.5)


def test_end_to_end_a_target_walking_past_the_robot_is_kept_by_the_laser():
    """Scans of the simulator's scanner: the target walks from 2.5 m in front past the robot's left
    to its left rear (122 deg, inside the 270 deg scanner's view); the camera (60 deg) confirms it
    only while in front. The fused target follows it all the way, within 0.15 m of the truth."""
    from followme.sim.laser import LaserRenderer
    from followme.sim.laser_spec import LaserSpec
    from followme.sim.people import PersonState, body
    from followme.sim.scenario import Clothing, Material, PersonSpec

    spec = PersonSpec("t", True, 1.75, None, 0.0, (), ((0.0, 0.0),), (0.0,),
                      Clothing(Material((200, 30, 30)), Material((30, 30, 120))))
    renderer = LaserRenderer(LaserSpec(x=0.0), [])
    people = LaserPeople(LegDetector(LegClassifier.load(
        share_path("data", "laser", "leg_detector.onnx"))))
    fusion = TargetFusion()
    view = in_camera_view((0.0, 0.0, 0.0), CameraView(math.radians(60.0), 8.0))
    errors, sources = [], set()
    speed, rate = 0.5, 15.0
    for k in range(int(9.0 * rate)):
        t = k / rate
        # (2.5, 0.8) -> (-0.5, 0.8): past the robot's left side, 0.8 m away, then stands at 122 deg
        x, y = max(-0.5, 2.5 - speed * t), 0.8
        parts = body(spec, PersonState(x, y, math.pi, x > -0.5, speed * t, None), 1)[0]
        scan = renderer.ranges((0.0, 0.0, 0.0), parts)
        s = renderer.spec
        tracks = people.update(Scan(scan, s.angle_min, s.angle_increment, s.min_range, s.max_range,
                                    stamp=t))
        # perception at 7.5 Hz, confirming while it sees the target
        if k % 2 == 0:
            fusion.perception_alive(t)
            if view(x, y):
                fusion.confirm((x, y), t)
        out = fusion.update(tracks, t, view)
        if t > 1.0:
            assert out is not None, f"lost at t = {t:.2f} s ({fusion.released})"
            sources.add(out.source)
            errors.append(math.hypot(out.position[0] - x, out.position[1] - y))
    assert sources == {"fused", "laser"}
    assert sum(errors) / len(errors) < 0.15
