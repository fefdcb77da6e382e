"""Pinhole camera model, depth images in metres, and the masked robust 3D centroid of a person.

Everything is in the camera's optical frame (x right, y down, z forward, metres), as in a ROS
``*_optical_frame``. The intrinsics come from a ``camera_info`` (K and image size); when the depth
image or the mask has another resolution than that image, the camera is scaled and the mask is
resized with nearest-neighbour, so masks from a segmenter that works at a lower resolution can be
used directly.
"""
import logging
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple, Union

import cv2
import numpy as np

from followme.core.checks import check_int, check_number, check_positive

log = logging.getLogger(__name__)

CENTROID_METHODS = ("median", "trimmed_mean")

ArrayLike = Union[float, Sequence[float], np.ndarray]


@dataclass(frozen=True)
class PinholeCamera:
    """Pinhole intrinsics (pixels) of a ``width`` x ``height`` image, without distortion.

    Rectified (or aligned-to-colour RealSense) depth has no distortion to undo, so K alone is the
    model; D from camera_info is not used.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self):
        # stored as plain float / int whatever numeric type came in (frozen: set through object)
        for name in ("fx", "fy"):
            object.__setattr__(self, name, check_positive(f"{name} (focal length, pixels)",
                                                          getattr(self, name)))
        for name in ("cx", "cy"):
            object.__setattr__(self, name, check_number(f"{name} (principal point, pixels)",
                                                        getattr(self, name)))
        for name in ("width", "height"):
            object.__setattr__(self, name, check_int(name, getattr(self, name), low=1))

    @classmethod
    def from_intrinsics(cls, K: Union[np.ndarray, Sequence[float]], width: int,
                        height: int) -> "PinholeCamera":
        """From a camera matrix K (3x3, or the 9-element row-major list of camera_info.K)."""
        k = np.asarray(K, dtype=np.float64)
        if k.size != 9:
            raise ValueError(f"K must be 3x3 or have 9 elements, got shape {k.shape}")
        k = k.reshape(3, 3)
        if k[0, 1] != 0 or not np.allclose(k[2], [0.0, 0.0, 1.0]):
            raise ValueError(f"K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], got {k.tolist()}")
        return cls(float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2]), width, height)

    @property
    def K(self) -> np.ndarray:
        """The 3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, width: int, height: int) -> "PinholeCamera":
        """The same camera for the image resized to ``width`` x ``height`` (e.g. by cv2.resize).

        Pixel centres map as u' = (u + 0.5) * s - 0.5, the convention of cv2.resize, so the
        principal point moves by half a pixel minus half a scaled pixel.
        """
        width, height = check_int("width", width, low=1), check_int("height", height, low=1)
        if (width, height) == (self.width, self.height):
            return self
        sx, sy = width / self.width, height / self.height
        return PinholeCamera(self.fx * sx, self.fy * sy, (self.cx + 0.5) * sx - 0.5,
                             (self.cy + 0.5) * sy - 0.5, width, height)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates [N, 2] (u, v) of points [N, 3];
        NaN for points not in front (z <= 0)."""
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"points must have shape [N, 3], got {p.shape}")
        z = np.where(p[:, 2] > 0, p[:, 2], np.nan)
        return np.stack([self.fx * p[:, 0] / z + self.cx, self.fy * p[:, 1] / z + self.cy], axis=1)

    def deproject(self, u: ArrayLike, v: ArrayLike, z: ArrayLike) -> np.ndarray:
        """3D points [..., 3] of pixels (u, v) at depth z (metres); the inputs broadcast."""
        u, v, z = np.broadcast_arrays(np.asarray(u, dtype=np.float64),
                                      np.asarray(v, dtype=np.float64),
                                      np.asarray(z, dtype=np.float64))
        return np.stack([(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z], axis=-1)


def depth_to_metres(depth: np.ndarray, encoding: str) -> np.ndarray:
    """A depth image as float32 metres with NaN where it is invalid (0, NaN or inf).

    ``16UC1`` (and its alias ``mono16``) is millimetres in uint16, as the RealSense and OpenNI
    drivers publish it; ``32FC1`` is metres in float32.
    """
    d = np.asarray(depth)
    if d.ndim != 2:
        raise ValueError(f"depth must be a 2D image, got shape {d.shape}")
    if encoding in ("16UC1", "mono16"):
        if d.dtype != np.uint16:
            raise ValueError(f"depth with encoding {encoding} must be uint16, got {d.dtype}")
        metres = d.astype(np.float32) * np.float32(0.001)
    elif encoding == "32FC1":
        if d.dtype.kind != "f":
            raise ValueError(f"depth with encoding 32FC1 must be floating point, got {d.dtype}")
        metres = d.astype(np.float32, copy=True)
    else:
        raise ValueError(f"unknown depth encoding {encoding!r} (expected 16UC1 or 32FC1)")
    metres[~np.isfinite(metres) | (metres <= 0)] = np.nan
    return metres


def _mask_at(mask: np.ndarray, shape: Tuple[int, int]) -> np.ndarray:
    m = np.asarray(mask)
    if m.ndim != 2 or 0 in m.shape or 0 in shape:
        raise ValueError("mask must be a non-empty 2D image "
                         f"(for a {shape[1]}x{shape[0]} depth image), got shape {m.shape}")
    if m.dtype != bool:
        m = m != 0
    if m.shape != shape:
        m = cv2.resize(m.view(np.uint8), (shape[1], shape[0]),
                       interpolation=cv2.INTER_NEAREST) != 0
    return m


def masked_point_cloud(depth_m: np.ndarray, mask: np.ndarray, camera: PinholeCamera,
                       min_depth: float = 0.3, max_depth: float = 8.0,
                       erode_px: int = 3) -> np.ndarray:
    """The 3D points [N, 3] (camera optical frame) of the valid depth pixels inside the mask.

    ``depth_m`` is metres (see :func:`depth_to_metres`); pixels that are NaN or outside
    [min_depth, max_depth] are dropped. The mask is resized to the depth image (nearest-neighbour)
    and eroded by ``erode_px`` depth pixels (an elliptic kernel), so the background just outside
    the person's silhouette, where masks and depth edges disagree, does not leak in. ``camera``
    describes the image K came from and is scaled to the depth resolution. Only the mask's
    bounding box is processed.
    """
    d = np.asarray(depth_m)
    if d.ndim != 2 or d.dtype.kind != "f":
        raise ValueError("depth_m must be a 2D floating-point image in metres, "
                         f"got {d.dtype} {d.shape}")
    min_depth = check_number("min_depth", min_depth, low=0.0)
    if not check_number("max_depth", max_depth) > min_depth:
        raise ValueError(f"max_depth must be > min_depth ({min_depth!r}), got {max_depth!r}")
    erode_px = check_int("erode_px", erode_px, low=0)
    m = _mask_at(mask, d.shape)
    rows = np.flatnonzero(m.any(axis=1))
    if rows.size == 0:
        return np.zeros((0, 3))
    r0, r1 = rows[0], rows[-1] + 1
    cols = np.flatnonzero(m[r0:r1].any(axis=0))
    c0, c1 = cols[0], cols[-1] + 1
    roi = m[r0:r1, c0:c1]
    if erode_px > 0:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * erode_px + 1, 2 * erode_px + 1))
        # outside the box the mask is 0, as the constant border says
        roi = cv2.erode(roi.view(np.uint8), kernel, borderType=cv2.BORDER_CONSTANT,
                        borderValue=0) != 0
    z = d[r0:r1, c0:c1]
    with np.errstate(invalid="ignore"):
        keep = roi & (z >= min_depth) & (z <= max_depth)
    v, u = np.nonzero(keep)
    cam = camera.scaled(d.shape[1], d.shape[0])
    return cam.deproject(u + c0, v + r0, z[v, u]).reshape(-1, 3)


def robust_centroid(points: np.ndarray, method: str = "median", trim: float = 0.2,
                    min_points: int = 50) -> Optional[np.ndarray]:
    """A centroid of points [N, 3] that background outliers barely move; None for < min_points.

    ``median``: the per-axis median. ``trimmed_mean``: the per-axis mean after dropping the
    ``trim`` fraction of the lowest and of the highest values. Both ignore up to ``trim`` (or half)
    of the points being background, where a plain mean moves by that fraction times the
    person-to-background distance.
    """
    if method not in CENTROID_METHODS:
        raise ValueError(f"method must be one of {CENTROID_METHODS}, got {method!r}")
    if not check_number("trim", trim, low=0.0) < 0.5:
        raise ValueError(f"trim must be in [0, 0.5), got {trim!r}")
    min_points = check_int("min_points", min_points, low=1)
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape [N, 3], got {p.shape}")
    if len(p) < min_points:
        log.debug("%d valid points, fewer than min_points=%d: no centroid", len(p), min_points)
        return None
    if method == "median":
        return np.median(p, axis=0)
    cut = int(trim * len(p))
    s = np.sort(p, axis=0)
    return s[cut:len(p) - cut].mean(axis=0)


def masked_centroid(depth_m: np.ndarray, mask: np.ndarray, camera: PinholeCamera,
                    min_depth: float = 0.3, max_depth: float = 8.0, erode_px: int = 3,
                    method: str = "median", trim: float = 0.2,
                    min_points: int = 50) -> Optional[np.ndarray]:
    """:func:`robust_centroid` of :func:`masked_point_cloud`: the person's 3D position, or None."""
    points = masked_point_cloud(depth_m, mask, camera, min_depth=min_depth, max_depth=max_depth,
                                erode_px=erode_px)
    return robust_centroid(points, method=method, trim=trim, min_points=min_points)
