"""status_node's text, track history / prediction and field of view (followme.ros.status.text), and
perception's person markers (followme.ros.perception.markers): what the rviz displays show."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from followme.ros.perception import markers as perception_markers
from followme.ros.status import text as status_text

pytestmark = pytest.mark.ros   # imports ROS packages

NAN = float("nan")


def target_status(**kw):
    base = dict(calibrated=True, seen=True, tracking=True, distance=0.41, threshold=0.8, persons=2,
                state="paper", track_id=-1, evidence=NAN, confidence=NAN)
    base.update(kw)
    return SimpleNamespace(**base)


def test_identity_line_paper_and_track():
    line = status_text.identity_line(target_status())
    assert "SEEN d=0.41 lambda=0.80" in line and "margin +49%" in line and "persons 2" in line
    line = status_text.identity_line(target_status(state="held", track_id=3, confidence=0.625,
                                                   tracking=False))
    assert "held T3 conf 0.62" in line and "(filter expired)" in line
    assert "NOT CALIBRATED" in status_text.identity_line(target_status(calibrated=False))
    assert "no target_status yet" in status_text.identity_line(None)
    assert "d=?" in status_text.identity_line(target_status(seen=False, distance=NAN))


def test_compose_names_what_is_missing():
    text = status_text.compose("Follow", target_status(), ("wait", 3.2), "calibration: running 40%",
                               ["no camera: no camera_info on /camera/color/camera_info"])
    lines = text.splitlines()
    assert lines[0] == "FSM: Follow"
    assert "calibration: running 40%" in lines and "gesture: wait (3 s ago)" in lines
    assert "MISSING / PROBLEMS:" in lines and lines[-1].strip().startswith("no camera")
    text = status_text.compose(None, None, None, "", [])
    assert "no follower state" in text and "gesture: none yet" in text and "inputs: all OK" in text


def test_calibration_watch_follows_perception_lines():
    watch = status_text.CalibrationWatch()
    assert not watch.on_log("perception_node: something else")
    assert watch.on_log("perception_node: calibrating (60 frames): "
                        "the person must be alone in view")
    assert watch.running and "0%" in watch.text
    assert watch.on_log("perception_node: calibration  40%: 24 used, 0 skipped")
    assert watch.text == "calibration: running 40%"
    assert watch.on_log("perception_node: calibrated on 60 frames; lambda 0.812; "
                        "saved to /tmp/x.npz")
    assert not watch.running and watch.text == "calibration: done, lambda 0.812"
    assert watch.on_log("perception_node: calibration failed: nobody in view")
    assert "failed" in watch.text


def test_problems_from_diagnostics_keeps_warnings_of_the_namespace():
    statuses = {"followme/perception: input": (2, "no camera_info on /camera/color/camera_info"),
                "followme/follower: followme: follower": (1, "move_base not connected"),
                "followme/gestures: gestures": (0, "ok"), "other/node: x": (2, "not ours")}
    assert status_text.problems_from_diagnostics(statuses, "followme/") == [
        "follower: followme: follower: move_base not connected (WARN)",
        "perception: input: no camera_info on /camera/color/camera_info (ERROR)"]


def test_track_history_prediction_and_clock_jump():
    history = status_text.TrackHistory(keep_s=5.0)
    assert history.prediction(2.0) == []
    for k in range(31):                          # 0.5 m/s along x, 0.1 s apart
        history.add(10.0 + 0.1 * k, 1.0 + 0.05 * k, 2.0)
    assert len(history.positions()) == 31
    (x0, y0), (x1, y1) = history.prediction(2.0)
    assert (x0, y0) == pytest.approx((2.5, 2.0)) and (x1, y1) == pytest.approx((3.5, 2.0))
    history.add(100.0, 0.0, 0.0)                 # old points expire
    assert history.positions() == [(0.0, 0.0)]
    history.add(1.0, 5.0, 5.0)                   # the clock went back: start over
    assert history.positions() == [(5.0, 5.0)]


def test_fov_on_floor_of_a_forward_camera():
    # optical frame (z forward, x right, y down) of a camera 1 m up looking along the base's +x
    pose = np.eye(4)
    pose[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
    pose[:3, 3] = [0.1, 0.0, 1.0]
    wedge = status_text.fov_on_floor(pose, fx=160.0, cx=160.0, width=320, range_m=4.0)
    assert wedge[0] == wedge[-1] == pytest.approx((0.1, 0.0, 0.02))
    left, right = np.array(wedge[1][:2]) - [0.1, 0], np.array(wedge[-2][:2]) - [0.1, 0]
    # u = 0: the left edge
    assert math.degrees(math.atan2(left[1], left[0])) == pytest.approx(45.0)
    assert math.degrees(math.atan2(right[1], right[0])) == pytest.approx(-45.0)
    assert np.hypot(*left) == pytest.approx(4.0)
    with pytest.raises(ValueError):
        status_text.fov_on_floor(pose, fx=0.0, cx=160.0, width=320, range_m=4.0)


def person(distance):
    return SimpleNamespace(distance=distance)


def test_person_markers_body_per_person_roles_and_labels():
    pytest.importorskip("rospy")
    result = SimpleNamespace(persons=[person(0.3), person(1.9), person(None), person(0.5)],
                             target_index=0)
    positions = [(1.0, 2.0, 0.9), (3.0, 1.0, 0.9), (4.0, 0.0, 0.9), None]   # the last not localised
    markers = perception_markers.person_markers(result, positions, "map", None, threshold=0.8,
                                                track_ids=[7, 8, None, 9]).markers
    bodies = [m for m in markers if m.ns == "persons"]
    labels = [m for m in markers if m.ns == perception_markers.LABEL_NS]
    assert markers[0].action == markers[0].DELETEALL
    assert ([m.type for m in bodies] == [bodies[0].CYLINDER] * 3
            and all(m.header.frame_id == "map" for m in bodies))
    assert ([(m.pose.position.x, m.pose.position.y) for m in bodies]
            == [(1.0, 2.0), (3.0, 1.0), (4.0, 0.0)])
    colours = [(round(m.color.r, 2), round(m.color.g, 2), round(m.color.b, 2)) for m in bodies]
    assert colours == [perception_markers.TARGET, perception_markers.OTHER,
                       perception_markers.UNCONFIRMED]
    assert [m.text for m in labels] == ["TARGET T7\nd=0.30 lambda=0.80", "T8\nd=1.90 lambda=0.80",
                                        "T?\nd=? lambda=0.80"]
    assert all(m.pose.position.z > perception_markers.PERSON_HEIGHT for m in labels)
    untracked = perception_markers.person_markers(
        SimpleNamespace(persons=[person(None)], target_index=None),
        [(0, 0, 0)], "map", None).markers
    assert untracked[-1].text == "#0\nd=? not calibrated"
