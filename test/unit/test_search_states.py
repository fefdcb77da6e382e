"""Search's sub-steps (followme.core.follower.search_states) edge by edge: a fake clock, a real map.

The map is the L corridor of test_search_prediction: corridor A along x (y 0..1.6), corridor B up
from its end (x 4.4..6). The target walks along A at 1 m/s and is lost at (4.0, 0.8): its
prediction turns up corridor B, out of sight from corridor A's start.
"""
import dataclasses
import logging
import math

import pytest
from test_search_prediction import l_corridor

from followme.core.camera_view import CameraView
from followme.core.follower import fsm, interface, search_states
from followme.core.follower.interface import CancelGoal, Observation, Rotate, SendGoal, Stop
from followme.core.follower.search_states import SEARCH_TRANSITIONS

CONFIG = interface.FollowerConfig(d_safe=1.0, follow_distance=1.5, search_step_angle=math.pi / 2,
                                  search_step_period=1.0, search_goal_timeout=10.0,
                                  search_max_time=30.0, search_look_time=1.0,
                                  search_goal_tolerance=0.3)
ROBOT = (1.0, 0.8, 0.0)
LOGGER = "followme.core.follower.fsm"
#: the edges the two runs below take: together, every row of SEARCH_TRANSITIONS
MOVING_RUN_EDGES = {("LastSeen", "arrived"), ("Glance", "skip"), ("Lookout", "arrived"),
                    ("Look", "done"), ("Hidden", "arrived"), ("GlanceHidden", "skip"),
                    ("Peek", "done"), ("Hidden", "skip"), ("Sweep", "done")}
NO_MAP_RUN_EDGES = {("LastSeen", "skip"), ("Glance", "skip"), ("Lookout", "skip"),
                    ("Hidden", "skip")}
GLANCE_RUN_EDGES = {("LastSeen", "arrived"), ("Glance", "done"), ("Glance", "skip")}
GLANCE_HIDDEN_EDGES = {("Hidden", "arrived"), ("GlanceHidden", "done"), ("GlanceHidden", "skip")}


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def tick(self, dt=0.1):
        self.now += dt
        return self.now


@pytest.fixture
def clock():
    return FakeClock()


def machine_for(config=CONFIG, grid=True):
    machine = fsm.FollowerStateMachine(config)
    machine.set_map(l_corridor() if grid else None)
    return machine


def unseen(robot=ROBOT, people=(), gesture=None, candidates=()):
    return Observation(target=(4.0, 0.8), target_valid=False, robot_pose=robot,
                       people=tuple(people), gesture=gesture, candidates=tuple(candidates))


def follow_and_lose(machine, clock, robot=ROBOT):
    """Follow the target walking (2, 0.8) -> (4, 0.8) at 1 m/s; 2 s without it, lost:
    that step's actions."""
    machine.step(Observation(target=(2.0, 0.8), target_valid=True, robot_pose=robot,
                             gesture="follow", target_stamp=clock.now), clock.tick())
    for i in range(1, 21):
        t = clock.tick()
        machine.step(Observation(target=(2.0 + 0.1 * i, 0.8), target_valid=True, robot_pose=robot,
                                 target_stamp=t), t)
    assert machine.current == "Follow"
    return machine.step(unseen(robot), clock.tick(2.0))


def edges(caplog):
    """The (sub-step, outcome) edges logged, e.g. "Search/LastSeen -> Glance on skip: no map"."""
    found = set()
    for message in caplog.messages:
        if message.startswith("Search/") and " -> " in message:
            name, rest = message[len("Search/"):].split(" -> ", 1)
            found.add((name, rest.split(" on ", 1)[1].split(":", 1)[0]))
        elif message.startswith("Search -> Steady on give_up"):
            found.add(("Sweep", "done"))
    return found


def test_the_moving_search_goes_to_the_last_seen_spot_then_a_lookout_then_looks_and_sweeps(
        clock, caplog):
    machine = machine_for()
    with caplog.at_level(logging.INFO, logger=LOGGER):
        actions = follow_and_lose(machine, clock)
        assert machine.current == "Search" and machine.substate == "LastSeen"
        assert actions[:2] == [CancelGoal(), Stop()] and isinstance(actions[2], SendGoal)
        last_seen = actions[2]
        assert math.dist((last_seen.x, last_seen.y), (4.0, 0.8)) <= 0.15
        assert last_seen.yaw > 0.3                       # faces the prediction, up corridor B
        # on the way: nothing new
        assert machine.step(unseen((2.5, 0.8, 0.0)), clock.tick()) == []
        # arrived at the last seen spot: the look-out goal
        here = (last_seen.x, last_seen.y, last_seen.yaw)
        actions = machine.step(unseen(here), clock.tick())
        assert (machine.substate == "Lookout" and len(actions) == 1
                and isinstance(actions[0], SendGoal))
        lookout = actions[0]
        prediction = machine.userdata.predictor.predict(clock.now, machine.userdata.grid)
        assert machine.userdata.grid.line_of_sight((lookout.x, lookout.y), prediction.position) or \
            prediction.position[1] > 1.6
        assert (lookout.x, lookout.y) != pytest.approx((last_seen.x, last_seen.y), abs=0.3)
        # arrived at the look-out 4 s later, facing +x: turn to the prediction (now up corridor B)
        there = (lookout.x, lookout.y, 0.0)
        assert machine.step(unseen((lookout.x - 0.5, lookout.y, 0.0)), clock.tick(4.0)) == []
        actions = machine.step(unseen(there), clock.tick())
        assert machine.substate == "Look" and len(actions) == 1 and isinstance(actions[0], Rotate)
        prediction = machine.userdata.predictor.predict(clock.now, machine.userdata.grid)
        bearing = math.atan2(prediction.position[1] - there[1], prediction.position[0] - there[0])
        assert actions[0].yaw == pytest.approx(bearing, abs=1e-6)
        # looking: the look time plus the turn's time, then a look-out over the places
        # hidden from it
        looked = there[:2] + (bearing,)
        assert machine.step(unseen(looked), clock.tick(0.5)) == []
        actions = []
        for _ in range(40):
            actions = machine.step(unseen(looked), clock.tick(0.1))
            if machine.substate != "Look":
                break
        assert (machine.substate == "Hidden" and len(actions) == 1
                and isinstance(actions[0], SendGoal))
        lookouts = 0
        while machine.substate == "Hidden":   # each look-out: arrive, peek, the next one
            lookouts += 1
            goal = actions[-1]
            assert (isinstance(goal, SendGoal)
                    and machine.userdata.grid.clearance((goal.x, goal.y)) >= 0.3)
            actions = machine.step(unseen((goal.x, goal.y, goal.yaw)), clock.tick())
            assert machine.substate == "Peek"
            for _ in range(100):
                actions = machine.step(unseen((goal.x, goal.y, goal.yaw)), clock.tick(0.2))
                if machine.substate != "Peek":
                    break
        assert 1 <= lookouts <= search_states.HIDDEN_LOOKOUTS
        assert machine.substate == "Sweep" and isinstance(actions[-1], Rotate)
        looked = (goal.x, goal.y, goal.yaw)
        # the sweep: a full turn, then Steady
        for _ in range(100):
            actions = machine.step(unseen(looked), clock.tick(0.5))
            if machine.current != "Search":
                break
        assert machine.current == "Steady" and actions == [CancelGoal(), Stop()]
    assert edges(caplog) == MOVING_RUN_EDGES
    assert "Search -> Steady on give_up: full turn without the target" in caplog.text


def test_without_a_map_the_search_is_the_in_place_sweep_on_the_same_step(clock, caplog):
    machine = machine_for(grid=False)
    with caplog.at_level(logging.INFO, logger=LOGGER):
        actions = follow_and_lose(machine, clock)
    assert edges(caplog) == NO_MAP_RUN_EDGES
    assert machine.substate == "Sweep"
    assert (actions[:2] == [CancelGoal(), Stop()] and len(actions) == 3
            and isinstance(actions[2], Rotate))
    assert "Search/LastSeen -> Glance on skip: no map" in caplog.text
    assert "Search/Glance -> Lookout on skip: no laser person near the last sighting" in caplog.text
    assert "Search/Lookout -> Hidden on skip: no map" in caplog.text
    assert "Search/Hidden -> Sweep on skip: no map" in caplog.text


def test_moving_search_off_is_the_in_place_sweep_even_with_a_map(clock):
    machine = machine_for(dataclasses.replace(CONFIG, moving_search=False))
    actions = follow_and_lose(machine, clock)
    assert machine.substate == "Sweep" and isinstance(actions[-1], Rotate)


def test_no_robot_pose_sweeps_without_a_heading(clock):
    machine = machine_for()
    machine.step(Observation(target=(2.0, 0.8), target_valid=True, robot_pose=ROBOT,
                             gesture="follow"), clock.tick())
    actions = machine.step(unseen(robot=None), clock.tick())
    assert machine.substate == "Sweep" and actions[-1] == Rotate(math.pi / 2, None)


@pytest.mark.parametrize("substate_steps", [0, 1])
def test_re_identification_cancels_the_search_at_once(clock, caplog, substate_steps):
    machine = machine_for()
    actions = follow_and_lose(machine, clock)
    if substate_steps:
        goal = actions[-1]
        machine.step(unseen((goal.x, goal.y, goal.yaw)), clock.tick())
        assert machine.substate == "Lookout"
    with caplog.at_level(logging.INFO, logger=LOGGER):
        actions = machine.step(Observation(target=(5.0, 3.0), target_valid=True, robot_pose=ROBOT),
                               clock.tick())
    assert machine.current == "Follow" and machine.substate is None
    assert actions[:2] == [CancelGoal(), Stop()] and isinstance(actions[2], SendGoal)
    assert "Search -> Follow on found: target re-identified" in caplog.text


def test_a_position_alone_at_the_prediction_is_not_a_re_confirmation(clock):
    machine = machine_for()
    follow_and_lose(machine, clock)
    prediction = machine.userdata.predictor.predict(clock.now, machine.userdata.grid)
    observation = Observation(target=prediction.position, target_valid=False, robot_pose=ROBOT)
    machine.step(observation, clock.tick())
    assert machine.current == "Search"


def test_wait_during_the_moving_search_cancels_and_waits(clock):
    machine = machine_for()
    follow_and_lose(machine, clock)
    assert machine.step(unseen(gesture="wait"), clock.tick()) == [CancelGoal(), Stop()]
    assert machine.current == "Wait"


def test_a_goal_not_reached_in_time_is_cancelled_and_the_next_step_taken(clock, caplog):
    machine = machine_for(dataclasses.replace(CONFIG, search_goal_timeout=2.0,
                                              search_max_uncertainty=20.0))
    follow_and_lose(machine, clock)
    with caplog.at_level(logging.INFO, logger=LOGGER):
        assert machine.step(unseen(), clock.tick(1.9)) == []
        actions = machine.step(unseen(), clock.tick(0.1))
    assert machine.substate == "Lookout"
    assert actions[0] == CancelGoal() and isinstance(actions[1], SendGoal)
    assert ("Search/LastSeen -> Glance on skip: last seen position not reached in 2.0 s"
            in caplog.text)
    # ... and a prediction grown too uncertain gives no look-out: the sweep
    machine = machine_for(dataclasses.replace(CONFIG, search_goal_timeout=20.0))
    follow_and_lose(machine, clock)
    with caplog.at_level(logging.INFO, logger=LOGGER):
        actions = machine.step(unseen(), clock.tick(20.0))
    assert machine.substate in ("Hidden", "Sweep") and actions[0] == CancelGoal()
    assert "Search/Lookout -> Hidden on skip: prediction too uncertain" in caplog.text


def test_the_search_time_limit_ends_the_moving_part(clock, caplog):
    machine = machine_for(dataclasses.replace(CONFIG, search_max_time=3.0,
                                              search_goal_timeout=10.0))
    follow_and_lose(machine, clock)
    with caplog.at_level(logging.INFO, logger=LOGGER):
        actions = machine.step(unseen(), clock.tick(3.0))
    assert machine.substate == "Sweep"
    assert actions[0] == CancelGoal() and isinstance(actions[-1], Rotate)
    assert "Search/Lookout -> Hidden on skip: search time used up" in caplog.text
    assert "Search/Hidden -> Sweep on skip: search time used up" in caplog.text


def test_a_person_near_the_goal_moves_the_goal_away_from_them(clock, caplog):
    machine = machine_for()
    goal = follow_and_lose(machine, clock)[-1]
    person = (goal.x + 0.3, goal.y)
    with caplog.at_level(logging.INFO, logger=LOGGER):
        actions = machine.step(unseen(people=[person]), clock.tick())
    assert len(actions) == 1 and isinstance(actions[0], SendGoal)
    assert math.dist((actions[0].x, actions[0].y), person) > CONFIG.d_safe
    assert "a person came within d_safe of the goal" in caplog.text
    # the same person, still there: no new goal
    assert machine.step(unseen(people=[person]), clock.tick()) == []


def test_people_everywhere_near_the_goal_skip_it(clock, caplog):
    machine = machine_for()
    goal = follow_and_lose(machine, clock)[-1]
    crowd = [(goal.x + dx, goal.y + dy) for dx in (-0.9, 0.0, 0.9) for dy in (-0.6, 0.6)]
    with caplog.at_level(logging.INFO, logger=LOGGER):
        actions = machine.step(unseen(people=crowd), clock.tick())
    assert actions[0] == CancelGoal()
    assert machine.substate in ("Lookout", "Sweep")
    assert ("Search/LastSeen -> Glance on skip: a person within d_safe of the last seen position"
            in caplog.text)


def follow_a_standing_target(machine, clock, at):
    """'follow', then 2 s of a target seen standing still at ``at`` (the prediction stays there)."""
    machine.step(Observation(target=at, target_valid=True, robot_pose=ROBOT, gesture="follow",
                             target_stamp=clock.now), clock.tick())
    for _ in range(20):
        t = clock.tick()
        machine.step(Observation(target=at, target_valid=True, robot_pose=ROBOT, target_stamp=t), t)


def test_a_lost_target_in_view_of_the_last_seen_spot_skips_the_lookout(clock, caplog):
    machine = machine_for()
    # a target standing still at (4, 0.8): the prediction stays there, seen from anywhere
    # in corridor A
    follow_a_standing_target(machine, clock, (4.0, 0.8))
    with caplog.at_level(logging.INFO, logger=LOGGER):
        goal = machine.step(unseen(), clock.tick())[-1]
        machine.step(unseen((goal.x, goal.y, goal.yaw)), clock.tick())
    assert "Search/Lookout -> Hidden on skip: no look-out pose" in caplog.text
    assert machine.substate in ("Hidden", "Sweep")


def test_the_runs_take_every_search_edge():
    assert (MOVING_RUN_EDGES | NO_MAP_RUN_EDGES | GLANCE_RUN_EDGES | GLANCE_HIDDEN_EDGES
            == set(SEARCH_TRANSITIONS))


def test_glance_turns_to_laser_people_near_the_last_sighting_out_of_the_cameras_view_nearest_first(
        clock, caplog):
    machine = machine_for()
    goal = follow_and_lose(machine, clock)[-1]
    here = (goal.x, goal.y, goal.yaw)   # arrived at the last seen spot, facing corridor B
    # in the camera view
    ahead = (here[0] + 0.6 * math.cos(here[2]), here[1] + 0.6 * math.sin(here[2]))
    round_corner, behind, beyond_reach = (4.6, 2.5), (1.5, 0.8), (0.0, 0.8)
    people = (ahead, round_corner, behind, beyond_reach)
    turns = []
    with caplog.at_level(logging.INFO, logger=LOGGER):
        robot, actions = here, machine.step(unseen(here, candidates=people), clock.tick())
        for _ in range(60):
            for action in actions:
                if isinstance(action, Rotate):
                    turns.append(action.yaw)
                    robot = (robot[0], robot[1], action.yaw)   # the turn is done by the next step
            if machine.substate != "Glance":
                break
            actions = machine.step(unseen(robot, candidates=people), clock.tick(0.2))
    bearing = [math.atan2(p[1] - here[1], p[0] - here[0]) for p in (round_corner, behind)]
    # round the corner first (nearer the last sighting)
    assert turns == pytest.approx(bearing, abs=1e-6)
    assert machine.substate == "Lookout" and isinstance(actions[-1], SendGoal)
    context = machine.states["Search"].context
    # no turn to the one in view; the one beyond reach came in view behind the second as
    # the reach grew
    assert context.glances == 2 and context.glanced[:3] == [ahead, round_corner, behind]
    assert "Search/Glance: turning to a laser person at (4.60, 2.50)" in caplog.text
    assert "Search/Glance -> Glance on done: looked toward a laser person" in caplog.text
    assert edges(caplog) >= GLANCE_RUN_EDGES


def test_glance_declines_while_perception_is_silent_and_with_the_moving_search_off(clock, caplog):
    for config, observation in ((CONFIG, dataclasses.replace(unseen(), perceiving=False)),
                                (dataclasses.replace(CONFIG, moving_search=False), unseen())):
        machine = machine_for(config)
        follow_and_lose(machine, clock)
        glance = machine.states["Search"].states["Glance"]
        observation = dataclasses.replace(observation, candidates=((4.6, 2.5),))
        assert glance.skip(machine.userdata, observation, clock.tick()).label == "skip"


def test_a_hidden_lookout_is_cancelled_the_moment_the_target_is_re_identified(clock, caplog):
    # no look-out: Hidden next
    machine = machine_for(dataclasses.replace(CONFIG, search_max_uncertainty=0.01))
    goal = follow_and_lose(machine, clock)[-1]
    actions = machine.step(unseen((goal.x, goal.y, goal.yaw)), clock.tick(2.0))
    assert machine.substate == "Hidden" and isinstance(actions[-1], SendGoal)
    with caplog.at_level(logging.INFO, logger=LOGGER):
        actions = machine.step(Observation(target=(5.0, 3.0), target_valid=True, robot_pose=ROBOT),
                               clock.tick())
    assert machine.current == "Follow" and actions[:2] == [CancelGoal(), Stop()]


def test_hidden_skips_to_the_sweep_when_nothing_within_reach_is_hidden(clock, caplog):
    machine = machine_for()
    # the target stands still in corridor A, in view from everywhere there: nothing hidden
    # within its reach
    follow_a_standing_target(machine, clock, (2.0, 0.8))
    robot = ROBOT
    with caplog.at_level(logging.INFO, logger=LOGGER):
        # the robot is where each goal sends it at the next step
        for _ in range(20):
            for action in machine.step(unseen(robot), clock.tick(0.1)):
                if isinstance(action, SendGoal):
                    robot = (action.x, action.y, action.yaw)
            if machine.substate == "Sweep":
                break
    assert machine.substate == "Sweep"
    assert "Search/Hidden -> Sweep on skip: no place within" in caplog.text


def test_at_a_hidden_lookout_a_laser_person_found_on_the_way_is_glanced_at_before_the_peek(
        clock, caplog):
    # no look-out: Hidden next
    machine = machine_for(dataclasses.replace(CONFIG, search_max_uncertainty=0.01))
    goal = follow_and_lose(machine, clock)[-1]
    # nobody near the last sighting
    actions = machine.step(unseen((goal.x, goal.y, goal.yaw)), clock.tick(2.0))
    assert machine.substate == "Hidden" and isinstance(actions[-1], SendGoal)
    lookout = actions[-1]
    here = (lookout.x, lookout.y, lookout.yaw)
    # on the way the laser found someone behind the look-out (out of the camera's view)
    # within the reach
    person = (here[0] - 1.5 * math.cos(here[2]), here[1] - 1.5 * math.sin(here[2]))
    with caplog.at_level(logging.INFO, logger=LOGGER):
        actions = machine.step(unseen(here, candidates=[person]), clock.tick())
        assert (machine.substate == "GlanceHidden" and len(actions) == 1
                and isinstance(actions[0], Rotate))
        assert actions[0].yaw == pytest.approx(math.atan2(person[1] - here[1], person[0] - here[0]),
                                               abs=1e-6)
        turned = (here[0], here[1], actions[0].yaw)
        for _ in range(60):
            actions = machine.step(unseen(turned, candidates=[person]), clock.tick(0.2))
            if machine.substate != "GlanceHidden":
                break
    assert machine.substate == "Peek"
    assert "Search/GlanceHidden: turning to a laser person" in caplog.text
    assert edges(caplog) >= GLANCE_HIDDEN_EDGES


def test_search_goals_keep_d_safe_from_the_lasers_people_too(clock):
    machine = machine_for()
    goal = follow_and_lose(machine, clock)[-1]
    person = (goal.x + 0.3, goal.y)                         # only the laser sees them
    actions = machine.step(unseen(candidates=[person]), clock.tick())
    assert len(actions) == 1 and isinstance(actions[0], SendGoal)
    assert math.dist((actions[0].x, actions[0].y), person) > CONFIG.d_safe


def _glance_option(camera, clock):
    """The laser person Glance turns to (or None: in the camera's view) with ``camera``; no map."""
    machine = machine_for(dataclasses.replace(CONFIG, camera=camera), grid=False)
    follow_and_lose(machine, clock)          # robot at (1, 0.8) facing +x, target lost at (4, 0.8)
    person = (4.0, 2.0)                      # 0.38 rad off the heading, 3.2 m; near the last seen
    glance = machine.states["Search"].states["Glance"]
    return glance.candidate(machine.userdata, unseen(candidates=[person]), clock.now)


def test_what_the_search_counts_as_in_view_is_the_configs_camera(clock):
    assert CONFIG.camera == CameraView()                  # 0.90 rad (the fallback), 4 m
    assert _glance_option(CameraView(), clock) is None    # in view: no turn for it
    assert _glance_option(CameraView(0.6, 4.0), clock) == (4.0, 2.0)   # a narrower view: out of it
    assert _glance_option(CameraView(0.9, 3.0), clock) == (4.0, 2.0)   # a shorter range: out of it


@pytest.mark.parametrize("fov, views", [(0.9, [-0.35, 0.35]),
                                        (0.5, [-0.55, -0.55 + 1.1 / 3, 0.55 - 1.1 / 3, 0.55])])
def test_peek_views_are_the_cameras_field_of_view_apart(fov, views):
    # hidden places across 1.6 rad: views fov apart, the first and last fov / 2 inside its edges
    places = tuple((3.0 * math.cos(b), 3.0 * math.sin(b)) for b in (-0.8, -0.2, 0.5, 0.8))
    peek = search_states.Peek(search_states.SearchContext(places=places))
    userdata = interface.UserData(dataclasses.replace(CONFIG, camera=CameraView(fov, 4.0)))
    actions = peek.enter(userdata, Observation(robot_pose=(0.0, 0.0, -0.1)), 0.0)   # -0.35 nearer
    assert [a.yaw for a in actions] + peek._views == pytest.approx(views, abs=1e-6)


def test_the_camera_must_see_farther_than_d_safe():
    with pytest.raises(ValueError, match="camera_range"):
        dataclasses.replace(CONFIG, camera=CameraView(0.9, CONFIG.d_safe))
    with pytest.raises(ValueError, match="camera"):
        dataclasses.replace(CONFIG, camera=0.9)
