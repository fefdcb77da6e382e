"""What the follower's state machine sees, does and is configured with (shared by its states).

:class:`Observation` (one step's input), the actions (:class:`SendGoal`, :class:`CancelGoal`,
:class:`Rotate`, :class:`Stop`), :class:`FollowerConfig` (every parameter of the machine) and
:class:`UserData` (what the states share: the config, the last seen target, its motion
prediction and the map). ROS-free; re-exported by :mod:`followme.core.follower.fsm`.
"""
import math
from dataclasses import dataclass, field
from typing import List, Optional, Tuple, Union

from followme.core.camera_view import CameraView
from followme.core.checks import FULL_TURN, check_number, check_point, check_positive
from followme.core.follower.occupancy import OccupancyGrid
from followme.core.follower.prediction import TargetPredictor

FOLLOW = "follow"
WAIT = "wait"
GESTURES = (FOLLOW, WAIT)


@dataclass(frozen=True)
class Observation:
    """What the machine sees at one step.

    ``target``: last target position ``(x, y)`` in the map frame, or None; ``target_valid``: it is
    a fresh (non-expired) filtered position, i.e. the target was re-identified (perception
    publishes only then); ``target_stamp``: when that position was measured (seconds; None: the
    step's ``now``); ``robot_pose``: ``(x, y, yaw)`` in the map frame, or None when tf has none;
    ``gesture``: ``"follow"``, ``"wait"`` or None; ``people``: map positions ``(x, y)`` of the
    other tracked persons (every search goal keeps d_safe from them).

    ``sightings``: whether the observer tells real sightings apart (perception's ``target_status``
    arrives): then only ``sighting``, the latest ``(x, y, stamp)`` at which the target was
    re-identified (:mod:`followme.core.follower.sightings`; None: none yet), feeds the last seen
    spot and the motion prediction, never the filter's extrapolation after it. Without
    (``sightings`` False), every alpha position does. ``perceiving``: perception reports frames
    (a fresh ``target_status``); False while it is silent (camera outage, node down): the search
    then never drives (its moving steps decline or give their goal up), it only turns in place.
    ``candidates``: map positions ``(x, y)`` of the people a laser tracks (laser_node's
    ``laser_people``), identified or not: the search turns the camera to those near the last
    sighting that the camera does not see (``Glance``), and its goals keep d_safe from them too.
    """

    target: Optional[Tuple[float, float]] = None
    target_valid: bool = False
    robot_pose: Optional[Tuple[float, float, float]] = None
    gesture: Optional[str] = None
    target_stamp: Optional[float] = None
    people: Tuple[Tuple[float, float], ...] = ()
    sightings: bool = False
    sighting: Optional[Tuple[float, float, float]] = None
    perceiving: bool = True
    candidates: Tuple[Tuple[float, float], ...] = ()

    def __post_init__(self):
        if self.gesture is not None and self.gesture not in GESTURES:
            raise ValueError(f"gesture must be one of {GESTURES} or None, got {self.gesture!r}")
        if self.target is not None:
            check_point("target (x, y)", self.target, 2)
        if self.robot_pose is not None:
            check_point("robot_pose (x, y, yaw)", self.robot_pose, 3)
        if self.target_stamp is not None:
            check_number("target_stamp", self.target_stamp)
        for person in self.people:
            check_point("people (x, y)", person, 2)
        for person in self.candidates:
            check_point("candidates (x, y)", person, 2)
        for name in ("sightings", "perceiving"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be a bool, got {getattr(self, name)!r}")
        if self.sighting is not None:
            check_point("sighting (x, y, stamp)", self.sighting, 3)

    @property
    def everyone(self) -> Tuple[Tuple[float, float], ...]:
        """``people`` and the laser's ``candidates``:
        every person a search goal keeps d_safe from."""
        return tuple(self.people) + tuple(self.candidates)

    @property
    def alpha(self) -> bool:
        """Event alpha: a valid, non-expired target position."""
        return self.target_valid and self.target is not None


@dataclass(frozen=True)
class SendGoal:
    """Send (preempting any other) a navigation goal ``(x, y, yaw)`` in the map frame."""

    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class CancelGoal:
    """Cancel the current navigation goal."""


@dataclass(frozen=True)
class Rotate:
    """Rotate in place by ``angle`` radians (positive = left); ``yaw``: the map heading to reach
    (search start heading plus all steps so far), None when the robot pose was unknown."""

    angle: float
    yaw: Optional[float] = None


@dataclass(frozen=True)
class Stop:
    """Stop the base now (end any in-place rotation; optionally a zero velocity command)."""


Action = Union[SendGoal, CancelGoal, Rotate, Stop]

_POSITIVE = ("d_safe", "follow_distance", "goal_min_displacement", "goal_min_period",
             "search_step_angle", "search_step_period", "search_speed", "search_goal_tolerance",
             "search_goal_timeout", "search_max_time", "search_max_distance", "search_clearance",
             "search_max_uncertainty", "prediction_keep")


@dataclass(frozen=True)
class FollowerConfig:
    """Parameters of the machine: distances in metres, angles in radians, times in seconds.

    ``d_safe``: safety-circle radius (see :func:`navigation.safety_distance`);
    ``follow_distance`` (>= d_safe): stand-off distance of the goal before the target;
    ``goal_min_displacement`` / ``goal_min_period``: the goal throttle; ``search_step_angle`` /
    ``search_step_period``: one in-place rotation step of the search and the time allowed for it.

    The moving search (only with a map): ``moving_search`` turns it on; ``search_speed`` (m/s,
    the base's speed, for the look-out's arrival time); a goal is reached within
    ``search_goal_tolerance`` and given up after ``search_goal_timeout``; the moving part ends after
    ``search_max_time`` in all and never goes farther than ``search_max_distance`` from where the
    search started; a look-out sees the predicted position within ``camera.range``; goals
    keep ``search_clearance`` from walls; ``search_look_time``: the pause at the look-out, turned
    to the prediction; no look-out when the prediction's std now exceeds ``search_max_uncertainty``;
    ``prediction_horizon``: seconds the prediction keeps moving, ``prediction_keep``: seconds it is
    kept after the last sighting. ``camera``: what the camera sees (its field of view and range,
    :class:`followme.core.camera_view.CameraView`; the range must exceed d_safe).
    """

    d_safe: float
    follow_distance: float
    goal_min_displacement: float = 0.3
    goal_min_period: float = 2.0
    search_step_angle: float = math.pi / 4
    search_step_period: float = 2.0
    moving_search: bool = True
    search_speed: float = 0.3
    search_goal_tolerance: float = 0.4
    search_goal_timeout: float = 20.0
    search_max_time: float = 40.0
    search_max_distance: float = 8.0
    search_clearance: float = 0.3
    search_look_time: float = 1.5
    search_max_uncertainty: float = 5.0
    prediction_horizon: float = 6.0
    prediction_keep: float = 60.0
    camera: CameraView = CameraView()

    def __post_init__(self):
        for name in _POSITIVE:
            check_positive(name, getattr(self, name))
        check_number("search_look_time", self.search_look_time, low=0.0)
        check_number("prediction_horizon", self.prediction_horizon, low=0.0)
        if not isinstance(self.moving_search, bool):
            raise ValueError(f"moving_search must be a bool, got {self.moving_search!r}")
        if self.follow_distance < self.d_safe:
            raise ValueError(f"follow_distance ({self.follow_distance!r}) must be >= d_safe "
                             f"({self.d_safe!r})")
        if self.search_step_angle > FULL_TURN:
            raise ValueError(f"search_step_angle must be <= 2*pi, got {self.search_step_angle!r}")
        if not isinstance(self.camera, CameraView):
            raise ValueError(f"camera must be a CameraView, got {self.camera!r}")
        if self.camera.range <= self.d_safe:
            raise ValueError(f"camera_range ({self.camera.range!r}) must be > d_safe "
                             f"({self.d_safe!r})")


@dataclass
class UserData:
    """Data shared by the states (SMACH's userdata): the config, the last seen target (position
    and time: the last sighting), the last alpha position ``last_estimate`` (perception's filter,
    extrapolated up to t_exp after the sighting), the target's motion ``predictor`` and the
    occupancy ``grid`` (None: no map)."""

    config: FollowerConfig
    last_target: Optional[Tuple[float, float]] = None
    last_estimate: Optional[Tuple[float, float]] = None
    last_seen_time: Optional[float] = None
    predictor: TargetPredictor = field(default_factory=TargetPredictor)
    grid: Optional[OccupancyGrid] = None


#: what :meth:`State.execute` returns: the outcome (None = stay) and the actions to carry out
ActionList = List[Action]
