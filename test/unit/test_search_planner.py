"""followme.core.follower.search: last-seen and look-out goals on a real map, d_safe from people."""
import math

import numpy as np
import pytest
from test_search_prediction import l_corridor

from followme.core.follower import search
from followme.core.follower.occupancy import OccupancyGrid
from followme.core.follower.prediction import MotionPrediction

LIMITS = search.SearchLimits(d_safe=1.0, clearance=0.3, max_distance=8.0, view_range=4.0)
ROBOT = (1.0, 0.8, 0.0)             # in corridor A, facing +x
START = ROBOT[:2]


def predicted(position, std=0.5):
    return MotionPrediction(0.0, position, std, (0.0, 1.0), (position,), False, 2.0)


def test_last_seen_goal_is_there_facing_the_prediction():
    grid = l_corridor()
    goal = search.last_seen_goal(grid, (4.0, 0.8), (5.2, 3.0), ROBOT, START, LIMITS)
    assert math.dist(goal[:2], (4.0, 0.8)) <= 0.1
    assert goal[2] == pytest.approx(math.atan2(3.0 - goal[1], 5.2 - goal[0]), abs=1e-6)
    assert grid.clearance(goal[:2]) >= LIMITS.clearance
    # no facing point: the direction of travel
    goal = search.last_seen_goal(grid, (4.0, 0.8), None, ROBOT, START, LIMITS)
    assert goal[2] == pytest.approx(0.0, abs=0.1)


def test_last_seen_next_to_a_wall_moves_out_to_the_clearance():
    grid = l_corridor()
    goal = search.last_seen_goal(grid, (3.0, 0.05), None, ROBOT, START, LIMITS)
    assert grid.clearance(goal[:2]) >= LIMITS.clearance
    assert math.dist(goal[:2], (3.0, 0.05)) < 0.5


def test_last_seen_goal_keeps_d_safe_from_people():
    grid = l_corridor()
    person = (4.2, 0.8)
    goal = search.last_seen_goal(grid, (4.0, 0.8), None, ROBOT, START, LIMITS, [person])
    # a measured position lies in front of the person's centre: planned with a margin
    assert math.dist(goal[:2], person) > LIMITS.d_safe + search.PERSON_DEPTH_MARGIN
    # people all around the last seen spot: no goal
    crowd = [(4.0 + dx, 0.8 + dy) for dx in (-0.8, 0.0, 0.8) for dy in (-0.5, 0.5)]
    assert search.last_seen_goal(grid, (4.0, 0.8), None, ROBOT, START, LIMITS, crowd) is None


def test_last_seen_beyond_max_distance_gives_no_goal():
    grid = l_corridor()
    limits = search.SearchLimits(d_safe=1.0, max_distance=2.0)
    assert search.last_seen_goal(grid, (5.0, 0.8), None, ROBOT, START, limits) is None


def test_lookout_around_the_corner_sees_the_prediction_from_the_nearest_pose():
    grid = l_corridor()
    target = (5.2, 4.0)   # up corridor B, out of sight from corridor A's start
    assert not grid.line_of_sight(ROBOT[:2], target)
    goal = search.lookout_goal(grid, predicted(target), ROBOT, START, LIMITS)
    assert grid.line_of_sight(goal[:2], target)
    assert LIMITS.d_safe < math.dist(goal[:2], target) <= LIMITS.view_range
    assert grid.clearance(goal[:2]) >= LIMITS.clearance
    assert goal[2] == pytest.approx(math.atan2(target[1] - goal[1], target[0] - goal[0]))
    # the nearest such pose: in corridor A, peeking past the corner (4.4, 1.6), not up in corridor B
    assert goal[1] < 1.6 and math.dist(goal[:2], (4.4, 1.6)) < 1.5


def test_lookout_keeps_d_safe_from_people_and_the_target():
    grid = l_corridor()
    target = (5.2, 4.0)
    free = search.lookout_goal(grid, predicted(target), ROBOT, START, LIMITS)
    goal = search.lookout_goal(grid, predicted(target), ROBOT, START, LIMITS, [free[:2]])
    assert math.dist(goal[:2], free[:2]) > LIMITS.d_safe + search.PERSON_DEPTH_MARGIN
    assert grid.line_of_sight(goal[:2], target)


def test_no_lookout_when_the_prediction_is_in_view_or_out_of_reach():
    grid = l_corridor()
    assert search.lookout_goal(grid, predicted((3.5, 0.8)), ROBOT, START, LIMITS) is None
    limits = search.SearchLimits(d_safe=1.0, max_distance=1.5)
    assert search.lookout_goal(grid, predicted((5.2, 4.0)), ROBOT, START, limits) is None


def test_reached_and_clear_of_people():
    assert search.reached((1.0, 1.0, 0.0), (1.2, 1.0, 3.0), 0.3)
    assert not search.reached((1.0, 1.0, 0.0), (1.5, 1.0, 0.0), 0.3)
    assert not search.reached(None, (1.0, 1.0, 0.0), 0.3)
    assert search.clear_of_people((0.0, 0.0), [(2.0, 0.0)], 1.0)
    assert not search.clear_of_people((0.0, 0.0), [(2.0, 0.0), (0.5, 0.5)], 1.0)


def test_limits_are_checked_by_name():
    with pytest.raises(ValueError, match="view_range"):
        search.SearchLimits(d_safe=2.0, view_range=1.5)
    with pytest.raises(ValueError, match="clearance"):
        search.SearchLimits(d_safe=1.0, clearance=0.0)


def cabinet_room():
    """lost_found's room: 10 m x 8 m from (-2, -3), walls on the border, the cabinet
    x 3.6..4.8, y 1.1..1.9."""
    res = 0.05
    occupied = np.zeros((int(8 / res), int(10 / res)), dtype=bool)
    occupied[[0, -1], :] = occupied[:, [0, -1]] = True
    occupied[int(round(4.1 / res)):int(round(4.9 / res)),
             int(round(5.6 / res)):int(round(6.8 / res))] = True
    return OccupancyGrid.from_array(occupied, res, (-2.0, -3.0, 0.0))


def test_a_place_seen_only_past_a_corner_counts_as_hidden_and_its_lookout_sees_it_clearly():
    # lost_found_hidden with the laser: the search stood east of the cabinet at (5.58, 1.33); the
    # target stood at (4.2, 2.5), whose sight line passes the cabinet's corner by under 0.1 m.
    # Counted as seen from there, it was never looked for (the look-outs went round to the
    # cabinet's far side) and the search ended in Steady; a look-out does not count on such a
    # view, so neither does the robot: the place is hidden, and the look-out over it sees it past
    # the corner by the margin.
    grid = cabinet_room()
    limits = search.SearchLimits(d_safe=1.26, clearance=0.3, max_distance=8.0, view_range=4.0)
    robot, last_seen, spot = (5.58, 1.33, 1.24), (5.4, 2.0), (4.175, 2.575)
    assert grid.line_of_sight(robot[:2], spot)
    assert not grid.sees(robot[:2], np.array([spot]), 4.0, search.SIGHT_MARGIN)[0]
    hidden, _ = search.hidden_places(grid, last_seen, 3.0, robot[:2], limits.view_range)
    assert min(math.dist(p, spot) for p in hidden) < 1e-6
    goal, places = search.hidden_lookout(grid, last_seen, 3.0, robot, robot[:2], limits)
    assert min(math.dist(p, spot) for p in places) < 1e-6
    assert grid.sees(goal[:2], np.array([spot]), 4.0, search.SIGHT_MARGIN)[0]


def test_free_standoff_keeps_free_goals_moves_one_in_the_cabinet_to_a_free_pose_seeing_the_target():
    grid = cabinet_room()
    target = (2.0, 1.4)                                   # in front of the cabinet's left end
    free = (3.0, 0.0, 2.0)
    assert search.free_standoff(grid, free, target, 1.26, 0.3) == free
    inside = (3.5, 1.1, 2.95)   # the robot's stand-off point, past the cabinet's corner
    assert grid.clearance(inside[:2]) < 0.3
    goal = search.free_standoff(grid, inside, target, 1.26, 0.3)
    assert grid.clearance(goal[:2]) >= 0.3 and grid.line_of_sight(goal[:2], target)
    assert 1.26 < math.dist(goal[:2], target) and math.dist(goal[:2], inside[:2]) <= 1.0
    assert goal[2] == pytest.approx(math.atan2(target[1] - goal[1], target[0] - goal[0]), abs=1e-6)
    # keeps d_safe from the people too; nothing free within the radius: None (the caller
    # keeps its goal)
    person = (goal[0], goal[1] - 0.5)
    other = search.free_standoff(grid, inside, target, 1.26, 0.3, people=[person])
    assert math.dist(other[:2], person) > 1.26 + search.PERSON_DEPTH_MARGIN
    assert search.free_standoff(grid, inside, target, 1.26, 0.3,
                                people=[(goal[0], goal[1] - 0.3)]) is None
    assert search.free_standoff(grid, (4.2, 1.5, 0.0), target, 1.26, 0.3, radius=0.2) is None


def test_hidden_lookout_sees_where_the_target_walked_round_the_cabinet_or_behind_it():
    grid = cabinet_room()
    limits = search.SearchLimits(d_safe=1.26, clearance=0.3, max_distance=8.0, view_range=4.0)
    # lost_found: the target vanished up the cabinet's right side
    robot, last_seen = (5.26, 0.93, 1.3), (5.2, 1.5)
    # 6 s later it can have walked round the cabinet back to its near side, hidden from the
    # robot at (2.0, 1.4)
    assert not grid.line_of_sight(robot[:2], (2.0, 1.4))
    goal, places = search.hidden_lookout(grid, last_seen, 6.0, robot, robot[:2], limits)
    assert grid.line_of_sight(goal[:2], (2.0, 1.4)) and grid.clearance(goal[:2]) >= limits.clearance
    # hidden from the robot, in view from the look-out
    assert not grid.sees(robot[:2], places, limits.view_range, search.SIGHT_MARGIN).any()
    assert grid.sees(goal[:2], places, limits.view_range).all()
    # once those are looked at, the next look-out is for other places; after 1.5 s only
    # behind the cabinet
    _, more = search.hidden_lookout(grid, last_seen, 6.0, goal, robot[:2], limits, looked=places)
    assert min(math.dist(p, q) for p in more for q in places) > search.HIDDEN_SPACING / 2
    goal, places = search.hidden_lookout(grid, last_seen, 1.5, robot, robot[:2], limits)
    assert all(p[1] > 1.9 for p in places)   # beyond the cabinet's top, walked round its corner
    # the walk goes round the cabinet: to its far side farther than straight through it
    lattice = search._lattice(grid, last_seen, 4.0, search.PERSON_CLEARANCE, search.HIDDEN_SPACING)
    walk = search.walking_distances(grid, lattice, last_seen)
    far_side = int(np.argmin(np.hypot(*(lattice - (3.3, 1.5)).T)))
    assert (np.isfinite(walk).all()
            and walk[far_side] > math.dist(lattice[far_side], last_seen) + 0.5)
    # nothing hidden within reach: no look-out
    assert search.hidden_lookout(grid, (6.5, 0.0), 0.5, (6.0, 0.0, 0.0), (6.0, 0.0), limits) is None
