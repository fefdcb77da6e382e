"""followme.core.perception.camera: intrinsics, depth units, masked point cloud, robust centroid."""
import cv2
import numpy as np
import pytest

from followme.core.perception.camera import (
    PinholeCamera,
    depth_to_metres,
    masked_centroid,
    masked_point_cloud,
    robust_centroid,
)

CAM = PinholeCamera(fx=500.0, fy=400.0, cx=320.0, cy=240.0, width=640, height=480)


def depth_blob_mask(depth, x0=200, x1=440, near=1.2, far=2.5):
    """The person in front of the camera: the largest connected 1.2-2.5 m blob in x0..x1."""
    band = np.zeros(depth.shape, np.uint8)
    with np.errstate(invalid="ignore"):
        band[:, x0:x1] = (depth[:, x0:x1] > near) & (depth[:, x0:x1] < far)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(band, connectivity=8)
    assert n > 1, "no near blob in the frame"
    return labels == 1 + np.argmax(stats[1:, cv2.CC_STAT_AREA])


def test_from_intrinsics_accepts_camera_info_k_and_3x3():
    k9 = [537.0, 0.0, 320.5, 0.0, 537.5, 227.5, 0.0, 0.0, 1.0]
    a = PinholeCamera.from_intrinsics(k9, 640, 480)
    b = PinholeCamera.from_intrinsics(np.array(k9).reshape(3, 3), 640, 480)
    assert a == b == PinholeCamera(537.0, 537.5, 320.5, 227.5, 640, 480)
    np.testing.assert_array_equal(a.K, np.array(k9).reshape(3, 3))


@pytest.mark.parametrize("kwargs, name", [
    (dict(K=[1, 0, 0, 0, 1, 0, 0, 0], width=4, height=4), "K"),
    (dict(K=np.eye(3) * 0, width=4, height=4), "fx"),
    (dict(K=np.eye(3), width=0, height=4), "width"),
    (dict(K=np.eye(3), width=640.5, height=4), "width"),       # not silently truncated to 640
    (dict(K=np.eye(3), width=4, height="480"), "height"),
    (dict(K=[[1, 0, float("nan")], [0, 1, 0], [0, 0, 1]], width=4, height=4), "cx"),
])
def test_bad_intrinsics_raise_naming_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        PinholeCamera.from_intrinsics(**kwargs)


def test_deprojection_of_a_pixel_by_hand():
    # u=420, v=140, z=2: x = (420-320)*2/500 = 0.4, y = (140-240)*2/400 = -0.5
    np.testing.assert_allclose(CAM.deproject(420, 140, 2.0), [0.4, -0.5, 2.0])
    points = CAM.deproject(np.array([320.0, 420.0]), np.array([240.0, 140.0]), np.array([1.0, 2.0]))
    np.testing.assert_allclose(points, [[0.0, 0.0, 1.0], [0.4, -0.5, 2.0]])
    np.testing.assert_allclose(CAM.project(points), [[320.0, 240.0], [420.0, 140.0]])


def test_project_gives_nan_behind_the_camera_and_checks_shape():
    assert np.isnan(CAM.project(np.array([[0.0, 0.0, -1.0]]))).all()
    with pytest.raises(ValueError, match="points"):
        CAM.project(np.zeros((2, 2)))


def test_scaled_follows_the_cv2_resize_pixel_centre_convention():
    half = CAM.scaled(320, 240)
    assert (half.fx, half.fy, half.width, half.height) == (250.0, 200.0, 320, 240)
    # pixel centre 320 (full) is at 160.0 - 0.25 in half resolution: (320 + 0.5) / 2 - 0.5
    assert half.cx == pytest.approx(159.75) and half.cy == pytest.approx(119.75)
    assert CAM.scaled(640, 480) is CAM
    with pytest.raises(ValueError, match="width"):
        CAM.scaled(0, 240)


def test_depth_units_millimetres_and_metres_give_the_same_points():
    rng = np.random.default_rng(0)
    mm = rng.integers(500, 4000, size=(480, 640)).astype(np.uint16)
    metres = mm.astype(np.float32) / 1000.0
    mask = np.zeros((480, 640), bool)
    mask[100:300, 200:400] = True
    a = masked_point_cloud(depth_to_metres(mm, "16UC1"), mask, CAM)
    b = masked_point_cloud(depth_to_metres(metres, "32FC1"), mask, CAM)
    assert a.shape == b.shape and len(a) > 1000
    np.testing.assert_allclose(a, b, atol=1e-6)


def test_depth_to_metres_marks_invalid_pixels_nan_and_names_bad_encoding():
    mm = np.array([[0, 1500], [65535, 20]], np.uint16)
    np.testing.assert_allclose(depth_to_metres(mm, "16UC1"), [[np.nan, 1.5], [65.535, 0.02]],
                               rtol=1e-6)
    m = np.array([[0.0, np.nan], [np.inf, 2.0]], np.float32)
    out = depth_to_metres(m, "32FC1")
    assert (out.dtype == np.float32 and np.isnan(out[0]).all() and np.isnan(out[1, 0])
            and out[1, 1] == 2.0)
    with pytest.raises(ValueError, match="bgr8"):
        depth_to_metres(mm, "bgr8")
    with pytest.raises(ValueError, match="uint16"):
        depth_to_metres(m, "16UC1")


def test_nan_zero_and_out_of_range_depth_are_ignored():
    depth = np.full((480, 640), 2.0, np.float32)
    depth[:, :320] = np.nan          # invalid half
    depth[:100] = 0.0                # invalid band (0 is treated like NaN by the range check)
    depth[400:] = 9.0                # beyond max_depth
    depth[380:400] = 0.1             # nearer than min_depth
    mask = np.ones((480, 640), bool)
    points = masked_point_cloud(depth, mask, CAM, erode_px=0)
    assert len(points) == (380 - 100) * 320
    assert np.all(points[:, 2] == 2.0)
    np.testing.assert_allclose(masked_centroid(depth, mask, CAM, erode_px=0)[2], 2.0)


def test_all_nan_or_too_few_points_give_none():
    mask = np.ones((480, 640), bool)
    assert masked_centroid(np.full((480, 640), np.nan, np.float32), mask, CAM) is None
    depth = np.full((480, 640), np.nan, np.float32)
    depth[240, 300:349] = 2.0        # 49 points < min_points 50
    assert masked_centroid(depth, mask, CAM, erode_px=0) is None
    depth[240, 349] = 2.0
    assert masked_centroid(depth, mask, CAM, erode_px=0) is not None


def test_erosion_removes_the_mask_border():
    depth = np.full((480, 640), 2.0, np.float32)
    mask = np.zeros((480, 640), bool)
    mask[100:200, 100:200] = True
    assert len(masked_point_cloud(depth, mask, CAM, erode_px=0)) == 100 * 100
    assert len(masked_point_cloud(depth, mask, CAM, erode_px=3)) == 94 * 94


def test_half_resolution_mask_and_depth_give_the_same_points():
    # a tilted plane z = 2 + 0.002 u, sampled in full and half resolution
    u = np.arange(640)
    full = np.tile((2.0 + 0.002 * u).astype(np.float32), (480, 1))
    mask = np.zeros((480, 640), bool)
    mask[120:360, 160:480] = True
    ref = masked_centroid(full, mask, CAM, erode_px=0, method="trimmed_mean", trim=0.0)
    half_depth = cv2.resize(full, (320, 240), interpolation=cv2.INTER_LINEAR)
    half_mask = cv2.resize(mask.astype(np.uint8), (320, 240), interpolation=cv2.INTER_NEAREST) > 0
    for depth, m in ((half_depth, half_mask), (half_depth, mask), (full, half_mask)):
        got = masked_centroid(depth, m, CAM, erode_px=0, method="trimmed_mean", trim=0.0)
        np.testing.assert_allclose(got, ref, atol=5e-3)
    # and pixel by pixel: a half-resolution pixel centre maps to the same ray
    half = CAM.scaled(320, 240)
    np.testing.assert_allclose(half.deproject(100, 50, 2.0), CAM.deproject(200.5, 100.5, 2.0))


def test_robust_centroid_methods_by_hand():
    points = np.zeros((10, 3))
    points[:, 2] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 100]
    assert robust_centroid(points, "median", min_points=1)[2] == 5.5
    # 20% trimmed: drop 2 lowest and 2 highest -> mean(3..8) = 5.5
    assert robust_centroid(points, "trimmed_mean", trim=0.2, min_points=1)[2] == 5.5
    assert robust_centroid(points, "trimmed_mean", trim=0.0, min_points=1)[2] == pytest.approx(14.5)
    with pytest.raises(ValueError, match="method"):
        robust_centroid(points, "mean")
    with pytest.raises(ValueError, match="trim"):
        robust_centroid(points, "trimmed_mean", trim=0.5)


def test_camera_fields_are_stored_as_plain_numbers():
    cam = PinholeCamera(np.float32(500), 400, np.int64(320), 240.0, np.int32(640), 480.0)
    assert ([type(v) for v in (cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height)]
            == [float] * 4 + [int] * 2)
    assert cam == PinholeCamera(500.0, 400.0, 320.0, 240.0, 640, 480)


@pytest.mark.parametrize("kwargs, name", [
    (dict(min_depth=-0.1), "min_depth"), (dict(min_depth=2.0, max_depth=1.0), "max_depth"),
    (dict(max_depth=float("nan")), "max_depth"), (dict(erode_px=1.5), "erode_px"),
    (dict(erode_px=-1), "erode_px"),
])
def test_point_cloud_arguments_are_checked_by_name(kwargs, name):
    with pytest.raises(ValueError, match=name):
        masked_point_cloud(np.ones((4, 4), np.float32), np.ones((4, 4), bool), CAM, **kwargs)


def test_centroid_min_points_must_be_a_positive_integer():
    for bad in (0, 2.5, None):
        with pytest.raises(ValueError, match="min_points"):
            robust_centroid(np.zeros((5, 3)), min_points=bad)


def test_mask_shape_is_checked():
    with pytest.raises(ValueError, match="mask"):
        masked_point_cloud(np.ones((4, 4), np.float32), np.ones((4, 4, 3), bool), CAM)
    with pytest.raises(ValueError, match="depth_m"):
        masked_point_cloud(np.ones((4, 4), np.uint16), np.ones((4, 4), bool), CAM)


def test_person_centroid_in_the_real_bags(rgbd_frames):
    for frame in rgbd_frames:
        camera = PinholeCamera.from_intrinsics(frame.K, frame.width, frame.height)
        mask = depth_blob_mask(frame.depth)
        for method in ("median", "trimmed_mean"):
            c = masked_centroid(frame.depth, mask, camera, method=method)
            assert c is not None, frame.name
            assert 1.3 <= np.linalg.norm(c) <= 2.3, (frame.name, c)
            assert abs(c[0]) < 0.5, (frame.name, c)      # the person stands in the middle


def test_robust_centroid_moves_less_than_the_mean_when_the_mask_leaks(rgbd_frames):
    for frame in rgbd_frames:
        camera = PinholeCamera.from_intrinsics(frame.K, frame.width, frame.height)
        mask = depth_blob_mask(frame.depth)
        leaky = cv2.dilate(mask.astype(np.uint8), np.ones((41, 41), np.uint8)) > 0
        tight, loose = (masked_point_cloud(frame.depth, m, camera) for m in (mask, leaky))
        assert len(loose) > len(tight) * 1.1, frame.name     # background really leaked in
        mean_shift = np.linalg.norm(loose.mean(axis=0) - tight.mean(axis=0))
        for method in ("median", "trimmed_mean"):
            shift = np.linalg.norm(robust_centroid(loose, method) - robust_centroid(tight, method))
            assert shift < mean_shift and shift < 0.05, (frame.name, method, shift, mean_shift)
