"""followme.core.laser.static_filter: candidates on the map's obstacles, tracks that never move."""
import numpy as np
import pytest

from followme.core.laser.static_filter import MapMask, StaticTracks
from followme.core.laser.tracker import LaserTrack


def test_map_mask_near_walls_and_off_the_map():
    grid = np.zeros((40, 60), bool)          # 3 m x 2 m of 0.05 m cells from (-1, -1)
    grid[:, 30] = True                       # a wall at x = 0.5 .. 0.55
    mask = MapMask(grid, (-1.0, -1.0), 0.05)
    near = mask.near_obstacle(np.array([[0.42, 0.0], [0.1, 0.0], [0.64, 0.5], [5.0, 0.0],
                                        [-1.5, 0.0]]), 0.15)
    assert near.tolist() == [True, False, True, True, True]
    assert (MapMask(np.zeros((4, 4), bool), (0, 0), 0.1).near_obstacle([[0.2, 0.2]], 0.15).tolist()
            == [False])
    with pytest.raises(ValueError, match="resolution"):
        MapMask(grid, (0, 0), 0.0)
    with pytest.raises(ValueError, match="2-d"):
        MapMask(np.zeros(5, bool), (0, 0), 0.1)


def track(track_id, x, y, confirmed=True):
    return LaserTrack(track_id, (x, y), (0.0, 0.0), 0, confirmed, 5, 0.0, 0.0)


def test_static_tracks():
    static = StaticTracks(duration=2.0, distance=0.3)
    assert static.update([track(1, 1.0, 0.0), track(2, 3.0, 0.0),
                          track(3, 0.0, 0.0, confirmed=False)], 0.0) == {1: False, 2: False}
    # too young
    assert static.update([track(1, 1.1, 0.0), track(2, 3.2, 0.0)], 1.0) == {1: False, 2: False}
    # 2 moved 0.5 m
    assert static.update([track(1, 1.1, 0.0), track(2, 3.5, 0.0)], 2.5) == {1: True, 2: False}
    # once moved, never
    assert static.update([track(1, 1.1, 0.0), track(2, 3.0, 0.0)], 3.0) == {1: True, 2: False}
    # 1 walks off
    assert static.update([track(1, 2.0, 0.0)], 4.0) == {1: False}
    # a new track 2 (the old one ended)
    assert static.update([track(2, 3.0, 0.0)], 5.0) == {2: False}


def test_line_of_sight_across_a_wall():
    grid = np.zeros((40, 60), bool)
    grid[10:30, 30] = True                   # a wall at x = 0.5, from y = -0.5 to 0.5
    mask = MapMask(grid, (-1.0, -1.0), 0.05)
    assert not mask.line_of_sight((0.0, 0.0), (1.5, 0.0))
    assert mask.line_of_sight((0.0, 0.8), (1.5, 0.8))           # past the wall's end
    assert mask.line_of_sight((0.0, 0.0), (0.3, 0.0))           # short of it
    assert mask.line_of_sight((0.0, 0.0), (0.0, 0.0))
    assert not mask.line_of_sight((-3.0, 0.0), (3.0, 0.0))      # from off the map, through it
