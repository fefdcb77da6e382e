"""followme.sim.planner and followme.sim.navigator: paths around obstacles, inflation, goals."""
import math

import numpy as np
import pytest
from scipy import ndimage

from followme.sim.navigator import ABORTED, ACTIVE, SUCCEEDED, Navigator
from followme.sim.planner import GridPlanner, inflate
from followme.sim.scenario import parse_scenario
from followme.sim.world import World

RES = 0.05


def room(block=None, wall=False):
    """A 6 x 4 m empty grid (origin 0, 0) with an optional block and a full-height dividing wall."""
    grid = np.zeros((80, 120), bool)
    if block:
        grid[30:50, 50:70] = True                 # 1 x 1 m block at x 2.5..3.5, y 1.5..2.5
    if wall:
        grid[:, 60:62] = True                     # x 3.0..3.1, wall to wall
    return grid


def test_a_path_goes_around_an_obstacle_and_respects_inflation():
    grid = room(block=True)
    planner = GridPlanner(grid, (0.0, 0.0), RES, robot_radius=0.3)
    result = planner.plan((1.0, 2.0), (5.0, 2.0))
    assert result.path is not None, result.reason
    path = result.path
    assert tuple(path[0]) == (1.0, 2.0) and tuple(path[-1]) == (5.0, 2.0)
    clearance = ndimage.distance_transform_edt(~grid) * RES
    cells = np.floor(path / RES).astype(int)
    assert clearance[cells[:, 1], cells[:, 0]].min() > 0.3          # never closer than the radius
    length = np.linalg.norm(np.diff(path, axis=0), axis=1).sum()
    assert 4.0 < length < 4.0 + 2.0                                  # a detour, not a wander
    # connected
    assert np.all(np.linalg.norm(np.diff(path, axis=0), axis=1) <= 1.5 * math.sqrt(2) * RES + 1e-9)


def test_b_no_path_through_a_wall_and_goal_in_obstacle():
    planner = GridPlanner(room(wall=True), (0.0, 0.0), RES, robot_radius=0.25)
    blocked = planner.plan((1.0, 2.0), (5.0, 2.0))
    assert blocked.path is None and "no path" in blocked.reason
    inside = planner.plan((1.0, 2.0), (3.1, 2.0))
    assert inside.path is None and "obstacle" in inside.reason
    assert planner.plan((1.0, 2.0), (9.0, 2.0)).reason.endswith("outside the map")


def test_c_inflation_closes_a_gap_narrower_than_the_robot():
    grid = room(wall=True)
    grid[36:44, 60:62] = False                   # a 0.4 m door in the wall
    assert GridPlanner(grid, (0, 0), RES, robot_radius=0.15).plan(
        (1.0, 2.0), (5.0, 2.0)).path is not None
    assert GridPlanner(grid, (0, 0), RES, robot_radius=0.25).plan(
        (1.0, 2.0), (5.0, 2.0)).path is None
    assert inflate(np.zeros((3, 3), bool), 1.0, RES).sum() == 0


def test_d_people_are_discs_and_a_blocked_start_can_leave():
    planner = GridPlanner(room(), (0.0, 0.0), RES, robot_radius=0.25, person_radius=0.25)
    free = planner.plan((1.0, 2.0), (5.0, 2.0)).path
    around = planner.plan((1.0, 2.0), (5.0, 2.0), people=[(3.0, 2.0)]).path
    assert np.abs(free[:, 1] - 2.0).max() <= RES
    assert np.min(np.linalg.norm(around - (3.0, 2.0), axis=1)) > 0.5 - RES
    assert "person" in planner.plan((1.0, 2.0), (3.2, 2.0), people=[(3.0, 2.0)]).reason
    leave = planner.plan((3.2, 2.0), (5.0, 2.0), people=[(3.0, 2.0)])
    assert leave.path is not None and tuple(leave.path[0]) == (3.2, 2.0)
    with pytest.raises(ValueError, match="resolution"):
        GridPlanner(room(), (0, 0), 0.0, 0.25)


SCENARIO = {
    "map": {"size": [6.0, 4.0], "origin": [0.0, 0.0],
            "boxes": [{"center": [3.0, 2.0], "size": [1.0, 1.0]}]},
    "robot": {"pose": [1.0, 2.0, 0.0], "radius": 0.25, "v_max": 0.5, "w_max": 1.5},
    "people": [{"name": "t", "target": True, "path": [[5.5, 3.5]],
                "clothing": {"shirt": {"color": [1, 2, 3]}, "pants": {"color": [3, 2, 1]}}}],
}


def drive(world, navigator, goal, seconds=30.0, dt=0.02):
    people = [(p.x, p.y) for p in world.people()]
    reason = navigator.start(goal, world.t, world.base.pose, people)
    if reason:
        return ABORTED, reason
    state, message = ACTIVE, ""
    while state == ACTIVE and world.t < seconds:
        v, w, state, message = navigator.step(world.t, world.base.pose, people)
        assert abs(v) <= world.base.v_max + 1e-9 and abs(w) <= world.base.w_max + 1e-9
        world.step(dt, v, w)
    return state, message


def test_e_navigator_drives_around_the_box_within_tolerance():
    world = World(parse_scenario(SCENARIO))
    planner = GridPlanner(world.occupied, world.origin, world.resolution, world.robot_radius)
    navigator = Navigator(planner, 0.5, 1.5, xy_tolerance=0.1, yaw_tolerance=0.1)
    state, message = drive(world, navigator, (5.0, 2.0, math.pi / 2))
    x, y, yaw = world.base.pose
    assert state == SUCCEEDED, message
    assert math.hypot(x - 5.0, y - 2.0) <= 0.1 and abs(yaw - math.pi / 2) <= 0.1
    assert world.collisions == 0
    assert world.t > 4.0 / 0.5                                        # it cannot beat v_max


def test_f_navigator_aborts_when_the_goal_is_unreachable():
    world = World(parse_scenario(SCENARIO))
    planner = GridPlanner(world.occupied, world.origin, world.resolution, world.robot_radius)
    navigator = Navigator(planner, 0.5, 1.5)
    state, message = drive(world, navigator, (3.0, 2.0, 0.0))
    assert state == ABORTED and "obstacle" in message
    # Blocked while driving (a person steps onto the only way): stops, then aborts on timeout.
    assert navigator.start((5.0, 2.0, 0.0), 0.0, world.base.pose) == ""
    people = [(5.0, 2.0)]
    v, w, state, message = navigator.step(0.6, world.base.pose, people)
    assert state == ACTIVE and (v, w) == (0.0, 0.0)
    v, w, state, message = navigator.step(3.0, world.base.pose, people)
    assert state == ABORTED and "person" in message
