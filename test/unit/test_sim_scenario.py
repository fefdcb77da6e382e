"""followme.sim.scenario: the shipped scenarios load; bad files fail naming the field."""
import copy
import glob
import math
import os

import numpy as np
import pytest
import yaml

from followme.sim.navigator import ACTIVE, Navigator
from followme.sim.planner import GridPlanner
from followme.sim.render import Renderer, d415
from followme.sim.scenario import load_scenario, parse_scenario
from followme.sim.world import CameraMount, World

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIOS = sorted(glob.glob(os.path.join(REPO, "test", "scenarios", "*.yaml")))
GOOD = {
    "map": {"size": [6.0, 4.0], "origin": [0.0, -2.0]},
    "robot": {"pose": [1.0, 0.0, 0.0]},
    "people": [{"name": "t", "target": True, "path": [[4.0, 0.0]],
                "clothing": {"shirt": {"color": [200, 0, 0], "pattern": "checks"},
                             "pants": {"color": [0, 0, 90]}}}],
}


@pytest.mark.parametrize("path", SCENARIOS, ids=os.path.basename)
def test_a_shipped_scenarios_load_and_show_the_target_at_the_start(path):
    scenario = load_scenario(path)
    world = World(scenario)
    frame = Renderer(d415(320, 240)).render(world.camera_pose(CameraMount()), world.primitives()[0])
    assert np.count_nonzero(frame.instance == scenario.target_index + 1) > 500


def test_b_the_scenarios_of_the_issue_exist():
    names = {os.path.basename(p) for p in SCENARIOS}
    assert {"follow_l.yaml", "distractors.yaml"} <= names
    follow = load_scenario(os.path.join(REPO, "test", "scenarios", "follow_l.yaml")).people[0]
    # a small calibration loop in front of the robot, then an L of about 10 m (the last 3 waypoints)
    leg = follow.path[-3:]
    length = sum(np.hypot(*np.subtract(b, a)) for a, b in zip(leg, leg[1:]))
    assert 9.0 <= length <= 11.0
    distractors = load_scenario(os.path.join(REPO, "test", "scenarios", "distractors.yaml")).people
    target, lookalike = distractors[0], distractors[1]
    assert target.clothing.shirt.pattern == lookalike.clothing.shirt.pattern
    assert target.clothing != lookalike.clothing                     # alike, not identical


def broken(edit):
    data = copy.deepcopy(GOOD)
    edit(data)
    return data


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["people"][0].pop("clothing"), r"people\[0\]: missing field\(s\) \['clothing'\]"),
    (lambda d: d["people"][0]["clothing"]["shirt"].update(color=[300, 0, 0]),
     r"people\[0\]\.clothing\.shirt\.color"),
    (lambda d: d["people"][0]["clothing"]["shirt"].update(pattern="paisley"),
     r"people\[0\]\.clothing\.shirt\.pattern"),
    (lambda d: d["people"][0].update(path=[[0, 0], [1, "x"]]), r"people\[0\]\.path\[1\]\[1\]"),
    (lambda d: d["people"][0].update(path=[[0, 0], [1, 0]], speed=[0.5, 0.5]),
     r"people\[0\]\.speed"),
    (lambda d: d["people"][0].update(gestures=[{"t": 1.0, "gesture": "wave"}]),
     r"people\[0\]\.gestures\[0\]\.gesture"),
    (lambda d: d["people"][0].update(target=False), r"people: exactly one person"),
    (lambda d: d["people"].append(copy.deepcopy(d["people"][0])), r"people: names must be unique"),
    (lambda d: d["map"].update(resolution=0), r"map\.resolution"),
    (lambda d: d["map"].update(walls=[{"from": [0, 0], "to": [0, 0]}]), r"map\.walls\[0\]"),
    (lambda d: d["robot"].update(v_max=-1), r"robot\.v_max"),
    (lambda d: d["robot"].update(speed=1), r"robot: unknown field\(s\) \['speed'\]"),
    (lambda d: d.update(people="nobody"), r"people: expected a list"),
])
def test_c_bad_fields_are_named(edit, field):
    with pytest.raises(ValueError, match=field):
        parse_scenario(broken(edit))


def test_d_load_errors(tmp_path):
    with pytest.raises(ValueError, match="cannot read"):
        load_scenario(str(tmp_path / "missing.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("map: [unclosed")
    with pytest.raises(ValueError, match="not valid YAML"):
        load_scenario(str(bad))
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump(GOOD))
    scenario = load_scenario(str(good))
    assert len(scenario.map.walls) == 4 and scenario.people[0].clothing.shirt.pattern == "checks"


def oracle_follow(path, d_safe=1.26, dt=0.02):
    """Follow the target with ground-truth goals through the move_base stand-in's Navigator."""
    scenario = load_scenario(path)
    world = World(scenario)
    navigator = Navigator(GridPlanner(world.occupied, world.origin, world.resolution,
                                      world.robot_radius),
                          world.base.v_max, world.base.w_max)
    active, between, step = False, {}, 0
    while world.t < scenario.duration:
        people = world.people()
        target = people[scenario.target_index]
        obstacles = [(p.x, p.y) for p in people]
        robot = np.array(world.base.pose[:2])
        offset = np.array([target.x, target.y]) - robot
        if world.t > 8.0 and step % 25 == 0 and np.linalg.norm(offset) > d_safe + 0.3:
            bearing = math.atan2(offset[1], offset[0])
            goal = (target.x - d_safe * math.cos(bearing),
                    target.y - d_safe * math.sin(bearing), bearing)
            active = navigator.start(goal, world.t, world.base.pose, obstacles) == ""
        for spec, p in zip(scenario.people, people):
            rel = np.array([p.x, p.y]) - robot
            along = rel @ offset / (offset @ offset)
            if spec is not scenario.people[scenario.target_index] and 0 < along < 1 \
                    and np.linalg.norm(rel - along * offset) < 0.3:
                between[spec.name] = between.get(spec.name, 0.0) + dt
        v = w = 0.0
        if active:
            v, w, state, _ = navigator.step(world.t, world.base.pose, obstacles)
            active = state == ACTIVE
        world.step(dt, v, w)
        step += 1
    final = math.hypot(target.x - world.base.pose[0], target.y - world.base.pose[1])
    return final, world.collisions, between


@pytest.mark.parametrize("name", ["follow_l", "distractors", "drift", "drift_abrupt"])
def test_e_scenarios_are_followable_with_ground_truth(name):
    # The scenario files fit the stand-in: an oracle follower ends near the target without contact,
    # and in the distractors scenario both people really cross between the robot and the target.
    final, collisions, between = oracle_follow(
        os.path.join(REPO, "test", "scenarios", name + ".yaml"))
    assert final < 2.0 and collisions == 0
    if name == "distractors":
        assert set(between) == {"lookalike", "crosser"} and min(between.values()) > 0.3
    if name.startswith("drift"):                          # the person in the new look crosses
        assert set(between) == {"new_look"} and between["new_look"] > 0.3
