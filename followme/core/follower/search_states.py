"""The Search state: a nested container of sub-steps that go where the target was going.

Sub-states (table in :data:`SEARCH_TRANSITIONS`, documented in :mod:`followme.core.follower.fsm`):
``LastSeen`` (a goal at the last seen position), ``Glance`` (turn the camera to a person the laser
tracks near the last sighting and out of the camera's view, then the next, at most ``GLANCES`` per
search; again as ``GlanceHidden`` on arriving at each Hidden look-out, before its Peek), ``Lookout``
(a goal with line of sight to the predicted position), ``Look`` (turn to the prediction and watch),
``Hidden`` (the prediction was wrong: a goal that sees most of the places within the target's reach
hidden from the robot, e.g. behind the furniture it went round or back on the robot's side, not
looked at yet), ``Peek`` (turn to those places and watch; then the next ``Hidden``, at most
``HIDDEN_LOOKOUTS``), ``Sweep`` (the in-place turn, at most one full turn). The moving sub-steps
need a map and ``moving_search``; without either they decline at once (:meth:`State.skip`) and the
search is today's in-place sweep, on the same step. What the camera sees (the Glance's in-view test,
the Peek's view spacing, the look-outs' distance to what they look at) is ``FollowerConfig.camera``,
a :class:`followme.core.camera_view.CameraView`. The container itself checks first, on every step,
for a ``wait`` gesture and for the target's re-identification (alpha): either ends the search at
once and cancels any search goal.
"""
import logging
import math
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

from followme.core.checks import wrap_angle
from followme.core.follower import navigation, search
from followme.core.follower.interface import (
    WAIT,
    Action,
    CancelGoal,
    Observation,
    Rotate,
    SendGoal,
    Stop,
    UserData,
)
from followme.core.follower.machine import Container, Outcome, State, StepResult
from followme.core.follower.prediction import MotionPrediction

LOG = logging.getLogger("followme.core.follower.fsm")
ANGLE_TOLERANCE = 0.05     # rad: a look turn smaller than this is not sent
WALK_SPEED = 1.0           # m/s: the target's reach grows at least this fast (a brisk walk)
HIDDEN_LOOKOUTS = 3        # look-outs over hidden places per search at most
GLANCES = 3                # laser people glanced at per search at most
# m: a laser person this near one glanced at is that one; the reach's slack
GLANCE_RADIUS = 0.5
SILENT = "perception silent (no fresh target_status): no drive on stale data"


@dataclass
class SearchContext:
    """Where and when the current search started (set by :class:`Search` on entry)."""

    start: Tuple[float, float] = (0.0, 0.0)
    start_time: float = 0.0
    looked: List[Tuple[float, float]] = field(default_factory=list)   # hidden places looked at
    places: Tuple[Tuple[float, float], ...] = ()    # those the current Hidden look-out is for
    lookouts: int = 0                               # Hidden look-outs so far
    # laser people glanced at or in view
    glanced: List[Tuple[float, float]] = field(default_factory=list)
    glances: int = 0                                # Glance turns so far


def _limits(userdata: UserData) -> search.SearchLimits:
    c = userdata.config
    return search.SearchLimits(d_safe=c.d_safe, clearance=c.search_clearance,
                               max_distance=c.search_max_distance, view_range=c.camera.range)


def _prediction(userdata: UserData, now: float) -> Optional[MotionPrediction]:
    return userdata.predictor.predict(now, userdata.grid)


def _reach(userdata: UserData, now: float) -> float:
    """How far (m) the target can have walked since its last sighting:
    at ``WALK_SPEED`` or its own speed."""
    prediction = _prediction(userdata, now)
    speed = max(WALK_SPEED, prediction.speed if prediction is not None else 0.0)
    return speed * max(0.0, now - userdata.last_seen_time)


class GoTo(State):
    """Drives to one search goal: ``arrived`` within the tolerance, ``skip`` when there is no goal,
    its time is up, or the goal can no longer keep d_safe from the people."""

    outcomes = ("arrived", "skip")
    what = "goal"

    def __init__(self, context: SearchContext) -> None:
        self.context = context
        self.goal: Optional[Tuple[float, float, float]] = None
        self._sent_time = 0.0

    def plan(self, userdata: UserData, observation: Observation,
             now: float) -> Tuple[Optional[tuple], str]:
        """``(goal, reason)``: the goal pose, or None and why there is none."""
        raise NotImplementedError

    def _unavailable(self, userdata: UserData, observation: Observation,
                     now: float) -> Optional[str]:
        config = userdata.config
        if not config.moving_search:
            return "moving search off"
        if userdata.grid is None:
            return "no map"
        if observation.robot_pose is None:
            return "no robot pose"
        if not observation.perceiving:
            return SILENT
        if now - self.context.start_time >= config.search_max_time:
            return "search time used up"
        return None

    def skip(self, userdata: UserData, observation: Observation, now: float) -> Optional[Outcome]:
        reason = self._unavailable(userdata, observation, now)
        if reason is None:
            self.goal, reason = self.plan(userdata, observation, now)
            if self.goal is not None:
                return None
        return Outcome("skip", reason)

    def enter(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        self._sent_time = now
        LOG.info("Search/%s: goal (%.2f, %.2f, yaw %.0f deg)", type(self).__name__, self.goal[0],
                 self.goal[1], math.degrees(self.goal[2]))
        return [SendGoal(*self.goal)]

    def execute(self, userdata: UserData, observation: Observation, now: float) -> StepResult:
        config = userdata.config
        if search.reached(observation.robot_pose, self.goal, config.search_goal_tolerance):
            return Outcome("arrived", f"{self.what} reached"), []
        if now - self._sent_time >= config.search_goal_timeout:
            return (Outcome("skip",
                            f"{self.what} not reached in {config.search_goal_timeout:.1f} s"),
                    [CancelGoal()])
        if now - self.context.start_time >= config.search_max_time:
            return Outcome("skip", "search time used up"), [CancelGoal()]
        if not observation.perceiving:
            return Outcome("skip", SILENT), [CancelGoal()]
        if not search.clear_of_people(self.goal[:2], observation.everyone, config.d_safe):
            goal, reason = (self.plan(userdata, observation, now)
                            if observation.robot_pose is not None else (None, "no robot pose"))
            if goal is None:
                return (Outcome("skip", f"a person within d_safe of the {self.what}, {reason}"),
                        [CancelGoal()])
            self.goal = goal
            LOG.info("Search/%s: a person came within d_safe of the goal: new goal (%.2f, %.2f)",
                     type(self).__name__, goal[0], goal[1])
            return None, [SendGoal(*goal)]
        return None, []


class LastSeen(GoTo):
    """Goes to where the target was last seen, facing where it is predicted to be."""

    what = "last seen position"

    def plan(self, userdata, observation, now):
        last, robot = userdata.last_target, observation.robot_pose
        if last is None:
            return None, "the target was never seen"
        if navigation.distance(robot, last) <= userdata.config.search_goal_tolerance:
            return None, "already at the last seen position"
        # face where the target is predicted to be when the robot gets there
        prediction = _prediction(userdata, now + navigation.distance(robot, last)
                                 / userdata.config.search_speed)
        facing = (None if prediction is None or prediction.position == tuple(last)
                  else prediction.position)
        goal = search.last_seen_goal(userdata.grid, last, facing, robot, self.context.start,
                                     _limits(userdata), observation.everyone)
        return goal, "no free pose near the last seen position (walls, people or distance)"


class Lookout(GoTo):
    """Goes to the nearest pose with line of sight to the predicted position (at arrival time)."""

    what = "look-out"

    def plan(self, userdata, observation, now):
        config, robot = userdata.config, observation.robot_pose
        prediction = _prediction(userdata, now)
        if prediction is None:
            return None, "no prediction of the target"
        # how well the target is known now decides whether a look-out is worth it ...
        if prediction.std > config.search_max_uncertainty:
            return None, f"prediction too uncertain ({prediction.std:.1f} m std)"
        # ... and the look-out is for when the robot could be there: the distance to the
        # prediction at speed
        eta = navigation.distance(robot, prediction.position) / config.search_speed
        prediction = _prediction(userdata, now + eta) or prediction
        goal = search.lookout_goal(userdata.grid, prediction, robot, self.context.start,
                                   _limits(userdata), observation.everyone)
        return goal, "no look-out pose (the prediction is in view, or none is free and near enough)"


class Hidden(GoTo):
    """Goes to the pose that sees most of the places where the target could be hidden from the robot
    now (within its reach of the last seen spot: :func:`search.hidden_lookout`), facing them."""

    what = "look-out over the hidden places"

    def plan(self, userdata, observation, now):
        last, seen_at = userdata.last_target, userdata.last_seen_time
        if last is None or seen_at is None:
            return None, "the target was never seen"
        if self.context.lookouts >= HIDDEN_LOOKOUTS:
            return None, f"{HIDDEN_LOOKOUTS} look-outs over hidden places done"
        limits = _limits(userdata)
        reach = min(_reach(userdata, now), 2 * limits.view_range)
        found = search.hidden_lookout(userdata.grid, last, reach, observation.robot_pose,
                                      self.context.start, limits, observation.everyone,
                                      self.context.looked)
        if found is not None:
            self.context.places = tuple(map(tuple, found[1]))
            return found[0], ""
        return None, (f"no place within {reach:.1f} m of the last sighting both hidden from the "
                      "robot and in view of a free pose")


    def enter(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        self.context.lookouts += 1
        return super().enter(userdata, observation, now)


class Look(State):
    """At the look-out: turns to the predicted position and watches for ``search_look_time``."""

    outcomes = ("done",)
    what = "the prediction"

    def __init__(self) -> None:
        self._until = 0.0

    def focus(self, userdata: UserData, now: float) -> Optional[Tuple[float, float]]:
        """The point to turn to (None: none)."""
        prediction = _prediction(userdata, now)
        return None if prediction is None else prediction.position

    def enter(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        config, robot = userdata.config, observation.robot_pose
        focus = self.focus(userdata, now)
        turn = 0.0
        actions: List[Action] = []
        if robot is not None and focus is not None and navigation.distance(robot, focus) > 0:
            turn = navigation.relative_bearing(robot, focus)
            if abs(turn) > ANGLE_TOLERANCE:
                actions.append(Rotate(turn, wrap_angle(robot[2] + turn)))
        # the turn takes about a step period per step angle
        self._until = (now + config.search_look_time
                       + config.search_step_period * abs(turn) / config.search_step_angle)
        return actions

    def execute(self, userdata: UserData, observation: Observation, now: float) -> StepResult:
        if now >= self._until:
            return Outcome("done", f"looked toward {self.what}"), []
        return None, []


class Glance(Look):
    """Turns the camera to the person the laser tracks nearest to the last sighting, within the
    target's reach of it (walking speed times the time since), that the camera does not see now
    (``config.camera``'s :meth:`~followme.core.camera_view.CameraView.sees` false: outside half
    its field of view or beyond its range; or, with a map, out of line of sight) and that was
    neither glanced at nor in the camera's view during this search, and watches for
    ``search_look_time``: the camera re-identifies the target there or it was someone else.
    ``skip`` when there is none (no laser), after ``GLANCES``, or while perception is silent."""

    outcomes = ("done", "skip")
    what = "a laser person"

    def __init__(self, context: SearchContext, name: str = "Glance") -> None:
        super().__init__()
        self.context, self.name = context, name
        self._focus: Optional[Tuple[float, float]] = None

    def candidate(self, userdata: UserData, observation: Observation,
                  now: float) -> Optional[Tuple[float, float]]:
        """The laser person to turn to now, or None."""
        last, seen_at, robot = userdata.last_target, userdata.last_seen_time, observation.robot_pose
        if last is None or seen_at is None or robot is None or self.context.glances >= GLANCES:
            return None
        reach = _reach(userdata, now)
        options = []
        for person in observation.candidates:
            if math.dist(person, last) > reach + GLANCE_RADIUS or \
                    any(math.dist(person, g) <= GLANCE_RADIUS for g in self.context.glanced):
                continue
            if self._in_view(userdata, robot, person):
                # the camera has it in view: no turn for it
                self.context.glanced.append(tuple(person))
            else:
                options.append(tuple(person))
        return min(options, key=lambda c: math.dist(c, last)) if options else None

    @staticmethod
    def _in_view(userdata: UserData, robot, person) -> bool:
        grid = userdata.grid
        return (userdata.config.camera.sees(robot, person)
                and (grid is None or grid.line_of_sight(robot[:2], person)))

    def skip(self, userdata: UserData, observation: Observation, now: float) -> Optional[Outcome]:
        if not userdata.config.moving_search:
            return Outcome("skip", "moving search off")
        if not observation.perceiving:
            return Outcome("skip", SILENT)
        self._focus = self.candidate(userdata, observation, now)
        if self._focus is None:
            return Outcome("skip",
                           "no laser person near the last sighting out of the camera's view")
        return None

    def focus(self, userdata: UserData, now: float) -> Optional[Tuple[float, float]]:
        return self._focus

    def enter(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        self.context.glanced.append(self._focus)
        self.context.glances += 1
        LOG.info("Search/%s: turning to a laser person at (%.2f, %.2f), %.1f m from the last "
                 "sighting", self.name, self._focus[0], self._focus[1],
                 math.dist(self._focus, userdata.last_target))
        return super().enter(userdata, observation, now)


class Peek(State):
    """At a Hidden look-out: looks across the hidden places it was chosen for -- one view at their
    centre, or views the camera's field of view (``config.camera.fov``) apart from one edge of
    their bearings to the other when they span more -- watching ``search_look_time`` at each, and
    counts them as looked at (the next Hidden look-out is for others)."""

    outcomes = ("done",)

    def __init__(self, context: SearchContext) -> None:
        self.context = context
        self._views: List[float] = []
        self._until = 0.0

    def enter(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        places, robot = self.context.places, observation.robot_pose
        view = userdata.config.camera.fov
        self.context.looked.extend(places)
        self.context.places = ()
        self._views = []
        if robot is not None and places:
            bearings = [math.atan2(p[1] - robot[1], p[0] - robot[0]) for p in places]
            centre = math.atan2(sum(math.sin(b) for b in bearings),
                                sum(math.cos(b) for b in bearings))
            offsets = [wrap_angle(b - centre) for b in bearings]
            lo, hi = min(offsets), max(offsets)
            count = max(1, math.ceil((hi - lo) / view))
            if count == 1:
                self._views = [centre]
            else:
                first, last = lo + view / 2, hi - view / 2
                self._views = [wrap_angle(centre + first + (last - first) * i / (count - 1))
                               for i in range(count)]
                if (abs(wrap_angle(self._views[-1] - robot[2]))
                        < abs(wrap_angle(self._views[0] - robot[2]))):
                    self._views.reverse()  # start at the edge nearer to where the robot faces
        return self._next(userdata, robot, now)

    def _next(self, userdata: UserData, robot, now: float) -> List[Action]:
        config = userdata.config
        if not self._views or robot is None:
            self._until = now + config.search_look_time
            self._views = []
            return []
        yaw = self._views.pop(0)
        turn = wrap_angle(yaw - robot[2])
        self._until = (now + config.search_look_time
                       + config.search_step_period * abs(turn) / config.search_step_angle)
        return [Rotate(turn, yaw)] if abs(turn) > ANGLE_TOLERANCE else []

    def execute(self, userdata: UserData, observation: Observation, now: float) -> StepResult:
        if now < self._until:
            return None, []
        if not self._views:
            return Outcome("done", "looked across the hidden places"), []
        return None, self._next(userdata, observation.robot_pose, now)


class Sweep(State):
    """Rotates in place toward the last seen side (or the prediction, after a moving search), step
    by step, at most one full turn (today's search, :func:`navigation.search_rotation_plan`)."""

    outcomes = ("done",)

    def __init__(self) -> None:
        self._plan: List[float] = []
        self._index = 0
        self._step_time = 0.0
        self._start_yaw: Optional[float] = None

    def enter(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        # the in-place search turns toward the last estimate (the paper's last bearing: its motion
        # carries on in perception's extrapolation), the moving one toward the prediction
        robot, focus = observation.robot_pose, userdata.last_estimate or userdata.last_target
        if userdata.grid is not None and userdata.config.moving_search:
            prediction = _prediction(userdata, now)
            focus = prediction.position if prediction is not None else focus
        bearing = None
        if robot and focus and navigation.distance(robot, focus) > 0:
            bearing = navigation.relative_bearing(robot, focus)
        self._plan = navigation.search_rotation_plan(bearing, userdata.config.search_step_angle)
        self._start_yaw = robot[2] if robot else None
        self._index = -1
        LOG.info("Search: %d rotation steps of %.0f deg to the %s (last bearing %s)",
                 len(self._plan), math.degrees(abs(self._plan[0])),
                 "left" if self._plan[0] > 0 else "right",
                 "unknown" if bearing is None else f"{math.degrees(bearing):.0f} deg")
        return [self._next_step(now)]

    def execute(self, userdata: UserData, observation: Observation, now: float) -> StepResult:
        if now - self._step_time < userdata.config.search_step_period:
            return None, []
        if self._index + 1 >= len(self._plan):
            return Outcome("done", "full turn without the target"), [CancelGoal(), Stop()]
        return None, [self._next_step(now)]

    def _next_step(self, now: float) -> Rotate:
        self._index += 1
        self._step_time = now
        angle = self._plan[self._index]
        yaw = None
        if self._start_yaw is not None:
            yaw = wrap_angle(self._start_yaw + sum(self._plan[:self._index + 1]))
        return Rotate(angle, yaw)


SEARCH_TRANSITIONS = {
    ("LastSeen", "arrived"): "Glance",
    ("LastSeen", "skip"): "Glance",
    ("Glance", "done"): "Glance",
    ("Glance", "skip"): "Lookout",
    ("Lookout", "arrived"): "Look",
    ("Lookout", "skip"): "Hidden",
    ("Look", "done"): "Hidden",
    ("Hidden", "arrived"): "GlanceHidden",
    ("GlanceHidden", "done"): "GlanceHidden",
    ("GlanceHidden", "skip"): "Peek",
    ("Peek", "done"): "Hidden",
    ("Hidden", "skip"): "Sweep",
    ("Sweep", "done"): "give_up",
}


class Search(Container):
    """The search container: ``found`` (re-identified) or ``wait`` (gesture) at any step, cancelling
    the search goal; ``give_up`` after the sweep's full turn."""

    def __init__(self) -> None:
        self.context = SearchContext()
        super().__init__("Search", {"LastSeen": LastSeen(self.context),
                                    "Glance": Glance(self.context),
                                    "Lookout": Lookout(self.context),
                                    "Look": Look(), "Hidden": Hidden(self.context),
                                    "GlanceHidden": Glance(self.context, "GlanceHidden"),
                                    "Peek": Peek(self.context),
                                    "Sweep": Sweep()},
                         SEARCH_TRANSITIONS, "LastSeen", ("found", "wait", "give_up"))

    def enter(self, userdata: UserData, observation: Observation, now: float) -> List[Action]:
        robot = observation.robot_pose
        self.context.start = (robot[0], robot[1]) if robot is not None else (0.0, 0.0)
        self.context.start_time = now
        self.context.looked, self.context.places, self.context.lookouts = [], (), 0
        self.context.glanced, self.context.glances = [], 0
        return super().enter(userdata, observation, now)

    def execute(self, userdata: UserData, observation: Observation, now: float) -> StepResult:
        if observation.gesture == WAIT:
            self.current = None
            return Outcome("wait", "wait gesture"), [CancelGoal(), Stop()]
        if observation.alpha:
            self.current = None
            return Outcome("found", "target re-identified"), [CancelGoal(), Stop()]
        return super().execute(userdata, observation, now)
