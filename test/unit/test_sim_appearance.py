"""followme.sim.appearance and the scenario's appearance_changes / lighting: parsing, blending,
rendering, and the errors that name the bad field."""
import copy
import dataclasses
import os

import numpy as np
import pytest

from followme.sim.appearance import (
    apply_lighting,
    blend_material,
    clothing_at,
    first_change,
    light_at,
)
from followme.sim.render import Renderer, d415
from followme.sim.scenario import Material, load_scenario, parse_scenario
from followme.sim.world import CameraMount, World

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RED = {"color": [200, 0, 0], "pattern": "hstripes", "color2": [240, 240, 240], "scale": 0.1}
NAVY = {"color": [0, 0, 100], "pattern": "hstripes", "color2": [0, 0, 100], "scale": 0.1}
GOOD = {
    "map": {"size": [6.0, 4.0], "origin": [0.0, -2.0]},
    "robot": {"pose": [1.0, 0.0, 0.0]},
    "lighting": [{"t": 2.0, "duration": 4.0, "gain": 0.5, "tint": [255, 204, 102]},
                 {"t": 10.0, "gain": 1.0}],
    "people": [{"name": "t", "target": True, "path": [[3.5, 0.0]], "yaw": 3.14,
                "clothing": {"shirt": RED, "pants": {"color": [0, 90, 0]}},
                "appearance_changes": [{"t": 2.0, "duration": 4.0, "clothing": {"shirt": NAVY}},
                                       {"t": 8.0, "clothing": {"hair": [200, 200, 0]}}]}],
}


def scenario(edit=None):
    data = copy.deepcopy(GOOD)
    if edit:
        edit(data)
    return parse_scenario(data)


def test_a_changes_name_only_what_changes_and_chain():
    person = scenario().people[0]
    first, second = person.appearance_changes
    assert first.clothing.shirt == Material((0, 0, 100), "hstripes", (0, 0, 100), 0.1)
    assert first.clothing.pants == person.clothing.pants              # not named: unchanged
    assert second.duration == 0.0 and second.clothing.hair == (200, 200, 0)
    # builds on the previous change
    assert second.clothing.shirt == first.clothing.shirt
    assert scenario(lambda d: d.pop("lighting")).lighting == ()
    assert parse_scenario({k: v for k, v in GOOD.items()
                           if k != "lighting"}).people[0].appearance_changes


def change(k):
    return lambda d: d["people"][0]["appearance_changes"][k]


@pytest.mark.parametrize("edit, field", [
    (lambda d: change(0)(d).update(clothing={}),
     r"appearance_changes\[0\]\.clothing: names nothing"),
    (lambda d: change(0)(d).update(clothing={"hat": 1}),
     r"appearance_changes\[0\]\.clothing: unknown"),
    (lambda d: change(0)(d)["clothing"]["shirt"].update(color=[0, 0, 300]),
     r"people\[0\]\.appearance_changes\[0\]\.clothing\.shirt\.color"),
    (lambda d: change(1)(d).update(t=5.0), r"people\[0\]\.appearance_changes\[1\]\.t: .*before"),
    (lambda d: change(0)(d).update(duration=-1), r"appearance_changes\[0\]\.duration"),
    (lambda d: change(0)(d).pop("t"), r"appearance_changes\[0\]: missing field\(s\) \['t'\]"),
    (lambda d: d["people"][0].update(appearance_changes={"t": 1}),
     r"people\[0\]\.appearance_changes: expected a list"),
    (lambda d: d["lighting"][0].update(gain=0.0), r"lighting\[0\]\.gain"),
    (lambda d: d["lighting"][0].update(gain=5.0), r"lighting\[0\]\.gain"),
    (lambda d: d["lighting"][0].update(tint=[255, 255]), r"lighting\[0\]\.tint"),
    (lambda d: d["lighting"][1].update(t=3.0), r"lighting\[1\]\.t: .*before"),
    (lambda d: d["lighting"][0].update(colour=1), r"lighting\[0\]: unknown field"),
])
def test_b_bad_fields_are_named(edit, field):
    with pytest.raises(ValueError, match=field):
        scenario(edit)


def test_c_clothing_blends_over_the_change_and_a_new_pattern_shows_from_halfway():
    person = scenario().people[0]
    assert clothing_at(person, 1.9) == person.clothing
    middle = clothing_at(person, 4.0).shirt
    assert middle.color == (100, 0, 50) and middle.color2 == (120, 120, 170)
    assert clothing_at(person, 7.0).shirt == person.appearance_changes[0].clothing.shirt
    assert clothing_at(person, 7.0).hair == person.clothing.hair
    assert clothing_at(person, 8.0).hair == (200, 200, 0)            # duration 0: at once
    solid, checks = Material((0, 0, 0)), Material((100, 100, 100), "checks", (0, 0, 0), 0.3)
    assert (blend_material(solid, checks, 0.49).pattern == "solid"
            and blend_material(solid, checks, 0.49).scale == 0.1)
    assert (blend_material(solid, checks, 0.5).pattern == "checks"
            and blend_material(solid, checks, 0.5).scale == 0.3)
    assert (blend_material(checks, dataclasses.replace(checks, scale=0.1), 0.5).scale
            == pytest.approx(0.2))


def test_d_lighting_ramps_per_channel_and_scales_the_image():
    lighting = scenario().lighting
    np.testing.assert_allclose(light_at(lighting, 1.0), [1, 1, 1])
    np.testing.assert_allclose(light_at(lighting, 4.0), [0.75, 0.7, 0.6])
    np.testing.assert_allclose(light_at(lighting, 9.0), [0.5, 0.4, 0.2])
    np.testing.assert_allclose(light_at(lighting, 10.0), [1, 1, 1])     # back, at once
    rgb = np.full((2, 2, 3), 200, np.uint8)
    assert apply_lighting(rgb, [1, 1, 1]) is rgb
    np.testing.assert_array_equal(apply_lighting(rgb, [0.5, 2.0, 0.0])[0, 0], [100, 255, 0])
    with pytest.raises(ValueError, match="factor"):
        apply_lighting(rgb, [1, -1, 1])


def test_e_the_world_renders_the_target_in_the_clothing_of_the_time():
    world = World(scenario())
    renderer = Renderer(d415(160, 120))

    def torso_colour(t):
        world.t = t
        frame = renderer.render(world.camera_pose(CameraMount()), world.primitives()[0])
        mine = frame.instance == 1
        rows = np.nonzero(mine.any(axis=1))[0]
        band = np.zeros_like(mine)
        top, bottom = rows[0], rows[-1]
        band[top + (bottom - top) // 5: top + (bottom - top) // 2] = True    # the chest
        return frame.rgb[mine & band].astype(float).mean(axis=0)

    before, after = torso_colour(0.0), torso_colour(7.0)
    assert before[0] > before[2] + 40                  # red and white stripes
    assert after[2] > after[0] + 20                    # navy
    world.t = 4.0
    np.testing.assert_allclose(world.light(), [0.75, 0.7, 0.6])


def test_f_first_change_and_the_shipped_drift_scenarios():
    assert first_change(scenario()) == 2.0
    assert first_change(scenario(lambda d: (d.pop("lighting"),
                                            d["people"][0].pop("appearance_changes")))) is None
    drift = load_scenario(os.path.join(REPO, "test", "scenarios", "drift.yaml"))
    target = drift.people[drift.target_index]
    new_look = next(p for p in drift.people if p.name == "new_look")
    assert first_change(drift) == 18.0 and target.appearance_changes[0].duration >= 10.0   # gradual
    final = target.appearance_changes[-1].clothing
    assert ((new_look.clothing.shirt.color, new_look.clothing.pants)
            == (final.shirt.color, final.pants))
    assert (new_look.start_time
            >= target.appearance_changes[-1].t + target.appearance_changes[-1].duration)
    abrupt = load_scenario(os.path.join(REPO, "test", "scenarios", "drift_abrupt.yaml"))
    assert abrupt.people[0].appearance_changes[0].duration <= 2.0 and abrupt.lighting == ()
