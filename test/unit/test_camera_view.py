"""CameraView (followme.core.camera_view): the fov from intrinsics, what it sees, bad values; and
the nodes' CameraViewSource (followme.ros.camera_view: ~camera_fov, camera_info, the fallback)."""

import math
from types import SimpleNamespace

import pytest

from followme.core.camera_view import DEFAULT_RANGE, FALLBACK_FOV, FOV_MARGIN, CameraView


def test_fov_from_intrinsics_is_the_lens_less_the_margin():
    # the simulator's camera (a D4xx colour stream at 640 x 480): a 55 deg lens
    lens = 2 * math.atan(320 / 615)
    assert math.degrees(lens) == pytest.approx(55.0, abs=0.1)
    view = CameraView.from_camera_info(615.0, 640, 5.0)
    assert view.fov == pytest.approx(lens - FOV_MARGIN) and view.range == 5.0
    assert view.fov == pytest.approx(FALLBACK_FOV)  # the fallback is that camera's view
    assert view.fov == pytest.approx(0.90, abs=0.005)  # the search's former PEEK_VIEW
    # fx = width / 2 is a 90 deg lens; the same camera at twice the resolution sees the same
    assert CameraView.from_camera_info(320.0, 640, margin=0.0).fov == pytest.approx(math.pi / 2)
    assert CameraView.from_camera_info(1230.0, 1280).fov == pytest.approx(view.fov)
    # a longer lens sees less
    assert CameraView.from_camera_info(900.0, 640).fov < view.fov
    assert CameraView.from_camera_info(615.0, 640).range == DEFAULT_RANGE


def test_sees_within_half_the_fov_and_the_range():
    view = CameraView(math.radians(60.0), 5.0)
    robot = (1.0, 1.0, math.pi / 2)  # facing +y
    assert view.sees(robot, (1.0, 3.0))  # straight ahead, 2 m
    assert view.sees(robot, (1.0, 5.9))  # 4.9 m
    assert not view.sees(robot, (1.0, 6.1))  # beyond the range
    assert not view.sees(robot, (1.0, -1.0))  # behind
    for degrees, inside in ((29.0, True), (31.0, False), (-29.0, True), (-31.0, False)):
        bearing = math.pi / 2 + math.radians(degrees)
        point = (1.0 + 3.0 * math.cos(bearing), 1.0 + 3.0 * math.sin(bearing))
        assert view.sees(robot, point) is inside, degrees
    # the bearing wraps: facing -x (yaw pi), a point just across the +-pi seam is in view
    assert view.sees((0.0, 0.0, math.pi), (-3.0, 0.3)) and view.sees(
        (0.0, 0.0, -math.pi), (-3.0, -0.3)
    )
    assert view.sees((0.0, 0.0, 3 * math.pi), (-3.0, 0.0))
    assert view.bearing_in_view(math.radians(29.0)) and not view.bearing_in_view(
        math.radians(-31.0)
    )
    assert view.bearing_in_view(2 * math.pi)  # a full turn is straight ahead


def test_a_narrower_view_sees_less():
    wide, narrow = CameraView(math.radians(60.0), 6.0), CameraView(FALLBACK_FOV, 4.0)
    robot = (0.0, 0.0, 0.0)
    at_28_deg = (3.0 * math.cos(math.radians(28.0)), 3.0 * math.sin(math.radians(28.0)))
    assert wide.sees(robot, at_28_deg) and not narrow.sees(robot, at_28_deg)
    assert wide.sees(robot, (5.0, 0.0)) and not narrow.sees(robot, (5.0, 0.0))


@pytest.mark.parametrize(
    "fov, range_m, name",
    [
        (0.0, 4.0, "fov"),
        (-0.5, 4.0, "fov"),
        (math.pi, 4.0, "fov"),
        (4.0, 4.0, "fov"),
        (float("nan"), 4.0, "fov"),
        ("1", 4.0, "fov"),
        (True, 4.0, "fov"),
        (1.0, 0.0, "range"),
        (1.0, -1.0, "range"),
        (1.0, float("inf"), "range"),
        (1.0, None, "range"),
    ],
)
def test_bad_views_are_rejected(fov, range_m, name):
    with pytest.raises(ValueError, match=name):
        CameraView(fov, range_m)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(fx=0.0, width=640), "fx"),
        (dict(fx=float("nan"), width=640), "fx"),
        (dict(fx=-615.0, width=640), "fx"),
        (dict(fx=615.0, width=0), "width"),
        (dict(fx=615.0, width=640.5), "width"),
        (dict(fx=615.0, width=640, margin=-0.1), "margin"),
        (dict(fx=615.0, width=640, margin=1.0), "margin"),
        (dict(fx=615.0, width=640, range=0.0), "range"),
    ],
)
def test_bad_intrinsics_are_rejected(kwargs, name):
    with pytest.raises(ValueError, match=name):
        CameraView.from_camera_info(**kwargs)


@pytest.mark.parametrize(
    "pose, point, name",
    [
        ((0.0, 0.0), (1.0, 0.0), "pose"),
        ((0.0, 0.0, float("nan")), (1.0, 0.0), "pose"),
        ((0.0, 0.0, 0.0), (1.0, float("inf")), "point"),
        ((0.0, 0.0, 0.0), "ab", "point"),
    ],
)
def test_sees_rejects_bad_poses_and_points(pose, point, name):
    with pytest.raises(ValueError, match=name):
        CameraView().sees(pose, point)


# the nodes' source of the view (followme.ros.camera_view) --------------------------------------


def _info(fx, width):
    return SimpleNamespace(
        K=[fx, 0.0, (width - 1) / 2.0, 0.0, fx, 239.5, 0.0, 0.0, 1.0], width=width
    )


@pytest.fixture
def source_class(monkeypatch):
    camera_view = pytest.importorskip("followme.ros.camera_view")
    warnings = []
    monkeypatch.setattr(
        camera_view.rospy, "logwarn_throttle", lambda period, text: warnings.append(text)
    )
    return lambda fov, range_m=5.0: (
        camera_view.CameraViewSource(
            dict(camera_fov=fov, camera_range=range_m), topic=None, what="test"
        ),
        warnings,
    )


@pytest.mark.ros
def test_fov_0_is_from_camera_info_with_the_fallback_before_one(source_class):
    source, warnings = source_class(0.0)
    assert source.view() == CameraView(FALLBACK_FOV, 5.0) and "fallback" in source.describe()
    source.on_camera_info(_info(320.0, 640))
    assert (
        source.view().fov == pytest.approx(math.pi / 2 - FOV_MARGIN) and source.view().range == 5.0
    )
    assert "camera_info" in source.describe()
    # a camera_info without intrinsics is skipped, saying why: the last good view stays
    source.on_camera_info(_info(0.0, 640))
    assert source.view().fov == pytest.approx(math.pi / 2 - FOV_MARGIN)
    assert len(warnings) == 1 and "fx" in warnings[0]


@pytest.mark.ros
def test_a_camera_fov_above_0_wins_over_camera_info_and_can_change(source_class):
    source, _ = source_class(0.8, 6.0)
    source.on_camera_info(_info(320.0, 640))
    assert source.view() == CameraView(0.8, 6.0) and "~camera_fov" in source.describe()
    source.set_fov(0.0)  # dynamic reconfigure: back to camera_info
    assert source.view().fov == pytest.approx(math.pi / 2 - FOV_MARGIN)
    for bad in (-0.1, math.pi, float("nan")):
        with pytest.raises(ValueError, match="fov"):
            source.set_fov(bad)
    assert source.view().fov == pytest.approx(
        math.pi / 2 - FOV_MARGIN
    )  # unchanged by a refused value
