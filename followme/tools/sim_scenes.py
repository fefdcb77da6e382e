"""Simulator-rendered crowds for ``benchmark_perception`` when no real crowd is at hand.

:func:`crowd_frames` renders ``count`` people standing 2.5-6 m in front of a level RealSense D415
(:mod:`followme.sim.render`, 640x480), spread across the field of view in up to two staggered rows,
each in different clothes, and returns each frame with every person's instance mask. The
benchmark's speed depends on how many people a frame holds and how large they are, not on who they
are, so these stand in for the real MOT17 crowd (``make data``) on a clone with no data beside it.
"""
import math
import random
from typing import List, Tuple

import numpy as np

from followme.sim.render import Renderer, d415
from followme.sim.scenario import parse_scenario
from followme.sim.world import CameraMount, World

PATTERNS = ("solid", "hstripes", "vstripes", "checks", "logo")
SKIN = ([224, 172, 135], [198, 134, 66], [141, 85, 36], [255, 219, 172], [120, 85, 60])
HAIR = ([45, 30, 20], [15, 10, 5], [160, 120, 60], [90, 60, 40], [200, 200, 200])
ROWS_M = (3.0, 5.0)          # distances of the two rows from the camera
MAX_PER_ROW = 6
# a person this visible counts as in the frame
MIN_PIXELS = 600
SIZE = (640, 480)            # the frames, as a RealSense colour stream


def _colour(rng: random.Random) -> List[int]:
    return [rng.randrange(20, 236) for _ in range(3)]


def _person(rng: random.Random, index: int, x: float, y: float) -> dict:
    return {"name": f"p{index}", "target": index == 0, "height": round(rng.uniform(1.6, 1.9), 2),
            "yaw": round(rng.uniform(-math.pi, math.pi), 2), "path": [[round(x, 3), round(y, 3)]],
            "clothing": {"shirt": {"color": _colour(rng), "pattern": rng.choice(PATTERNS),
                                   "color2": _colour(rng), "scale": 0.08},
                         "pants": {"color": _colour(rng)}, "skin": list(rng.choice(SKIN)),
                         "hair": list(rng.choice(HAIR))}}


def crowd_spec(count: int, seed: int = 0) -> dict:
    """The scenario dict of ``count`` people standing in view (row 1 first, then row 2)."""
    if count < 1 or count > MAX_PER_ROW * len(ROWS_M):
        raise ValueError(f"count must be 1..{MAX_PER_ROW * len(ROWS_M)}, got {count!r}")
    rng = random.Random(seed)
    camera = d415(*SIZE)
    half_fov = math.atan2(camera.width / 2.0, camera.fx) * 0.8  # keep clear of the image edge
    people = []
    near = (count + 1) // 2 if count > 3 else count   # two rows from four people on
    for row, in_row in enumerate((near, count - near)):
        distance = ROWS_M[row] + rng.uniform(-0.3, 0.3)
        for k in range(in_row):
            # evenly spread bearings; the second row sits in the gaps of the first
            bearing = half_fov * (2.0 * (k + 0.5 + 0.5 * row) / max(in_row + row, 1) - 1.0)
            x, y = distance * math.cos(bearing), distance * math.sin(bearing)
            people.append(_person(rng, len(people), x, y))
    return {"name": f"crowd_{count}_{seed}", "duration": 1.0,
            "map": {"size": [10.0, 12.0], "origin": [-2.0, -6.0], "resolution": 0.1},
            "robot": {"pose": [0.0, 0.0, 0.0]}, "people": people}


def crowd_frames(count: int,
                 scenes: int) -> List[Tuple[str, np.ndarray, np.ndarray, List[np.ndarray]]]:
    """``scenes`` renders in which exactly ``count`` people are visible: (name, rgb, depth in m,
    [mask per person]); layouts where someone is hidden behind another are passed over."""
    renderer = Renderer(d415(*SIZE))
    out = []
    for seed in range(20 * scenes):
        if len(out) == scenes:
            break
        spec = crowd_spec(count, seed)
        world = World(parse_scenario(spec, source=spec["name"]))
        primitives, _ = world.primitives()
        frame = renderer.render(world.camera_pose(CameraMount()), primitives)
        masks = [frame.instance == k for k in range(1, count + 1)]
        if any(m.sum() < MIN_PIXELS for m in masks):
            continue
        depth = np.where(frame.depth > 0, frame.depth, np.nan).astype(np.float32)
        out.append((spec["name"], frame.rgb, depth, masks))
    return out
