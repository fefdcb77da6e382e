"""followme.core.follower.occupancy: nav_msgs-like grid, cells, clearance, sight line, free run."""
import math

import numpy as np
import pytest

from followme.core.follower.occupancy import OccupancyGrid

RES = 0.1


def room_with_wall():
    """A 4 m x 3 m room (origin (-1, -1)), border walls and a wall at x = 1.0 from y = -1 to 1.0."""
    occupied = np.zeros((30, 40), dtype=bool)
    occupied[0, :] = occupied[-1, :] = True
    occupied[:, 0] = occupied[:, -1] = True
    occupied[:20, 20] = True             # x in [1.0, 1.1), y in [-1, 1.0)
    return OccupancyGrid.from_array(occupied, RES, (-1.0, -1.0, 0.0))


def test_cells_and_centres_follow_nav_msgs_conventions():
    # data is row-major from the lower-left cell: row = y, col = x
    data = [0] * 6
    data[1 * 3 + 2] = 100                 # row 1, col 2
    grid = OccupancyGrid(data, width=3, height=2, resolution=0.5, origin=(10.0, 20.0, 0.0))
    assert grid.occupied((11.25, 20.75))
    assert not grid.occupied((10.25, 20.25))
    assert grid.free((10.25, 20.25))
    rows, cols = grid.cells(np.array([[11.25, 20.75]]))
    assert (rows[0], cols[0]) == (1, 2)
    np.testing.assert_allclose(grid.centers(rows, cols), [[11.25, 20.75]])
    # outside: neither free nor occupied
    assert not grid.occupied((9.0, 20.0)) and not grid.free((9.0, 20.0))


def test_rotated_origin():
    data = [0, 100]                       # one row, col 1 occupied
    grid = OccupancyGrid(data, width=2, height=1, resolution=1.0, origin=(0.0, 0.0, math.pi / 2))
    # the grid's x axis is the map's y axis
    assert grid.occupied((-0.5, 1.5))
    assert not grid.occupied((-0.5, 0.5))


def test_unknown_and_thresholds():
    grid = OccupancyGrid([-1, 10, 50, 65], width=4, height=1, resolution=1.0)
    assert [grid.free((x + 0.5, 0.5)) for x in range(4)] == [False, True, False, False]
    assert [grid.occupied((x + 0.5, 0.5)) for x in range(4)] == [False, False, False, True]


def test_line_of_sight_is_blocked_by_walls_only():
    grid = room_with_wall()
    assert grid.line_of_sight((0.0, 0.0), (2.0, 0.0)) is False      # through the wall
    assert grid.line_of_sight((0.0, 1.5), (2.0, 1.5)) is True       # above its end
    assert grid.line_of_sight((0.0, 0.0), (0.5, 1.5)) is True
    assert grid.line_of_sight((0.5, 0.5), (0.5, 0.5)) is True


def test_line_of_sight_sees_a_one_cell_wall_at_a_slant():
    occupied = np.zeros((20, 20), dtype=bool)
    occupied[:, 10] = True
    grid = OccupancyGrid.from_array(occupied, RES)
    for dy in np.linspace(-0.9, 0.9, 19):
        assert not grid.line_of_sight((0.5, 1.0), (1.5, 1.0 + dy))


def test_clearance_is_the_distance_to_walls():
    grid = room_with_wall()
    # (0.5, 0.0): 0.5 m left of the wall at x = 1.0 (cell centre 0.55 -> 0.45..0.5)
    assert grid.clearance((0.55, 0.05)) == pytest.approx(0.5, abs=0.06)
    assert grid.clearance((1.05, 0.05)) == 0.0          # in the wall
    assert grid.clearance((-5.0, 0.0)) == 0.0           # off the grid
    # the border of the grid counts as not free
    grid = OccupancyGrid([0] * 25, 5, 5, 1.0)
    assert grid.clearance((2.5, 2.5)) == pytest.approx(3.0)
    assert grid.clearance((0.5, 2.5)) == pytest.approx(1.0)


def test_free_run_stops_before_the_wall():
    grid = room_with_wall()
    assert grid.free_run((0.0, 0.0), 0.0, 3.0) == pytest.approx(1.0, abs=0.06)
    assert grid.free_run((0.0, 1.5), 0.0, 1.0) == pytest.approx(1.0)
    assert grid.free_run((0.0, 0.0), 0.0, 0.0) == 0.0


def test_bad_input_is_rejected_by_name():
    with pytest.raises(ValueError, match="data must be width \\* height"):
        OccupancyGrid([0, 0, 0], 2, 2, 0.1)
    with pytest.raises(ValueError, match="resolution"):
        OccupancyGrid([0], 1, 1, 0.0)
    with pytest.raises(ValueError, match="data values"):
        OccupancyGrid([101], 1, 1, 0.1)
    with pytest.raises(ValueError, match="data must be"):
        OccupancyGrid([0.5], 1, 1, 0.1)
    with pytest.raises(ValueError, match="origin"):
        OccupancyGrid([0], 1, 1, 0.1, origin=(0.0, 0.0))
    with pytest.raises(ValueError, match="point"):
        room_with_wall().occupied((float("nan"), 0.0))
