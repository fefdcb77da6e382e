"""followme.sim.base, people, world and gestures: limits, walker timing, odometry, landmarks."""
import math

import numpy as np
import pytest

from followme.sim.base import Odometry, UnicycleBase, integrate
from followme.sim.gestures import HAND_LENGTH, KeypointBank, place_landmarks
from followme.sim.people import Walker
from followme.sim.scenario import parse_scenario
from followme.sim.world import CameraMount, World


def scenario(**person):
    spec = {"name": "t", "target": True, "path": [[0.0, 0.0], [2.0, 0.0, 1.0], [2.0, 1.0]],
            "speed": [0.5, 0.25], "start_time": 1.0,
            "clothing": {"shirt": {"color": [200, 0, 0]}, "pants": {"color": [0, 0, 200]}}}
    spec.update(person)
    return parse_scenario({"map": {"size": [8.0, 6.0], "origin": [-2.0, -3.0]},
                           "robot": {"pose": [-1.0, 0.0, 0.0], "v_max": 0.4, "w_max": 1.0},
                           "people": [spec]})


def test_a_unicycle_limits_and_exact_arcs():
    base = UnicycleBase((0.0, 0.0, 0.0), v_max=0.3, w_max=0.5)
    assert base.clip(2.0, -9.0) == (0.3, -0.5)
    for _ in range(100):
        base.step(5.0, 0.0, 0.01)
    assert base.pose[0] == pytest.approx(0.3) and base.v == 0.3
    x, y, yaw = integrate((0.0, 0.0, 0.0), 1.0, 2 * math.pi, 1.0)           # one full circle
    assert (x, y, yaw) == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    assert integrate((0.0, 0.0, 0.0), 1.0, math.pi, 1.0)[:2] == pytest.approx((0.0, 2 / math.pi))
    refused = UnicycleBase((0.0, 0.0, 0.0), 1.0, 1.0)
    assert not refused.step(1.0, 0.0, 0.1, lambda x, y: False) and refused.pose == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="v_max"):
        UnicycleBase((0, 0, 0), 0.0, 1.0)


def test_b_walker_timing_along_waypoints():
    walker = Walker(scenario().people[0])
    assert (walker.state(0.5).x, walker.state(0.5).moving) == (0.0, False)   # before start_time
    assert walker.state(3.0).x == pytest.approx(1.0)                          # 2 s at 0.5 m/s
    assert walker.state(5.0).x == pytest.approx(2.0) and not walker.state(5.5).moving   # waits 1 s
    assert walker.state(6.0 + 2.0).y == pytest.approx(0.5)                    # then y at 0.25 m/s
    assert walker.state(8.0).yaw == pytest.approx(math.pi / 2)
    assert walker.end_time == pytest.approx(10.0)
    assert (walker.state(99.0).x, walker.state(99.0).y) == pytest.approx((2.0, 1.0))
    assert walker.state(4.0).distance == pytest.approx(1.5)


def test_c_gestures_are_shown_in_their_window():
    walker = Walker(scenario(gestures=[{"t": 2.0, "gesture": "follow", "duration": 1.5}]).people[0])
    assert ([walker.state(t).gesture for t in (1.9, 2.0, 3.4, 3.5)]
            == [None, "follow", "follow", None])


def test_d_world_collisions_odometry_and_camera_pose():
    world = World(scenario(path=[[3.0, 2.0]], speed=0.5), odom_noise=(0.0, 0.0))
    world.step(0.1, 0.4, 0.0)
    assert world.base.pose[0] == pytest.approx(-0.96)
    mx, my, myaw = world.map_to_odom()
    # odom starts at the start pose
    assert (mx, my, myaw) == pytest.approx((-1.0, 0.0, 0.0))
    assert world.camera_pose(CameraMount(0.1, 0.0, 1.2, 0.0)) == pytest.approx(
        (-0.86, 0.0, 1.2, 0.0))
    # drive into the wall at x = -2
    for _ in range(400):
        world.step(0.02, -0.4, 0.0)
    assert world.base.pose[0] > -2.0 + world.robot_radius - 0.05 and world.collisions == 1
    drifting = World(scenario(path=[[3.0, 2.0]], speed=0.5), odom_noise=(0.2, 0.2), seed=3)
    for _ in range(100):
        drifting.step(0.05, 0.3, 0.4)
    (mx, my, myaw), (ox, oy, oyaw) = drifting.map_to_odom(), drifting.odometry.pose
    composed = (mx + math.cos(myaw) * ox - math.sin(myaw) * oy,
                my + math.sin(myaw) * ox + math.cos(myaw) * oy)
    assert composed == pytest.approx(drifting.base.pose[:2])   # map -> odom -> base = truth
    assert (math.remainder(myaw + oyaw - drifting.base.pose[2], 2 * math.pi)
            == pytest.approx(0.0, abs=1e-9))
    # odom drifted
    assert math.hypot(ox - (drifting.base.pose[0] + 1.0), oy - drifting.base.pose[1]) > 1e-3
    noisy = Odometry(noise_v=0.1, noise_w=0.1, seed=1)
    for _ in range(100):
        noisy.update(0.5, 0.2, 0.1)
    assert noisy.pose != pytest.approx(integrate((0, 0, 0), 0.5, 0.2, 10.0), abs=1e-3)


def test_e_world_rejects_a_robot_inside_a_box():
    bad = {"map": {"size": [8.0, 6.0], "origin": [-2.0, -3.0],
                   "boxes": [{"center": [-1.0, 0.0], "size": [1, 1]}]},
           "robot": {"pose": [-1.0, 0.0, 0.0]},
           "people": [{"name": "t", "target": True, "path": [[2, 2]],
                       "clothing": {"shirt": {"color": [1, 1, 1]},
                                    "pants": {"color": [1, 1, 1]}}}]}
    with pytest.raises(ValueError, match="robot.pose"):
        World(parse_scenario(bad))


def test_f_keypoint_rows_become_pixel_landmarks(tmp_path):
    rows = np.zeros((3, 43))
    rows[:, 0] = [0, 1, 2]
    rows[:, 1 + 2 * 12 + 1] = -1.0           # landmark 12 (middle tip) straight up, unit length
    rows[:, 1 + 2 * 4] = 0.5                 # thumb tip to the right (in the mirrored recording)
    path = tmp_path / "keypoint.csv"
    np.savetxt(path, rows, delimiter=",")
    bank = KeypointBank(str(path), seed=0)
    hand = place_landmarks(bank.draw("follow"), (100.0, 200.0), depth=2.0, fx=300.0)
    scale = HAND_LENGTH * 300.0 / 2.0
    assert hand[0].tolist() == [100.0, 200.0]
    assert hand[12] == pytest.approx((100.0, 200.0 - scale))
    assert hand[4] == pytest.approx((100.0 - 0.5 * scale, 200.0))          # un-mirrored
    with pytest.raises(ValueError, match="gesture"):
        bank.draw("dance")
    with pytest.raises(ValueError, match="no rows of label 2"):
        np.savetxt(path, rows[:2], delimiter=",")
        KeypointBank(str(path))
