"""CameraView: the one description of what the robot's camera sees (field of view, range).

Every part that asks "would the camera see a person there?" asks this: the follower's search
(the Glance's in-view test, the Peek's view spacing, the look-outs' distance to the prediction),
the laser fusion's in-view test (a held laser track standing in view unconfirmed ends the hold)
and status_node's field-of-view wedge in rviz.

* ``fov`` (rad, in (0, pi)): the horizontal view centred on the robot's heading. From the camera's
  intrinsics (:meth:`CameraView.from_camera_info`): the lens's ``2 atan(width / (2 fx))`` less
  :data:`FOV_MARGIN`, as a person cut by the image's edge is not detected nor identified. Until
  a node has camera_info: :data:`FALLBACK_FOV`, what that gives a RealSense D4xx colour stream at
  640 x 480 (fx 615, the simulator's camera): 2 atan(320 / 615) - 0.06 = 0.90 rad (51.6 deg).
* ``range`` (m): how far the camera identifies people (the target re-identified, not just a
  depth reading). Not perception's ``~max_depth``, which is the depth sensor's validity limit for
  the centroid (depth farther than that is too noisy to use), a property of the depth stream:
  a person can be measured farther than they can be re-identified.

The view is planar (the map's x, y), from a robot pose ``(x, y, yaw)``: the camera is taken to
look along the base's heading. Pure Python; imports :mod:`followme.core.checks` only.
"""

import math
from dataclasses import dataclass
from typing import Sequence

from followme.core.checks import check_int, check_number, check_point, check_positive, wrap_angle

#: rad taken off the lens's field of view: a person cut by the image's edge is not identified
FOV_MARGIN = 0.06
#: rad, the fov before a camera_info arrived (a D4xx colour stream at 640 x 480, less the margin)
FALLBACK_FOV = 2.0 * math.atan(320.0 / 615.0) - FOV_MARGIN
#: m, how far the camera identifies people unless told otherwise
DEFAULT_RANGE = 4.0


@dataclass(frozen=True)
class CameraView:
    """The camera's horizontal field of view ``fov`` (rad, in (0, pi), centred on the heading) and
    its useful ``range`` (m, > 0: how far it identifies people); see the module doc."""

    fov: float = FALLBACK_FOV
    range: float = DEFAULT_RANGE

    def __post_init__(self):
        fov = check_positive("fov", self.fov)
        if not fov < math.pi:
            raise ValueError(
                f"fov must be < pi rad (a pinhole camera's horizontal view), got {self.fov!r}"
            )
        object.__setattr__(self, "fov", fov)
        object.__setattr__(self, "range", check_positive("range", self.range))

    @classmethod
    def from_camera_info(
        cls, fx: float, width: int, range: float = DEFAULT_RANGE, margin: float = FOV_MARGIN
    ) -> "CameraView":
        """The view of a pinhole camera of focal length ``fx`` (px, camera_info K[0]) and image
        ``width`` (px): the lens's ``2 atan(width / (2 fx))`` less ``margin`` rad."""
        fx = check_positive("fx", fx)
        width = check_int("width", width, low=1)
        margin = check_number("margin", margin, low=0.0)
        lens = 2.0 * math.atan(width / (2.0 * fx))
        if not lens > margin:
            raise ValueError(
                f"margin ({margin!r} rad) must be smaller than the lens's field of view "
                f"({lens!r} rad: fx {fx!r}, width {width!r})"
            )
        return cls(lens - margin, range)

    def bearing_in_view(self, bearing: float) -> bool:
        """Whether a bearing (rad, relative to the heading) is within half the field of view."""
        return abs(wrap_angle(check_number("bearing", bearing))) <= self.fov / 2.0

    def sees(self, pose: Sequence[float], point: Sequence[float]) -> bool:
        """Whether a camera at ``pose`` (x, y, yaw) sees ``point`` (x, y): within ``fov / 2`` of the
        heading and ``range`` m (no obstacles: the caller checks the line of sight on its map)."""
        x, y, yaw = (float(v) for v in check_point("pose (x, y, yaw)", pose, 3))
        px, py = (float(v) for v in check_point("point (x, y)", point, 2))
        if math.hypot(px - x, py - y) > self.range:
            return False
        return self.bearing_in_view(math.atan2(py - y, px - x) - yaw)
