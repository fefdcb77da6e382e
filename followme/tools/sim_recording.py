"""Simulator-made recordings for ``evaluate_following``: frames + a ``frame x y w h`` labels file.

``python -m followme.tools.sim_recording OUT [--kind lookalike|twin] [--fps 15] [--width 640]``
renders a scripted scene (the ROS-free :mod:`followme.sim` world and renderer) from a robot
standing still, and writes ``OUT/frames/NNNNNN.png`` (RGB), ``OUT/instances/NNNNNN.png`` (16-bit
instance ids, for ``--segmenter ground_truth``), ``OUT/labels.txt`` (the target's visible box, ``0 0
0 0`` when fewer than ``min_pixels`` of it are visible) and ``OUT/scenario.yaml``.

Scenes (the kind of real recording issue 12 describes), at 3 m from the camera:

* ``lookalike``: the target stands alone and turns through a small loop (the calibration: the
  first 7 s, ``--calibration-frames 100`` at 15 fps), a person in similar dark clothes crosses
  between the camera and the target and then stays in view, the target leaves the view twice (to
  the left for 5 s, to the right for 3.5 s) and returns, a third person walks across the background.
* ``twin``: as above, but the crossing person is dressed exactly like the target (same clothes,
  same height).
"""
import argparse
import copy
import os
import sys

import cv2
import numpy as np
import yaml

from followme.sim.appearance import apply_lighting
from followme.sim.render import Renderer, d415
from followme.sim.scenario import parse_scenario
from followme.sim.world import CameraMount, World

TARGET_CLOTHING = {"shirt": {"color": [38, 42, 58]}, "pants": {"color": [28, 28, 34]},
                   "skin": [224, 172, 135], "hair": [45, 30, 20]}
SIMILAR_CLOTHING = {"shirt": {"color": [44, 44, 52], "pattern": "vstripes", "color2": [56, 56, 66],
                              "scale": 0.08},
                    "pants": {"color": [34, 32, 30]}, "skin": [230, 190, 160], "hair": [60, 45, 30]}
BACKGROUND_CLOTHING = {"shirt": {"color": [40, 130, 60], "pattern": "checks",
                                 "color2": [230, 220, 90], "scale": 0.08},
                       "pants": {"color": [160, 140, 100]}, "skin": [120, 85, 60],
                       "hair": [15, 10, 5]}


def scene(kind: str) -> dict:
    """The scenario dict of a ``kind`` of recording (see the module docstring)."""
    if kind not in ("lookalike", "twin"):
        raise ValueError(f"kind must be lookalike or twin, got {kind!r}")
    other = copy.deepcopy(TARGET_CLOTHING if kind == "twin" else SIMILAR_CLOTHING)
    return {
        "name": f"recording_{kind}", "duration": 36.0,
        "map": {"size": [14.0, 12.0], "origin": [-2.0, -6.0], "resolution": 0.05},
        "robot": {"pose": [0.0, 0.0, 0.0]},
        "people": [
            # 0-6 s a loop (front, sides, back: the calibration), stands until 12 s, out to the left
            # (14-19 s out of view), back, out to the right (27.5-31 s), back
            {"name": "target", "target": True, "height": 1.75, "yaw": 3.14,
             "speed": [0.4, 0.4, 0.4, 0.4, 1.0, 1.0, 1.0, 1.0],
             "path": [[3.0, 0.3, 1.0], [2.7, 0.7], [2.4, 0.3], [2.7, -0.1], [3.0, 0.3, 6.0],
                      [2.8, 3.6, 4.0], [3.2, 0.5, 2.0], [2.8, -3.5, 3.0], [3.0, 0.1]],
             "clothing": copy.deepcopy(TARGET_CLOTHING)},
            # in view from 8 s, crosses between camera and target at 11 s, then stays in view
            {"name": "other", "height": 1.75 if kind == "twin" else 1.72, "start_time": 5.0,
             "speed": 0.6, "path": [[1.9, -3.2], [1.9, 2.0], [4.4, -0.9]], "clothing": other},
            {"name": "background", "height": 1.82, "start_time": 4.0, "speed": 0.7,
             "path": [[7.5, 5.0], [7.5, -5.0], [8.5, -5.0], [8.5, 5.0]],
             "clothing": copy.deepcopy(BACKGROUND_CLOTHING)},
        ],
    }


def write_recording(out: str, kind: str = "lookalike", fps: float = 15.0, width: int = 640,
                    height: int = 480, duration: float = None, min_pixels: int = 400) -> int:
    """Render the scene into ``out`` (see the module docstring); returns the number of frames."""
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps!r}")
    spec = scene(kind)
    if duration is not None:
        spec["duration"] = float(duration)
    scenario = parse_scenario(spec, source=kind)
    world = World(scenario)
    renderer = Renderer(d415(width, height))
    mount = CameraMount()
    target_id = scenario.target_index + 1
    for sub in ("frames", "instances"):
        os.makedirs(os.path.join(out, sub), exist_ok=True)
    n = int(round(scenario.duration * fps))
    dt = 1.0 / fps
    with open(os.path.join(out, "labels.txt"), "w") as labels:
        labels.write(f"# {kind} recording from followme.tools.sim_recording, {fps:g} fps, "
                     f"{width}x{height}\n")
        for index in range(n):
            if index:
                world.step(dt, 0.0, 0.0)
            primitives, _ = world.primitives()
            frame = renderer.render(world.camera_pose(mount), primitives)
            rgb = apply_lighting(frame.rgb, world.light())
            cv2.imwrite(os.path.join(out, "frames", f"{index:06d}.png"),
                        np.ascontiguousarray(rgb[..., ::-1]))
            cv2.imwrite(os.path.join(out, "instances", f"{index:06d}.png"),
                        frame.instance.astype(np.uint16))
            ys, xs = np.nonzero(frame.instance == target_id)
            if xs.size >= min_pixels:
                labels.write(f"{index} {xs.min()} {ys.min()} {xs.max() + 1 - xs.min()} "
                             f"{ys.max() + 1 - ys.min()}\n")
            else:
                labels.write(f"{index} 0 0 0 0\n")
    with open(os.path.join(out, "scenario.yaml"), "w") as stream:
        yaml.safe_dump(spec, stream, sort_keys=False)
    return n


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="sim_recording", description=__doc__.split("\n\n")[0])
    parser.add_argument("out", help="output folder")
    parser.add_argument("--kind", choices=("lookalike", "twin"), default="lookalike")
    parser.add_argument("--fps", type=float, default=15.0)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--duration", type=float, help="s (default: the scene's 32 s)")
    args = parser.parse_args(argv)
    try:
        n = write_recording(args.out, args.kind, args.fps, args.width, args.height, args.duration)
    except (ValueError, OSError) as exc:
        print(f"sim_recording: {exc}", file=sys.stderr)
        return 2
    print(f"{n} frames in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
