"""The follower's decision making: the Steady / Follow / Search / Wait state machine (paper Fig.).

ROS-free and pure: :meth:`StateMachine.step` takes an :class:`Observation` and the time ``now``
(seconds, injected) and returns the actions to carry out (:class:`SendGoal`, :class:`CancelGoal`,
:class:`Rotate`, :class:`Stop`); the ROS node executes them. SMACH-style
(:mod:`followme.core.follower.machine`): each state is a small class with declared outcomes (Steady
and Wait are two :class:`Stopped`), and a container maps (state, outcome) to the next state; Search
is itself a container of sub-steps (:mod:`followme.core.follower.search_states`).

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
    Follow  not alpha (expired)         lost      Search  CancelGoal, Stop (Search on entry, below)
    Follow  alpha and beta              -         Follow  CancelGoal, Stop, once on entering circle
    Follow  alpha and not beta          -         Follow  SendGoal(stand-off point), when throttled
                                                          goal is due (at once after a stop); with a
                                                          map, a point in a wall or furniture moves
                                                          to the nearest free one seeing the target
    Follow  gamma = follow              -         Follow  - (already following)
    Search  gamma = wait                wait      Wait    CancelGoal, Stop
    Search  alpha                       found     Follow  CancelGoal, Stop (Follow on entry:
                                                          SendGoal)
    Search  sweep's full turn done      give_up   Steady  CancelGoal, Stop
    Search  otherwise                   -         Search  the sub-step's (below)
    Wait    gamma = follow              follow    Follow  (Follow on entry: goal if alpha)
    Wait    anything else               -         Wait    -

Search's sub-steps (a nested container entered at LastSeen; a sub-step with nothing to do
declines on entry and the next row applies in the same step; without a map or with
``moving_search`` off both moving steps decline, which is the paper's in-place search)::

    sub-step  event                                  outcome  next     actions
    --------  -------------------------------------  -------  -------  ---------------------------
    LastSeen  on entry: a free pose near the last    -        -        SendGoal(there, facing the
              seen spot, d_safe from people                            prediction)
    LastSeen  declined (no map / pose / last seen,   skip     Glance   -
              already there, nothing free,
              perception silent)
    LastSeen  robot within tolerance of the goal     arrived  Glance   -
    LastSeen  goal timeout, search time used up or   skip     Glance   CancelGoal
              perception silent (no target_status)
    LastSeen  a person within d_safe of the goal     -        -        SendGoal(re-planned goal)
              (no other goal: skip)                                    (or CancelGoal, skip)
    Glance    on entry: a laser person within the    -        -        Rotate(to it)
              target's reach of the last sighting,
              out of the camera's view
    Glance    look time (+ the turn's time) passed   done     Glance   - (it: glanced at)
    Glance    declined (no such laser person, no     skip     Lookout  -
              laser, 3 glances done, silent)
    Lookout   on entry: the nearest pose with line   -        -        SendGoal(there, facing the
              of sight to the prediction at arrival                    prediction)
    Lookout   declined (as LastSeen; prediction in   skip     Hidden   -
              view already or too uncertain)
    Lookout   arrived / timeout / people             as LastSeen, next Look on arrived, else Hidden
    Look      on entry                               -        -        Rotate(to the prediction)
    Look      look time (+ the turn's time) passed   done     Hidden   -
    Hidden    on entry: the nearest pose that sees   -        -        SendGoal(there, facing those
              at least half the best (walk-weighted)                   places)
              of the places the target can have
              walked to since, hidden from the robot
    Hidden    declined (as LastSeen; nothing hidden  skip     Sweep    -
              within reach, or 3 look-outs done)
    Hidden    arrived / timeout / people             as LastSeen, next GlanceHidden on arrived,
                                                     else Sweep
    GlanceHidden  as Glance (the same 3 turns in all), then Peek
    Peek      on entry, then each look time          -        -        Rotate(across those places,
                                                                       one view per ~0.9 rad)
    Peek      the last view's look time passed       done     Hidden   - (those places: looked at)
    Sweep     on entry                               -        -        Rotate(first step toward the
                                                                       prediction (moving search) /
                                                                       the last estimate's bearing)
    Sweep     step period elapsed, steps left        -        -        Rotate(next step)
    Sweep     step period elapsed, full turn done    done     (Search give_up)  CancelGoal, Stop

Choices beyond the paper: ``wait`` during a Search stops the search and waits (an explicit
command wins over searching); ``follow`` in Follow or Search changes nothing (the target's own
alpha ends a search); a target inside the safety circle stops the robot but keeps Follow, and
the goal is re-sent as soon as the target leaves the circle. A robot pose that is unknown (no tf)
makes Follow send nothing. Re-confirmation is alpha, i.e. a re-identification: a person seen at
the predicted position is never taken for the target on position alone.
"""
import logging
from typing import Dict, List, Optional, Tuple

from followme.core.follower import navigation, search
from followme.core.follower.interface import (
    FOLLOW,
    WAIT,
    Action,
    CancelGoal,
    FollowerConfig,
    Observation,
    SendGoal,
    Stop,
    UserData,
)
from followme.core.follower.machine import Outcome, State, StateMachine, StepResult
from followme.core.follower.occupancy import OccupancyGrid
from followme.core.follower.prediction import TargetPredictor
from followme.core.follower.search_states import Search

LOG = logging.getLogger(__name__)


class Stopped(State):
    """Stopped until a ``follow`` gesture: the machine's Steady (at the start and after a search
    given up) and its Wait (after a ``wait`` gesture) are two instances under their two names."""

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
        goal = navigation.standoff_goal(robot, target, config.follow_distance)
        # a stand-off point in a wall or furniture: the nearest free one
        if userdata.grid is not None:
            goal = search.free_standoff(userdata.grid, goal, target, config.d_safe,
                                        config.search_clearance, people=observation.people) or goal
        return [SendGoal(*goal)]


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
    """The paper's follower machine (see the module docstring), starting in Steady.

    :meth:`step` also feeds the last seen spot and the target's motion prediction
    (``userdata.predictor``) with every re-identified position (the observation's ``sighting``
    when it reports sightings, else every alpha position); :meth:`set_map` gives the moving search
    its map (None: in place only).
    """

    def __init__(self, config: FollowerConfig) -> None:
        if not isinstance(config, FollowerConfig):
            raise ValueError(f"config must be a FollowerConfig, got {config!r}")
        predictor = TargetPredictor(keep=config.prediction_keep, horizon=config.prediction_horizon)
        super().__init__({"Steady": Stopped(), "Follow": Follow(), "Search": Search(),
                          "Wait": Stopped()},
                         TRANSITIONS, "Steady", UserData(config, predictor=predictor))

    def set_map(self, grid: Optional[OccupancyGrid]) -> None:
        """Use ``grid`` for the moving search from the next search on
        (None: in-place search only)."""
        if grid is not None and not isinstance(grid, OccupancyGrid):
            raise ValueError(f"grid must be an OccupancyGrid or None, got {grid!r}")
        self.userdata.grid = grid

    @property
    def substate(self) -> Optional[str]:
        """The running sub-step of a container state (e.g. Search's ``Lookout``), else None."""
        return getattr(self.states[self.current], "current", None)

    def step(self, observation: Observation, now: float) -> List[Action]:
        """Run the current state once on ``observation`` at ``now``; returns the actions."""
        if observation.alpha:
            self.userdata.last_estimate = (float(observation.target[0]),
                                           float(observation.target[1]))
        if observation.sightings:
            if observation.sighting is not None:
                self._seen(observation.sighting[:2], observation.sighting[2])
        elif observation.alpha:
            self._seen(observation.target,
                       now if observation.target_stamp is None else observation.target_stamp)
        return self.run(observation, now)

    def _seen(self, position, stamp: float) -> None:
        """The target was seen at ``position`` at ``stamp``: the last seen spot and the prediction
        (an older or repeated stamp changes nothing)."""
        if self.userdata.last_seen_time is not None and stamp <= self.userdata.last_seen_time:
            return
        self.userdata.last_target = (float(position[0]), float(position[1]))
        self.userdata.last_seen_time = float(stamp)
        self.userdata.predictor.update(self.userdata.last_target, stamp)
