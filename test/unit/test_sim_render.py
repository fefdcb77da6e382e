"""followme.sim.render: geometry of the level pinhole renderer, occlusion, patterns."""
import math

import numpy as np
import pytest

from followme.core.perception.camera import PinholeCamera
from followme.sim.people import PersonState, body
from followme.sim.render import Cylinder, Prism, Renderer, Sphere, d415, pattern_mask
from followme.sim.scenario import Clothing, Material, PersonSpec
from followme.sim.world import rectangle

K = d415(320, 240)
CAMERA = (0.0, 0.0, 1.2, 0.0)          # x, y, z, yaw: level, looking along +x
GREY = Material((128, 128, 128))


def person(name="p", shirt=(200, 30, 30), x=3.0, y=0.0):
    spec = PersonSpec(name, False, 1.75, math.pi, 0.0, (), ((x, y),), (0.0,),
                      Clothing(Material(shirt, "hstripes", (240, 240, 240), 0.1),
                               Material((30, 30, 120))))
    return spec, PersonState(x, y, math.pi, False, 0.0, None)


def test_a_cylinder_at_known_distance_covers_the_right_columns_and_depth():
    r, d = 0.2, 3.0
    frame = Renderer(K).render(CAMERA, [Cylinder((d, 0.0), 0.0, r, r, 0.0, 2.0, GREY, 7)])
    row = int(round(K.cy))                                   # the horizon row (height 1.2 m)
    cols = np.nonzero(frame.instance[row] == 7)[0]
    half_angle = math.asin(r / d)                            # tangent rays
    expected = (K.cx - K.fx * math.tan(half_angle), K.cx + K.fx * math.tan(half_angle))
    assert abs(cols[0] - expected[0]) <= 1.0 and abs(cols[-1] - expected[1]) <= 1.0
    centre = int(round(K.cx))
    assert frame.depth[row, centre] == pytest.approx(d - r, abs=0.01)
    # Off-centre, the optical depth of the front surface follows the circle exactly.
    u = cols[0] + 3
    a = (u - K.cx) / K.fx
    s = (d - math.sqrt(r * r * (1 + a * a) - (a * d) ** 2)) / (1 + a * a)
    assert frame.depth[row, u] == pytest.approx(s, abs=0.01)
    # Its top at 2.0 m projects to the right row at that distance.
    top = np.nonzero(frame.instance[:, centre] == 7)[0][0]
    assert abs(top - (K.cy - K.fy * (2.0 - 1.2) / (d - r))) <= 1.5


def test_b_flat_wall_and_floor_depth():
    wall = Prism(rectangle((5.05, 0.0), (0.1, 20.0), 0.0), 0.0, 2.5, GREY)
    frame = Renderer(K).render(CAMERA, [wall])
    top = int(math.ceil(K.cy - K.fy * (2.5 - 1.2) / 5.0))     # the wall's top edge at 5 m
    # a plane facing the camera
    np.testing.assert_allclose(frame.depth[top + 1:int(K.cy)], 5.0, atol=1e-3)
    assert (frame.depth[:top - 1] == 0).all()                                    # above it: nothing
    v = K.height - 1                                        # bottom row: the floor
    assert frame.depth[v, 10] == pytest.approx(1.2 * K.fy / (v - K.cy), abs=1e-3)
    assert (frame.instance == 0).all()


def test_c_nearer_person_hides_farther_one_in_depth_and_mask():
    near_spec, near_state = person("near", x=2.0)
    far_spec, far_state = person("far", shirt=(30, 160, 30), x=4.0)
    parts = body(near_spec, near_state, 1)[0] + body(far_spec, far_state, 2)[0]
    frame = Renderer(K).render(CAMERA, parts)
    chest = int(round(K.cy))
    centre = int(round(K.cx))
    assert frame.instance[chest, centre] == 1
    assert frame.depth[chest, centre] == pytest.approx(2.0 - 0.12, abs=0.01)
    # The far person is seen only where the near one is not (above the near head, nowhere else
    # in the same columns), and every pixel's depth belongs to its id.
    far_pixels = frame.instance == 2
    assert far_pixels.sum() < 0.5 * (frame.instance == 1).sum()
    assert np.all(frame.depth[far_pixels] > 3.7) and np.all(frame.depth[frame.instance == 1] < 2.3)
    # The far person alone covers pixels the near one hides.
    alone = Renderer(K).render(CAMERA, body(far_spec, far_state, 2)[0])
    hidden = (alone.instance == 2) & (frame.instance == 1)
    assert hidden.sum() > 100


def test_d_box_top_is_seen_from_above():
    table = Prism(rectangle((2.0, 0.0), (1.0, 1.0), 0.0), 0.0, 0.8, GREY, 3)
    frame = Renderer(K).render(CAMERA, [table])
    ids = frame.instance[:, int(K.cx)]
    rows = np.nonzero(ids == 3)[0]
    # The top face (z = 0.8) is visible from 1.5 m (front edge) to 2.5 m (back edge).
    top_row = K.cy + K.fy * (1.2 - 0.8) / 2.5
    assert abs(rows[0] - top_row) <= 1.5
    assert frame.depth[rows[0], int(K.cx)] == pytest.approx(2.5, abs=0.05)


def test_e_sphere_depth_and_far_surfaces_have_no_depth():
    frame = Renderer(K, max_range=4.0).render(
        CAMERA, [Sphere((3.0, 0.0, 1.2), 0.15, GREY, 0.0, 4),
                 Prism(rectangle((6.0, 0.0), (0.2, 10.0), 0.0), 0, 2.5, GREY)])
    assert frame.depth[int(round(K.cy)), int(round(K.cx))] == pytest.approx(2.85, abs=0.01)
    assert frame.depth[80, 10] == 0.0                         # the wall at 6 m is beyond 4 m ...
    assert tuple(frame.rgb[80, 10]) != tuple(Renderer(K).background)     # ... but has colour


def test_f_patterns_and_distinct_clothing():
    z = np.linspace(0, 0.6, 61)
    stripes = pattern_mask(Material((0, 0, 0), "hstripes", scale=0.1), np.zeros_like(z), z, 0.6)
    assert 0.4 < stripes.mean() < 0.6 and np.count_nonzero(np.diff(stripes.astype(int))) >= 5
    logo = pattern_mask(Material((0, 0, 0), "logo", scale=0.05), np.array([0.0, 0.3]),
                        np.array([0.42, 0.42]), 0.6)
    assert logo.tolist() == [True, False]
    spec, state = person()
    frame = Renderer(K).render(CAMERA, body(spec, state, 1)[0])
    shirt = frame.rgb[(frame.instance == 1) & (np.arange(K.height)[:, None] < K.cy + 10)]
    assert {tuple(c) for c in (shirt // 64).tolist()} >= {(2, 0, 0), (3, 3, 3)}     # red and white


def test_g_intrinsics_and_renderer_validate():
    with pytest.raises(ValueError, match="fx"):
        PinholeCamera(fx=-1.0, fy=300.0, cx=160.0, cy=120.0, width=320, height=240)
    with pytest.raises(ValueError, match="width"):
        PinholeCamera(fx=300.0, fy=300.0, cx=160.0, cy=120.0, width=0, height=240)
    with pytest.raises(ValueError, match="max_range"):
        Renderer(K, max_range=0.0)
    with pytest.raises(ValueError, match="camera_pose"):
        Renderer(K).render((0.0, 0.0, -1.0, 0.0), [])
    r = Renderer(K)
    u, v, depth = r.project(CAMERA, (3.0, 0.0, 1.2))
    assert (u, v, depth) == pytest.approx((K.cx, K.cy, 3.0))
    assert r.project(CAMERA, (-1.0, 0.0, 1.0)) is None


def test_culling_what_is_out_of_view_changes_no_pixel():
    rng = np.random.default_rng(3)
    scene = [Prism(rectangle((x, y), (0.8, 0.5), yaw), 0.0, 1.0, GREY)
             for x, y, yaw in rng.uniform(-6, 6, (12, 3))]
    scene += [Cylinder((x, y), 0.3, 0.2, 0.12, 0.0, 1.5, GREY, k + 1)
              for k, (x, y) in enumerate(rng.uniform(-6, 6, (8, 2)))]
    scene += [Sphere((x, y, 1.6), 0.11, GREY, 0.0, 20 + k)
              for k, (x, y) in enumerate(rng.uniform(-6, 6, (8, 2)))]
    culled, full = Renderer(K), Renderer(K)
    full.cull = False
    for yaw in np.linspace(-math.pi, math.pi, 9):
        pose = (0.3, -0.2, 1.2, yaw)
        a, b = culled.render(pose, scene), full.render(pose, scene)
        for name in ("rgb", "depth", "instance"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), (yaw, name)
