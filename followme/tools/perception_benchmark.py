"""Speed of the perception pipeline (segmentation + Re-ID + identification + localisation) per
number of people in the frame: the ``scripts/benchmark_perception`` tool.

Frames with N = 1, 2, 5, 10 people are cut from the real crowded MOT17 frames (``--data``, a
MOT17-style folder: ``<seq>/img1/*.jpg`` and ``<seq>/gt/gt.txt``; default: the ``mot17-mini`` set
when ``make data`` fetched it, else ``sim``: the simulator's rendered crowds of
:mod:`followme.tools.sim_scenes`, which need nothing beside the package): in each image, the 4:3
window (at least 480 px tall, so never upscaled) that holds exactly N visible pedestrians (ground
truth), cuts as few others as possible and shows its smallest person the largest is resized to
640x480, like a RealSense colour frame, with a synthetic depth plane at 3 m; the frames with the
fewest cut pedestrians are used. The real RGB-D bag frames of test/data/rgbd (one person) join
the N = 1 set when the test helper and rosbag are available. MOT17 is CC BY-NC-SA: it is read
from ``--data``, never copied.

The segmenter does not always find exactly N people. So that the Re-ID and localisation stages
always scale with N, its persons are topped up with the scene's ground-truth boxes (box-shaped
masks) when it finds fewer, and cut to its N best when it finds more; ``detected`` reports how
many it found, ``matched`` how many of them hit a ground-truth box (IoU >= 0.5). The target model
is calibrated on the person of the bag frames (flipped and shifted crops) before timing.
"""
import argparse
import dataclasses
import glob
import json
import logging
import os
import sys
import time
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence

import cv2
import numpy as np

from followme.core.perception import defaults
from followme.core.perception.camera import PinholeCamera
from followme.core.perception.pipeline import STAGES, Frame, PerceptionPipeline
from followme.core.perception.reid import EXTRACTORS, make_extractor
from followme.core.perception.reid.base import FeatureExtractor, masked_crop
from followme.core.perception.segmentation import BACKENDS as SEGMENTERS
from followme.core.perception.segmentation import make_segmenter
from followme.core.perception.segmentation.base import PersonInstance, Segmenter
from followme.package_data import share_path
from followme.sim.render import d415
from followme.tools.external_data import fetched
from followme.tools.sim_scenes import crowd_frames

log = logging.getLogger(__name__)

# the checkout, through a devel space's links
REPO = os.path.dirname(os.path.realpath(share_path("package.xml")))
SIM_DATA = "sim"     # --data sim: the simulator's crowds
DEFAULT_BAGS = os.path.join(REPO, "test", "data", "rgbd")
SIZE = (640, 480)
# a RealSense D435 colour camera at 640x480, roughly
SYNTHETIC_CAMERA = PinholeCamera(fx=615.0, fy=615.0, cx=319.5, cy=239.5,
                                 width=SIZE[0], height=SIZE[1])
PLANE_DEPTH_M = 3.0
MIN_VISIBILITY = 0.4     # a pedestrian at least this visible (MOT17 gt) counts as in the frame
MIN_INSIDE = 0.7         # ... when this fraction of its box is inside the window
CUT_INSIDE = 0.2         # a visible pedestrian this much inside, but not counted, is a cut one


@dataclass
class Scene:
    """One benchmark frame: the RGB-D frame and its N ground-truth persons (for the top-up)."""

    name: str
    frame: Frame
    truth: List[PersonInstance]


def box_iou(a: Sequence[float], b: Sequence[float]) -> float:
    """Intersection over union of two (x0, y0, x1, y1) boxes."""
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    if w <= 0 or h <= 0:
        return 0.0
    inter = w * h
    return inter / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter)


class TopUpSegmenter(Segmenter):
    """Wraps a real segmenter so a scene always yields exactly ``len(truth)`` persons.

    Set :attr:`truth` before each frame; after it, :attr:`detected` and :attr:`matched` say what
    the wrapped segmenter found by itself.
    """

    name = "benchmark_top_up"

    def __init__(self, inner: Segmenter):
        self.inner = inner
        self.truth: List[PersonInstance] = []
        self.detected = 0
        self.matched = 0

    def segment(self, rgb: np.ndarray) -> List[PersonInstance]:
        """The wrapped segmenter's N best persons, then ground-truth ones it missed, N in all."""
        found = sorted(self.inner.segment(rgb), key=lambda p: -p.score)
        self.detected = len(found)
        self.matched = sum(any(box_iou(t.box, p.box) >= 0.5 for p in found) for t in self.truth)
        persons = found[:len(self.truth)]
        missed = [t for t in self.truth if all(box_iou(t.box, p.box) < 0.5 for p in persons)]
        # a detection may cover two persons: then pad with matched ones too
        missed += [t for t in self.truth if not any(t is m for m in missed)]
        return persons + missed[:len(self.truth) - len(persons)]

    def close(self) -> None:
        """Close the wrapped segmenter."""
        self.inner.close()


def read_mot_gt(path: str) -> np.ndarray:
    """Pedestrian rows of a MOT17 gt.txt: [frame, id, x0, y0, x1, y1, visibility]."""
    rows = np.loadtxt(path, delimiter=",", ndmin=2)
    rows = rows[(rows[:, 6] == 1) & (rows[:, 7] == 1)]
    return np.column_stack([rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 2] + rows[:, 4],
                            rows[:, 3] + rows[:, 5], rows[:, 8]])


def _windows(width: int, height: int, step: int = 32) -> np.ndarray:
    """4:3 windows (x0, y0, x1, y1) over the image,
    from 480 px tall (never upscaled) to its height."""
    out = []
    for h in range(SIZE[1], height + 1, 40):
        w = int(round(h * SIZE[0] / SIZE[1]))
        if w > width:
            break
        xs, ys = np.meshgrid(np.arange(0, width - w + 1, step), np.arange(0, height - h + 1, step))
        out.append(np.column_stack([xs.ravel(), ys.ravel(), xs.ravel() + w, ys.ravel() + h]))
    return np.concatenate(out).astype(np.float64)


def best_window(boxes: np.ndarray, visibility: np.ndarray, count: int, width: int, height: int):
    """The 4:3 window holding exactly ``count`` visible boxes that cuts the fewest others and,
    among those, shows its smallest person the largest.

    Returns (window, indices of the boxes in it, number cut) or None.
    """
    win = _windows(width, height)
    w, b = win[:, None, :], boxes[None, :, :]
    iw = np.clip(np.minimum(w[..., 2], b[..., 2]) - np.maximum(w[..., 0], b[..., 0]), 0, None)
    ih = np.clip(np.minimum(w[..., 3], b[..., 3]) - np.maximum(w[..., 1], b[..., 1]), 0, None)
    inside = iw * ih / ((boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1]))[None]
    present = (inside >= MIN_INSIDE) & (visibility[None] >= MIN_VISIBILITY)
    cut = ((inside >= CUT_INSIDE) & ~present & (visibility[None] >= MIN_VISIBILITY / 2)).sum(axis=1)
    ok = np.flatnonzero(present.sum(axis=1) == count)
    if ok.size == 0:
        return None
    heights = np.where(present[ok], (boxes[:, 3] - boxes[:, 1])[None], np.inf).min(axis=1)
    best = ok[np.lexsort((-heights / (win[ok, 3] - win[ok, 1]), cut[ok]))[0]]
    return win[best], np.flatnonzero(present[best]), int(cut[best])


def box_instance(box: Sequence[float], width: int, height: int) -> PersonInstance:
    """A ground-truth person with a box-shaped mask."""
    x0, y0 = max(0, int(np.floor(box[0]))), max(0, int(np.floor(box[1])))
    x1, y1 = min(width, int(np.ceil(box[2]))), min(height, int(np.ceil(box[3])))
    mask = np.zeros((height, width), bool)
    mask[y0:y1, x0:x1] = True
    return PersonInstance(mask=mask, box=(float(x0), float(y0), float(x1), float(y1)), score=0.0)


def mot_scenes(data_dir: str, count: int, limit: int) -> List[Scene]:
    """Up to ``limit`` 640x480 scenes with ``count`` pedestrians, one per MOT17 image at most."""
    candidates = []
    for gt_path in sorted(glob.glob(os.path.join(data_dir, "*", "gt", "gt.txt"))):
        seq_dir = os.path.dirname(os.path.dirname(gt_path))
        gt = read_mot_gt(gt_path)
        for image_path in sorted(glob.glob(os.path.join(seq_dir, "img1", "*.jpg"))):
            rows = gt[gt[:, 0] == int(os.path.splitext(os.path.basename(image_path))[0])]
            if len(rows) < count:
                continue
            image = cv2.imread(image_path, cv2.IMREAD_COLOR)
            if image is None:
                raise ValueError(f"data: cannot read image {image_path}")
            found = best_window(rows[:, 2:6], rows[:, 6], count, image.shape[1], image.shape[0])
            if found is not None:
                window, _, cut = found
                smallest = (rows[found[1], 5] - rows[found[1], 3]).min() / (window[3] - window[1])
                candidates.append(((cut, -smallest), image_path, image, rows, found))
    candidates.sort(key=lambda c: c[0])   # fewest cut pedestrians, then the largest people
    scenes = []
    for _, image_path, image, rows, (window, idx, cut) in candidates[:limit]:
        x0, y0, x1, y1 = window.astype(int)
        rgb = cv2.resize(image[y0:y1, x0:x1, ::-1], SIZE, interpolation=cv2.INTER_AREA)
        s = SIZE[0] / (x1 - x0)
        truth = [box_instance(((b[0] - x0) * s, (b[1] - y0) * s, (b[2] - x0) * s, (b[3] - y0) * s),
                              *SIZE)
                 for b in rows[idx, 2:6]]
        depth = np.full((SIZE[1], SIZE[0]), PLANE_DEPTH_M, np.float32)
        sequence = os.path.basename(os.path.dirname(os.path.dirname(image_path)))
        name = (f"{sequence}/{os.path.basename(image_path)} "
                f"window {window.astype(int).tolist()} ({cut} cut)")
        scenes.append(Scene(name, Frame(np.ascontiguousarray(rgb), depth, SYNTHETIC_CAMERA, 0.0),
                            truth))
    return scenes


def sim_scenes(_data: str, count: int, limit: int) -> List[Scene]:
    """``limit`` simulator-rendered scenes of ``count`` people
    (:mod:`followme.tools.sim_scenes`)."""
    camera = d415(*SIZE)
    scenes = []
    for name, rgb, depth, masks in crowd_frames(count, limit):
        truth = []
        for mask in masks:
            ys, xs = np.nonzero(mask)
            truth.append(PersonInstance(mask, (float(xs.min()), float(ys.min()),
                                               float(xs.max() + 1), float(ys.max() + 1)), 0.0))
        scenes.append(Scene(name, Frame(rgb, depth, camera, 0.0), truth))
    return scenes


def _near_blob(depth: np.ndarray, x0: int = 200, x1: int = 440, near: float = 1.2,
               far: float = 2.5):
    """The largest connected near-depth blob in a central band: the person of the bag frames."""
    band = np.zeros(depth.shape, np.uint8)
    with np.errstate(invalid="ignore"):
        band[:, x0:x1] = (depth[:, x0:x1] > near) & (depth[:, x0:x1] < far)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(band, connectivity=8)
    return None if n < 2 else labels == 1 + np.argmax(stats[1:, cv2.CC_STAT_AREA])


def bag_scenes(frames) -> List[Scene]:
    """Scenes of real RGB-D frames with one person (objects with .rgb, .depth metres, .K, .width,
    .height, .name, as :func:`followme.ros.rgbd_bag.read_rgbd_bag` gives), the person's mask
    taken from the near depth blob."""
    scenes = []
    for f in frames:
        mask = _near_blob(f.depth)
        if mask is None:
            continue
        ys, xs = np.nonzero(mask)
        box = (float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1))
        truth = PersonInstance(mask, box, 0.0)
        camera = PinholeCamera.from_intrinsics(f.K, f.width, f.height)
        scenes.append(Scene("bag " + f.name, Frame(f.rgb, f.depth, camera, 0.0), [truth]))
    return scenes


def read_bags(bag_reader, folder) -> list:
    """Every frame of the bags in ``folder``;
    [] (with a warning) when there are none or they fail."""
    paths = sorted(glob.glob(os.path.join(folder, "*.bag")))
    if not paths:
        log.warning("no bags in %s: the real bag frames are left out", folder)
        return []
    frames = []
    for path in paths:
        try:
            # recorded depth may be stamped a few hundred ms from its colour image
            frames += bag_reader(path, slop=0.5)
        except (OSError, ValueError) as exc:
            log.warning("cannot read %s (%s): left out", path, exc)
    return frames


def calibrate_target(extractor: FeatureExtractor, scenes: Sequence[Scene]):
    """A TargetModel calibrated on the one person of ``scenes`` (crops, mirrored and shifted)."""
    from followme.core.target.model import TargetModel

    crops = []
    for scene in scenes:
        person = scene.truth[0]
        x0, y0, x1, y1 = person.box
        for dx in (-0.06, -0.03, 0.0, 0.03, 0.06):
            shift = dx * (x1 - x0)
            crop = masked_crop(scene.frame.rgb, person.mask, (x0 + shift, y0, x1 + shift, y1))
            crops += [crop, np.ascontiguousarray(crop[:, ::-1])]
    return TargetModel.calibrate(extractor.extract(crops), extractor=extractor.name)


def benchmark(pipeline: PerceptionPipeline, scenes_by_count: Dict[int, List[Scene]],
              repeats: int, state_factory=None, warmup: int = 12) -> List[dict]:
    """Time ``pipeline`` on every scene ``repeats`` times; one row (medians) per person count.

    ``pipeline.segmenter`` must be a :class:`TopUpSegmenter`. With ``state_factory`` (a callable
    returning a :class:`~followme.core.target.state.TargetState` with ``identity="track"``), each
    scene is a clip of people standing still at 10 Hz: a fresh state, ``warmup`` untimed frames (the
    tracks are born and settle, the target is confirmed), then ``repeats`` timed frames, each one
    plan (the ``tracking`` stage) -> Re-ID of the people it asks for -> step (``identification``).
    """
    topup = pipeline.segmenter
    rows = []
    for count, scenes in scenes_by_count.items():
        topup.truth = scenes[0].truth
        pipeline.process(scenes[0].frame)           # warm-up: first batch of this size
        stage_ms = {stage: [] for stage in STAGES}
        totals, detected, matched, calls = [], [], [], []
        for scene in scenes:
            topup.truth = scene.truth
            state = None if state_factory is None else state_factory()
            for k in range(repeats + (0 if state is None else warmup)):
                frame = dataclasses.replace(scene.frame, stamp=0.1 * k)
                start = time.perf_counter()
                if state is None:
                    result = pipeline.process(frame)
                else:
                    positions = []

                    def select(persons, state=state, frame=frame, positions=positions):
                        positions[:] = [p.centroid_camera for p in persons]
                        return state.plan(persons, positions, frame.stamp)

                    result = state.step(pipeline.process(frame, select=select), positions,
                                        frame.stamp).result
                elapsed = (time.perf_counter() - start) * 1000.0
                if state is not None and k < warmup:
                    continue
                totals.append(elapsed)
                for stage in STAGES:
                    stage_ms[stage].append(result.stage_ms[stage])
                detected.append(topup.detected)
                matched.append(topup.matched)
                calls.append(result.reid_calls)
        total = float(np.median(totals))
        rows.append({"persons": count, "frames": len(scenes), "detected": float(np.mean(detected)),
                     "matched": float(np.mean(matched)), "hz": round(1000.0 / total, 2),
                     "total_ms": round(total, 2), "reid_calls": round(float(np.mean(calls)), 2),
                     "stages_ms": {s: round(float(np.median(v)), 2) for s, v in stage_ms.items()}})
    return rows


def format_table(rows: List[dict], header: str) -> str:
    """The human-readable table of :func:`benchmark` rows."""
    lines = [header,
             "Re-ID and localisation always run on N persons: the segmenter's "
             "persons are topped up",
             "with ground-truth boxes (or cut to its N best); "
             "'detected' = what it found by itself,",
             "'matched' = how many of those hit a ground-truth person (IoU >= 0.5). Medians in ms.",
             f"{'persons':>7} {'frames':>6} {'detected':>8} {'matched':>7} "
             f"{'segmentation':>13} {'reid':>7} {'reid calls':>10} {'tracking':>8} "
             f"{'identification':>14} {'localisation':>12} {'total':>8} {'Hz':>6}"]
    for r in rows:
        s = r["stages_ms"]
        lines.append(f"{r['persons']:7d} {r['frames']:6d} {r['detected']:8.1f} "
                     f"{r['matched']:7.1f} {s['segmentation']:13.1f} {s['reid']:7.1f} "
                     f"{r['reid_calls']:10.2f} {s['tracking']:8.2f} {s['identification']:14.2f} "
                     f"{s['localisation']:12.2f} {r['total_ms']:8.1f} {r['hz']:6.1f}")
    return "\n".join(lines)


def parse_args(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="benchmark_perception",
        description="Median ms per perception stage and end-to-end Hz "
                    "for frames with 1, 2, 5, 10 people.")
    parser.add_argument("--data", default=None,
                        help="MOT17-style folder, or 'sim' for the simulator's crowds (default: "
                             "the mot17-mini set of `make data` where fetched, else sim)")
    parser.add_argument("--counts", type=int, nargs="+", default=[1, 2, 5, 10],
                        help="people per frame")
    parser.add_argument("--scenes", type=int, default=4, help="MOT17 frames per count (default 4)")
    parser.add_argument("--repeats", type=int, default=5, help="passes over the frames (default 5)")
    parser.add_argument("--threads", type=int, default=2,
                        help="torch and OpenCV threads (default 2)")
    parser.add_argument("--segmenter", default=defaults.SEGMENTER,
                        help="segmentation backend (default %(default)s)",
                        choices=sorted(n for n in SEGMENTERS if n != "ground_truth"))
    parser.add_argument("--segmenter-model", help="model_path for the yolo_onnx segmenter")
    parser.add_argument("--extractor", default=defaults.EXTRACTOR, choices=sorted(EXTRACTORS),
                        help="Re-ID backend (default %(default)s)")
    parser.add_argument("--extractor-weights", help="weights file for the Re-ID backend")
    parser.add_argument("--device", default="cpu",
                        help="Re-ID device: cpu, cuda or auto (default cpu)")
    parser.add_argument("--bags", default=DEFAULT_BAGS,
                        help="folder of RGB-D bags with one person in view, for the 1-person row "
                             "(default: the real bags in test/data/rgbd)")
    parser.add_argument("--no-bags", action="store_true", help="leave out the real bag frames")
    parser.add_argument("--identity", choices=("paper", "track"), default="track",
                        help="track: tracker + Re-ID only where the identity asks (steady state "
                             "of a clip of standing people); paper: every person's feature every "
                             "frame (default %(default)s)")
    parser.add_argument("--reid-runtime", choices=("auto", "torch", "onnxruntime"), default="auto",
                        help="runtime of the torch Re-ID backends (auto: onnxruntime on the CPU; "
                             "default %(default)s)")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON list instead of the table")
    args = parser.parse_args(argv)
    for name in ("scenes", "repeats", "threads"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be >= 1")
    if min(args.counts) < 1:
        parser.error("--counts must be >= 1")
    return args


def main(argv: Optional[Sequence[str]] = None, segmenter: Optional[Segmenter] = None,
         extractor: Optional[FeatureExtractor] = None, bag_reader=None) -> int:
    """Run the benchmark; ``segmenter`` / ``extractor`` replace the named backends (tests).

    ``bag_reader(path) -> frames`` reads the ``--bags`` (the script passes
    :func:`followme.ros.rgbd_bag.read_rgbd_bag`; this module stays ROS-free); without one the
    bag frames are left out.
    """
    args = parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="[%(levelname)s] %(name)s: %(message)s")
    import torch

    torch.set_num_threads(args.threads)
    cv2.setNumThreads(args.threads)
    if args.data is None:
        args.data = fetched("mot17-mini") or SIM_DATA
    if args.data != SIM_DATA and not os.path.isdir(args.data):
        print(f"benchmark_perception: --data {args.data} is not a folder (MOT17-style, e.g. the "
              "mot17-mini set of `make data`; or --data sim)", file=sys.stderr)
        return 2
    scenes_of = sim_scenes if args.data == SIM_DATA else mot_scenes
    if segmenter is None:
        params = {"model_path": args.segmenter_model} if args.segmenter_model else {}
        if args.segmenter in ("yolo_onnx", "yolox"):
            params["num_threads"] = args.threads
        segmenter = make_segmenter(args.segmenter, **params)
    if extractor is None:
        params = {"weights": args.extractor_weights} if args.extractor_weights else {}
        if args.extractor not in ("onnx", "openvino"):
            params["runtime"] = args.reid_runtime
        if args.extractor != "openvino":        # the OpenVINO CPU plugin: no device choice here
            params["device"] = args.device
        extractor = make_extractor(args.extractor, num_threads=args.threads, **params)
    bags = ([] if args.no_bags or bag_reader is None
            else bag_scenes(read_bags(bag_reader, args.bags)))
    scenes_by_count = {}
    for count in args.counts:
        scenes = scenes_of(args.data, count, args.scenes) + (bags if count == 1 else [])
        if not scenes:
            log.warning("no frame in %s holds %d people: count left out", args.data, count)
            continue
        scenes_by_count[count] = scenes
    if not scenes_by_count:
        print(f"benchmark_perception: no usable frames in {args.data}", file=sys.stderr)
        return 2
    one_person = bags or scenes_by_count.get(1) or scenes_of(args.data, 1, args.scenes)
    target_model = calibrate_target(extractor, one_person)
    state_factory = None
    if args.identity == "track":
        from followme.core.target.state import TargetState

        def state_factory():
            state = TargetState(extractor.name, extractor.dim, identity="track")
            state.set_model(target_model)
            return state
    with TopUpSegmenter(segmenter) as topup:
        pipeline = PerceptionPipeline(topup, extractor, None if state_factory else target_model)
        rows = benchmark(pipeline, scenes_by_count, args.repeats, state_factory)
    for row in rows:
        row["threads"], row["identity"] = args.threads, args.identity
        row["data"] = ("sim" if args.data == SIM_DATA
                       else os.path.basename(os.path.normpath(args.data)))
        row["reid_runtime"] = getattr(extractor, "runtime", args.extractor)
    if args.json:
        print(json.dumps(rows))
    else:
        print(format_table(rows, f"benchmark_perception: {segmenter.name} + {extractor.name}, "
                                 f"{args.threads} threads, {args.repeats} repeats, "
                                 f"identity {args.identity}, Re-ID runtime "
                                 f"{getattr(extractor, 'runtime', extractor.name)}, "
                                 f"frames {SIZE[0]}x{SIZE[1]}, data {args.data}"))
    return 0
