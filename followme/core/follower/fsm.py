"""The follower's decision making: the Steady / Follow / Search / Wait state machine (paper Fig.).

ROS-free and pure: :meth:`StateMachine.step` takes an :class:`Observation` and the time ``now``
(seconds, injected) and returns the actions to carry out (:class:`SendGoal`, :class:`CancelGoal`,
:class:`Rotate`, :class:`Stop`); the ROS node executes them. SMACH-style: each state is a small
class with declared outcomes, and a container maps (state, outcome) to the next state.

Events (paper):
    alpha   the target is re-identified: a valid, non-expired filtered position.
    beta    the last target position is inside the safety circle (within d_safe of the robot).
    gamma   a gesture command of the target, ``follow`` or ``wait``.

Transition table (first matching row of a state wins; the code follows it one-to-one)::

    state   event                       outcome   next    actions
    ------  --------------------------  --------  ------  -----------------------------------------
    Steady  gamma = follow              follow    Follow  (Follow on entry: goal if alpha)
    Steady  anything else               -         Steady  -
    Follow  gamma = wait                wait      Wait    CancelGoal, Stop
    Follow  not alpha (expired)         lost      Search  CancelGoal, Stop (Search on entry: Rotate)
    Follow  alpha and beta              -         Follow  CancelGoal, Stop, once on entering circle
    Follow  alpha and not beta          -         Follow  SendGoal(stand-off point), when throttled
                                                          goal is due (at once after a stop)
    Follow  gamma = follow              -         Follow  - (already following)
    Search  gamma = wait                wait      Wait    CancelGoal, Stop
    Search  alpha                       found     Follow  Stop (Follow on entry: SendGoal)
    Search  full turn done, no alpha    give_up   Steady  CancelGoal, Stop
    Search  step period elapsed         -         Search  Rotate(next step toward last bearing)
    Search  gamma = follow              -         Search  - (the target's own alpha ends a search)
    Wait    gamma = follow              follow    Follow  (Follow on entry: goal if alpha)
    Wait    anything else               -         Wait    -

Choices beyond the paper: ``wait`` during a Search stops the search and waits (an explicit
command wins over searching); ``follow`` in Follow or Search changes nothing; a target inside the
safety circle stops the robot but keeps Follow, and the goal is re-sent as soon as the target
leaves the circle. A robot pose that is unknown (no tf) makes Follow send nothing.
"""
import logging
import math
from dataclasses import dataclass
from typing import Dict, List, Mapping, NamedTuple, Optional, Tuple, Union

from followme.core.checks import FULL_TURN, check_point, check_positive, wrap_angle
from followme.core.follower import navigation

LOG = logging.getLogger(__name__)

FOLLOW = "follow"
WAIT = "wait"
GESTURES = (FOLLOW, WAIT)


@dataclass(frozen=True)
class Observation:
    """What the machine sees at one step.

    ``target``: last target position ``(x, y)`` in the map frame, or None; ``target_valid``: it is
    a fresh (non-expired) filtered position; ``robot_pose``: ``(x, y, yaw)`` in the map frame, or
    None when tf has none; ``gesture``: ``"follow"``, ``"wait"`` or None.
    """

    target: Optional[Tuple[float, float]] = None
    target_valid: bool = False
    robot_pose: Optional[Tuple[float, float, float]] = None
    gesture: Optional[str] = None

    def __post_init__(self):
        if self.gesture is not None and self.gesture not in GESTURES:
            raise ValueError(f"gesture must be one of {GESTURES} or None, got {self.gesture!r}")
        if self.target is not None:
            check_point("target (x, y)", self.target, 2)
        if self.robot_pose is not None:
            check_point("robot_pose (x, y, yaw)", self.robot_pose, 3)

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


@dataclass(frozen=True)
class FollowerConfig:
    """Parameters of the machine: distances in metres, angles in radians, times in seconds.

    ``d_safe``: safety-circle radius (see :func:`navigation.safety_distance`);
    ``follow_distance`` (>= d_safe): stand-off distance of the goal before the target;
    ``goal_min_displacement`` / ``goal_min_period``: the goal throttle; ``search_step_angle`` /
    ``search_step_period``: one in-place rotation step of the search and the time allowed for it.
    """

    d_safe: float
    follow_distance: float
    goal_min_displacement: float = 0.3
    goal_min_period: float = 2.0
    search_step_angle: float = math.pi / 4
    search_step_period: float = 2.0

    def __post_init__(self):
        for name in ("d_safe", "follow_distance", "goal_min_displacement", "goal_min_period",
                     "search_step_angle", "search_step_period"):
            check_positive(name, getattr(self, name))
        if self.follow_distance < self.d_safe:
            raise ValueError(f"follow_distance ({self.follow_distance!r}) must be >= d_safe ({self.d_safe!r})")
        if self.search_step_angle > FULL_TURN:
            raise ValueError(f"search_step_angle must be <= 2*pi, got {self.search_step_angle!r}")


class Outcome(NamedTuple):
    """A state's outcome ``label`` (one of its declared outcomes) and the human-readable cause."""

    label: str
    cause: str


Action = Union[SendGoal, CancelGoal, Rotate, Stop]
#: what :meth:`State.execute` returns: the outcome (None = stay) and the actions to carry out
StepResult = Tuple[Optional[Outcome], List[Action]]


@dataclass
class UserData:
    """Data shared by the states (SMACH's userdata): the config and the last seen target."""

    config: FollowerConfig
    last_target: Optional[Tuple[float, float]] = None


class State:
    """One state: declared ``outcomes``; :meth:`enter` on arrival, :meth:`execute` every step.

    ``execute`` returns ``(outcome, actions)``; an outcome of None means "stay in this state".
    """

    outcomes: Tuple[str, ...] = ()

    def enter(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        """Called when the machine arrives in this state; returns actions."""
        return []

    def execute(self, userdata: UserData, observation: Observation, now: float) -> StepResult:
        raise NotImplementedError


class Steady(State):
    """Stopped, waiting for a ``follow`` gesture."""

    outcomes = ("follow",)

    def execute(self, userdata: UserData, observation: Observation, now: float) -> StepResult:
        if observation.gesture == FOLLOW:
            return Outcome("follow", "follow gesture"), []
        return None, []


class Follow(State):
    """Drives toward the stand-off point before the target; stops inside the safety circle."""

    outcomes = ("wait", "lost")

    def __init__(self) -> None:
        self._throttle: Optional[navigation.GoalThrottle] = None
        self._stopped = False

    def enter(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        config = userdata.config
        self._throttle = navigation.GoalThrottle(config.goal_min_displacement,
                                                 config.goal_min_period)
        self._stopped = False
        return self._track(userdata, observation, now) if observation.alpha else []

    def execute(self, userdata: UserData, observation: Observation, now: float) -> StepResult:
        if observation.gesture == WAIT:
            return Outcome("wait", "wait gesture"), [CancelGoal(), Stop()]
        if not observation.alpha:
            return Outcome("lost", "no valid target position (expired)"), [CancelGoal(), Stop()]
        return None, self._track(userdata, observation, now)

    def _track(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        robot, target = observation.robot_pose, observation.target
        if robot is None:
            return []
        config = userdata.config
        # a reconfigured throttle (dynamic_reconfigure) applies from this step on
        self._throttle.min_displacement = config.goal_min_displacement
        self._throttle.min_period = config.goal_min_period
        gap = navigation.distance(robot, target)
        if navigation.inside_safety_circle(robot, target, config.d_safe):
            if self._stopped:
                return []
            self._stopped = True
            self._throttle.reset()
            LOG.info("Follow: target inside the safety circle (%.2f m <= d_safe %.2f m): "
                     "goal cancelled, robot stopped", gap, config.d_safe)
            return [CancelGoal(), Stop()]
        if self._stopped:
            LOG.info("Follow: target left the safety circle (%.2f m): following again", gap)
            self._stopped = False
        if not self._throttle.due(target, now):
            return []
        self._throttle.sent(target, now)
        return [SendGoal(*navigation.standoff_goal(robot, target, config.follow_distance))]


class Search(State):
    """Rotates in place toward the last seen side, step by step, at most one full turn."""

    outcomes = ("found", "wait", "give_up")

    def __init__(self) -> None:
        self._plan: List[float] = []
        self._index = 0
        self._step_time = 0.0
        self._start_yaw: Optional[float] = None

    def enter(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        robot, last = observation.robot_pose, userdata.last_target
        bearing = navigation.relative_bearing(robot, last) if robot and last else None
        self._plan = navigation.search_rotation_plan(bearing, userdata.config.search_step_angle)
        self._start_yaw = robot[2] if robot else None
        self._index = -1
        LOG.info("Search: %d rotation steps of %.0f deg to the %s (last bearing %s)",
                 len(self._plan), math.degrees(abs(self._plan[0])),
                 "left" if self._plan[0] > 0 else "right",
                 "unknown" if bearing is None else f"{math.degrees(bearing):.0f} deg")
        return [self._next_step(now)]

    def execute(self, userdata: UserData, observation: Observation, now: float) -> StepResult:
        if observation.gesture == WAIT:
            return Outcome("wait", "wait gesture"), [CancelGoal(), Stop()]
        if observation.alpha:
            return Outcome("found", "target re-identified"), [Stop()]
        if now - self._step_time < userdata.config.search_step_period:
            return None, []
        if self._index + 1 >= len(self._plan):
            return Outcome("give_up", "full turn without the target"), [CancelGoal(), Stop()]
        return None, [self._next_step(now)]

    def _next_step(self, now: float) -> Rotate:
        self._index += 1
        self._step_time = now
        angle = self._plan[self._index]
        yaw = None
        if self._start_yaw is not None:
            yaw = wrap_angle(self._start_yaw + sum(self._plan[:self._index + 1]))
        return Rotate(angle, yaw)


class Wait(State):
    """Stopped by a ``wait`` gesture until a ``follow`` gesture."""

    outcomes = ("follow",)

    def execute(self, userdata: UserData, observation: Observation, now: float) -> StepResult:
        if observation.gesture == FOLLOW:
            return Outcome("follow", "follow gesture"), []
        return None, []


class StateMachine:
    """A SMACH-like container: named states, a (state, outcome) -> state table, one current state.

    The constructor checks that every declared outcome has a transition to a known state.
    """

    def __init__(self, states: Mapping[str, State], transitions: Mapping[Tuple[str, str], str], initial: str,
                 userdata: UserData) -> None:
        if initial not in states:
            raise ValueError(f"initial state {initial!r} is not in states {sorted(states)}")
        for name, state in states.items():
            for outcome in state.outcomes:
                target = transitions.get((name, outcome))
                if target not in states:
                    raise ValueError(f"transitions: outcome {outcome!r} of state {name!r} leads to "
                                     f"{target!r}, not a state")
        self.states = dict(states)
        self.transitions = dict(transitions)
        self.userdata = userdata
        self.current = initial

    def step(self, observation: Observation, now: float) -> List[Action]:
        """Run the current state once on ``observation`` at ``now``; returns the actions."""
        if observation.alpha:
            self.userdata.last_target = tuple(observation.target)
        state = self.states[self.current]
        outcome, actions = state.execute(self.userdata, observation, now)
        if outcome is None:
            return list(actions)
        if outcome.label not in state.outcomes:
            raise RuntimeError(f"state {self.current!r} returned undeclared outcome {outcome.label!r}")
        following = self.transitions[(self.current, outcome.label)]
        LOG.info("%s -> %s on %s: %s", self.current, following, outcome.label, outcome.cause)
        self.current = following
        return list(actions) + self.states[following].enter(self.userdata, observation, now)


TRANSITIONS: Dict[Tuple[str, str], str] = {
    ("Steady", "follow"): "Follow",
    ("Follow", "wait"): "Wait",
    ("Follow", "lost"): "Search",
    ("Search", "wait"): "Wait",
    ("Search", "found"): "Follow",
    ("Search", "give_up"): "Steady",
    ("Wait", "follow"): "Follow",
}


class FollowerStateMachine(StateMachine):
    """The paper's follower machine (see the module docstring), starting in Steady."""

    def __init__(self, config: FollowerConfig) -> None:
        if not isinstance(config, FollowerConfig):
            raise ValueError(f"config must be a FollowerConfig, got {config!r}")
        super().__init__({"Steady": Steady(), "Follow": Follow(), "Search": Search(),
                          "Wait": Wait()},
                         TRANSITIONS, "Steady", UserData(config))
