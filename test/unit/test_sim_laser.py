"""followme.sim.laser / laser_spec: the simulated scanner: geometry, noise, legs, scenario field."""
import math

import numpy as np
import pytest

from followme.core.laser.classifier import LegClassifier
from followme.core.laser.detector import LegDetector
from followme.core.laser.scan import Scan
from followme.package_data import share_path
from followme.sim.laser import LaserRenderer
from followme.sim.laser_spec import LaserSpec, parse_laser
from followme.sim.people import PersonState, body
from followme.sim.render import Cylinder, Prism, Sphere
from followme.sim.scenario import Clothing, Material, PersonSpec, parse_scenario
from followme.sim.world import rectangle

GREY = Material((128, 128, 128))
EXACT = LaserSpec(x=0.0, noise=0.0)          # at the base's origin, no noise


def beam(spec, angle):
    """The index of the beam nearest ``angle`` (rad, laser frame)."""
    return int(round((angle - spec.angle_min) / spec.angle_increment))


def test_defaults_are_the_issues_scanner():
    spec = parse_laser(None)
    assert ((spec.fov, spec.resolution, spec.max_range, spec.rate, spec.z)
            == (270.0, 0.33, 10.0, 15.0, 0.3))
    assert spec.beams == 819 and spec.angle_min == pytest.approx(-math.radians(135.0))
    assert spec.noise > 0.0


def test_a_wall_and_a_box_at_known_distances():
    wall = Prism(rectangle((3.0, 0.0), (0.2, 10.0), 0.0), 0.0, 2.5, GREY)       # face at x = 2.9
    low_box = Prism(rectangle((0.0, 2.0), (0.5, 0.5), 0.0), 0.0, 0.2, GREY)     # under the plane
    high_box = Prism(rectangle((0.0, -2.0), (0.5, 0.5), 0.0), 0.0, 0.8, GREY)   # face at y = -1.75
    ranges = LaserRenderer(EXACT, [wall, low_box, high_box]).ranges((0.0, 0.0, 0.0))
    assert ranges[beam(EXACT, 0.0)] == pytest.approx(2.9, abs=1e-3)
    a = math.radians(30.0)
    assert ranges[beam(EXACT, a)] == pytest.approx(2.9 / math.cos(EXACT.angle_min + beam(EXACT, a) *
                                                                   EXACT.angle_increment), abs=1e-3)
    assert ranges[beam(EXACT, -math.pi / 2)] == pytest.approx(1.75, abs=1e-3)
    assert np.isinf(ranges[beam(EXACT, math.pi / 2)])   # over the low box: nothing


def test_the_scanner_moves_with_the_base_and_its_mount():
    wall = Prism(rectangle((0.0, 5.0), (20.0, 0.2), 0.0), 0.0, 2.5, GREY)       # face at y = 4.9
    spec = LaserSpec(x=0.5, noise=0.0)
    renderer = LaserRenderer(spec, [wall])
    assert renderer.pose((1.0, 0.0, math.pi / 2)) == pytest.approx((1.0, 0.5, math.pi / 2))
    assert renderer.ranges((1.0, 0.0, math.pi / 2))[beam(spec, 0.0)] == pytest.approx(4.4, abs=1e-3)


def test_cylinders_crossing_the_scan_plane_are_hit_and_others_not():
    leg = Cylinder((2.0, 0.0), 0.0, 0.07, 0.07, 0.0, 0.86, GREY, 1)
    torso = Cylinder((0.0, 2.0), 0.0, 0.2, 0.12, 0.84, 1.44, GREY, 1)   # above the plane
    head = Sphere((0.0, -2.0, 0.3), 0.2, GREY)                          # not a cylinder
    ellipse = Cylinder((-2.0, 0.0), 0.0, 0.3, 0.1, 0.0, 1.0, GREY, 2)   # behind: out of the fov
    ranges = LaserRenderer(EXACT, []).ranges((0.0, 0.0, 0.0), [leg, torso, head, ellipse])
    assert ranges[beam(EXACT, 0.0)] == pytest.approx(1.93, abs=1e-3)
    assert (np.isinf(ranges[beam(EXACT, math.pi / 2)])
            and np.isinf(ranges[beam(EXACT, -math.pi / 2)]))
    # an elliptic cylinder: semi-axis b = 0.1 across its yaw faces the scanner
    side = Cylinder((2.0, 0.0), math.pi / 2, 0.3, 0.1, 0.0, 1.0, GREY, 2)
    assert (LaserRenderer(EXACT, []).ranges((0, 0, 0), [side])[beam(EXACT, 0.0)]
            == pytest.approx(1.9, abs=1e-3))


def test_range_limits_and_seeded_noise():
    wall = Prism(rectangle((12.0, 0.0), (0.2, 40.0), 0.0), 0.0, 2.5, GREY)
    near = Prism(rectangle((4.0, 0.0), (0.2, 1.0), 0.0), 0.0, 2.5, GREY)
    spec = LaserSpec(noise=0.02, seed=3)
    first = LaserRenderer(spec, [wall, near]).ranges((0.0, 0.0, 0.0))
    again = LaserRenderer(spec, [wall, near]).ranges((0.0, 0.0, 0.0))
    other = LaserRenderer(LaserSpec(noise=0.02, seed=4), [wall, near]).ranges((0.0, 0.0, 0.0))
    assert np.array_equal(first, again) and not np.array_equal(first, other)
    assert np.isinf(first[beam(spec, math.radians(60))])   # the far wall is past 10 m
    hits = first[beam(spec, -0.1):beam(spec, 0.1)] - 3.75
    assert abs(hits.mean()) < 0.015 and 0.01 < hits.std() < 0.04


def walker(x, y, yaw, distance):
    spec = PersonSpec("p", False, 1.75, yaw, 0.0, (), ((x, y),), (0.0,),
                      Clothing(Material((200, 30, 30)), Material((30, 30, 120))))
    return body(spec, PersonState(x, y, yaw, True, distance, None), 1)[0]


def test_a_walking_persons_legs_swing_and_the_shipped_leg_detector_finds_them():
    detector = LegDetector(LegClassifier.load(share_path("data", "laser", "leg_detector.onnx")))
    renderer, exact = LaserRenderer(LaserSpec(x=0.0), []), LaserRenderer(EXACT, [])
    found, previous = 0, None
    for step in range(10):
        parts = walker(2.5, 0.5, math.pi / 2, 0.1 * step)
        ranges = renderer.ranges((0.0, 0.0, 0.0), parts)
        assert 8 <= np.isfinite(ranges).sum() <= 60   # two legs of ~0.14 m at 2.5 m
        clean = exact.ranges((0.0, 0.0, 0.0), parts)
        if previous is not None:
            assert not np.array_equal(clean, previous)                          # the legs swing
        previous = clean
        spec = renderer.spec
        people = detector.detect(Scan(ranges, spec.angle_min, spec.angle_increment, spec.min_range,
                                      spec.max_range)).people
        if any(math.hypot(p.position[0] - 2.5, p.position[1] - 0.5) < 0.15 for p in people):
            found += 1
    assert found >= 6                     # 7 of 10 here; the detector's recall on real bags is 0.72


def test_scenario_robot_laser_overrides_and_errors():
    clothing = {"shirt": {"color": [200, 0, 0]}, "pants": {"color": [0, 0, 90]}}
    base = {"map": {"size": [6, 6], "origin": [-3, -3]},
            "people": [{"name": "t", "target": True, "path": [[2, 0]], "clothing": clothing}]}
    plain = parse_scenario(dict(base, robot={"pose": [0, 0, 0]}))
    assert plain.robot.laser == LaserSpec()
    custom = parse_scenario(dict(base, robot={"pose": [0, 0, 0],
                                              "laser": {"fov": 180, "rate": 10, "seed": 2}}))
    assert ((custom.robot.laser.fov, custom.robot.laser.rate, custom.robot.laser.seed)
            == (180.0, 10.0, 2))
    for bad, where in (({"fov": 400}, "robot.laser.fov"), ({"range": 3}, "unknown keys"),
                       ({"rate": "fast"}, "robot.laser.rate"),
                       ({"max_range": 0.01}, "robot.laser.max_range"),
                       ({"seed": 1.5}, "robot.laser.seed"), ([1, 2], "robot.laser")):
        with pytest.raises(ValueError, match=where.replace(".", r"\.")):
            parse_scenario(dict(base, robot={"pose": [0, 0, 0], "laser": bad}))


def test_cast_names_the_person_each_beam_hit():
    wall = Prism(rectangle((4.0, 0.0), (0.2, 10.0), 0.0), 0.0, 2.5, GREY)
    near = Cylinder((2.0, 0.0), 0.0, 0.1, 0.1, 0.0, 1.0, GREY, 3)
    far = Cylinder((3.0, 0.0), 0.0, 0.3, 0.3, 0.0, 1.0, GREY, 5)   # half hidden by the near one
    ranges, instance = LaserRenderer(EXACT, [wall]).cast((0.0, 0.0, 0.0), [near, far])
    centre = beam(EXACT, 0.0)
    assert instance[centre] == 3 and ranges[centre] == pytest.approx(1.9, abs=1e-3)
    assert instance[beam(EXACT, 0.08)] == 5 and instance[beam(EXACT, 0.5)] == 0
    assert set(np.unique(instance)) == {0, 3, 5}
