"""TargetFusion: the camera's identified target and the laser's person tracks made one target.

The camera says *who* the target is (perception re-identifies it, ``target_status.seen``), the
laser says *where* people are, all around the robot and more precisely. Each camera confirmation
(the target's map position in a frame where it was re-identified, with that frame's stamp) is
associated to the nearest confirmed laser track (its position taken back to the camera's stamp
with the track's velocity) within ``gate`` m; a confirmation farther than ``gate`` from every
track drops the association: the camera wins.

Each laser update (the tracks of one scan, in the map frame) then gives the fused target:

* while the camera confirmed the target within ``camera_timeout`` s: the associated track's
  position moved toward the camera's by ``camera_weight`` (0 = the laser's position: it is the
  more precise; 1 = the camera's), source ``fused``; without an associated track, nothing (the
  node passes the camera's own ``target_pose`` through);
* when the camera has not confirmed it for longer (the target left the field of view, or is
  hidden): the associated track's position, source ``laser``, for as long as the association is
  unambiguous: the track is alive, no other confirmed track is within ``ambiguity_radius`` m of
  it, the last confirmation is at most ``max_hold`` s old, and the track has not stood in the
  camera's view (the caller's ``in_view`` test) for more than ``view_timeout`` s without the camera
  confirming it. Any of these ends the association until the camera confirms the target again.

Perception must be alive for either: the laser never keeps a target on its own while the camera
side is silent (perception dead, its camera out) or says it is broken. Every frame perception
processed (each ``target_status``, target seen or not: :meth:`TargetFusion.perception_alive`,
and every confirmation) is a heartbeat; a scan more than ``perception_timeout`` s after the last
heartbeat, or while perception's own diagnostics are in error
(:meth:`TargetFusion.perception_error`), ends the association: no fused target, the robot stops
as it does without a laser, until the camera re-confirms the target.

Stamps are seconds; the caller feeds camera confirmations and laser updates in their own time
order (a camera confirmation may be older than the last scan: perception is slower). A jump back
in time: :meth:`TargetFusion.reset`.
"""
import math
from dataclasses import dataclass
from typing import Callable, Optional, Sequence, Tuple

from followme.core.camera_view import CameraView
from followme.core.checks import check_number, check_point, check_positive
from followme.core.laser.tracker import LaserTrack

SOURCES = ("fused", "laser")


@dataclass(frozen=True)
class FusionParams:
    """TargetFusion parameters (see the module doc): gate m, ambiguity_radius m, max_hold s,
    camera_timeout s, view_timeout s, camera_weight in [0, 1], perception_timeout s (longer than
    perception's frame period plus its latency, well under the follower's target_timeout)."""

    gate: float = 0.6
    ambiguity_radius: float = 0.6
    max_hold: float = 15.0
    camera_timeout: float = 0.5
    view_timeout: float = 2.0
    camera_weight: float = 0.0
    perception_timeout: float = 0.5

    def __post_init__(self):
        for name in ("gate", "ambiguity_radius", "max_hold", "camera_timeout", "view_timeout",
                     "perception_timeout"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(self, "camera_weight",
                           check_number("camera_weight", self.camera_weight, 0.0, 1.0))


@dataclass(frozen=True)
class FusedTarget:
    """The fused target after one laser update: ``position`` (x, y) in the map, ``stamp`` (the
    scan's), ``source`` (one of :data:`SOURCES`), ``track_id`` (the laser track), ``camera_age``
    (s since the camera last confirmed the target)."""

    position: Tuple[float, float]
    stamp: float
    source: str
    track_id: int
    camera_age: float


class TargetFusion:
    """The camera's target associated to a laser track (see the module doc)."""

    def __init__(self, params: Optional[FusionParams] = None, **overrides):
        if params is None:
            params = FusionParams(**overrides)
        elif overrides:
            params = FusionParams(**{**params.__dict__, **overrides})
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Forget the association and the camera's confirmations."""
        self.track_id: Optional[int] = None
        self.camera: Optional[Tuple[Tuple[float, float], float]] = None   # last confirmation
        self._pending: Optional[Tuple[Tuple[float, float], float]] = None  # not yet associated
        self.in_view_since: Optional[float] = None
        self.released: Optional[str] = None     # why the last association ended
        self.heartbeat: Optional[float] = None  # stamp of the last frame perception processed
        self.fault: Optional[str] = None        # perception's own error, while it lasts

    def perception_alive(self, stamp: float) -> None:
        """Perception processed its camera frame of ``stamp`` s (a target_status, target
        seen or not)."""
        stamp = check_number("stamp", stamp)
        self.heartbeat = stamp if self.heartbeat is None else max(self.heartbeat, stamp)

    def perception_error(self, reason: Optional[str]) -> None:
        """Perception's diagnostics are in error (``reason``), or no longer (None)."""
        self.fault = str(reason) if reason else None

    def confirm(self, position: Sequence[float], stamp: float) -> None:
        """The camera re-identified the target at map ``position`` in its frame of ``stamp`` s;
        associated at the next :meth:`update` (against that scan's tracks)."""
        x, y = (float(v) for v in check_point("position", position, 2))
        stamp = check_number("stamp", stamp)
        if self.camera is not None and stamp < self.camera[1]:
            return                                  # an older confirmation than one already used
        self._pending = ((x, y), stamp)
        self.camera = self._pending
        self.perception_alive(stamp)

    def _release(self, why: str) -> None:
        self.track_id, self.in_view_since, self.released = None, None, why

    def _associate(self, tracks: Sequence[LaserTrack], stamp: float) -> None:
        (cx, cy), t_camera = self._pending
        self._pending = None
        best, best_gap = None, math.inf
        for track in tracks:
            if not track.confirmed:
                continue
            # the track where it was at the camera's stamp
            back = min(max(stamp - t_camera, 0.0), 1.0)
            x, y = (track.position[0] - track.velocity[0] * back,
                    track.position[1] - track.velocity[1] * back)
            gap = math.hypot(x - cx, y - cy)
            if gap < best_gap:
                best, best_gap = track, gap
        if best is not None and best_gap <= self.params.gate:
            if best.track_id != self.track_id:
                self.in_view_since = None
            self.track_id, self.released = best.track_id, None
        else:
            self._release("the camera's target is farther than the gate from every laser track")

    def update(self, tracks: Sequence[LaserTrack], stamp: float,
               in_view: Optional[Callable[[float, float], bool]] = None) -> Optional[FusedTarget]:
        """The fused target after the laser ``tracks`` (map frame) of the scan at ``stamp`` s, or
        None; ``in_view(x, y)``: True where the camera would see a person (None: never asked)."""
        stamp = check_number("stamp", stamp)
        p = self.params
        if self._pending is not None:
            self._associate(tracks, stamp)
        if self.track_id is None or self.camera is None:
            return None
        track = next((t for t in tracks if t.track_id == self.track_id), None)
        if track is None:
            self._release("the laser track ended")
            return None
        if self.fault is not None:
            self._release(f"perception reports an error ({self.fault})")
            return None
        if stamp - self.heartbeat > p.perception_timeout:
            self._release(f"perception silent for more than {p.perception_timeout:g} s")
            return None
        (cx, cy), t_camera = self.camera
        age = stamp - t_camera
        x, y = track.position
        if age <= p.camera_timeout:
            self.in_view_since = None
            w = p.camera_weight
            return FusedTarget(((1 - w) * x + w * cx, (1 - w) * y + w * cy), stamp, "fused",
                               track.track_id, age)
        if age > p.max_hold:
            self._release(f"the camera has not confirmed the target for {p.max_hold:g} s")
            return None
        if any(t.confirmed and t.track_id != track.track_id
               and math.hypot(t.position[0] - x, t.position[1] - y) < p.ambiguity_radius
               for t in tracks):
            self._release(f"another laser track came within {p.ambiguity_radius:g} m (ambiguous)")
            return None
        if in_view is not None and in_view(x, y):
            self.in_view_since = stamp if self.in_view_since is None else self.in_view_since
            if stamp - self.in_view_since > p.view_timeout:
                self._release(f"in the camera's view for {p.view_timeout:g} s without a "
                              "confirmation")
                return None
        else:
            self.in_view_since = None
        return FusedTarget((x, y), stamp, "laser", track.track_id, age)


def in_camera_view(robot: Tuple[float, float, float],
                   camera: CameraView) -> Callable[[float, float], bool]:
    """``in_view(x, y)`` for :meth:`TargetFusion.update`: True for map points the ``camera`` sees
    (:meth:`CameraView.sees`: within its field of view, centred on the robot's heading, and its
    range) from the robot's pose ``robot`` (x, y, yaw) in the map."""
    if not isinstance(camera, CameraView):
        raise ValueError(f"camera must be a CameraView, got {camera!r}")
    pose = tuple(float(v) for v in check_point("robot (x, y, yaw)", robot, 3))
    return lambda x, y: camera.sees(pose, (x, y))
