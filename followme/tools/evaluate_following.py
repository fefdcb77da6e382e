"""``scripts/evaluate_following``: the whole identity chain on an RGB recording, scored per frame.

Segmenter -> people tracker (association by image box: no depth) -> Re-ID where the identity asks
for it -> track-level target identity -- the product's own
:class:`~followme.core.target.state.TargetState` with ``identity="track"``, as perception_node runs
it --, after a calibration on the first ``--calibration-frames`` frames, each frame's calibration
sample being the detection that best overlaps the labelled target box (IoU >= 0.3). ``--rule paper``
scores the paper's per-frame rule instead (every person's feature every frame, the least d <= lambda
is the target); ``--rule both`` scores the track rule and adds the paper's numbers under the extra
key ``"paper"``. ``--adapt`` turns on the online adaptation (perception's ``~adapt``,
:class:`~followme.core.target.adaptation.AdaptiveIdentifier`) for every rule run. Every frame after
the calibration goes through the chain (labelled or not); the labelled ones are scored.

Labels: one line per frame, ``frame x y w h`` in pixels (frame 0-based; ``0 0 0 0``: the target
is out of view); frames without a line are not scored; ``#`` starts a comment. Scoring, after the
calibration frames: a frame is *correct* when the chosen person's box has IoU >= 0.5 with the
label, *wrong* when a person is chosen that does not (or the target is out of view), *missed*
when nobody is chosen but the target is in view. recall = correct / present, precision = correct /
(correct + wrong) (null when nothing was chosen), ``longest_wrong_s`` = the longest run of
consecutive wrong frames / fps, ``switches`` = changes of the chosen track between successive
frames with a choice, ``hz`` = scored frames per second of processing (segmentation, tracking,
Re-ID, identity; not decoding).
"""
import argparse
import csv
import dataclasses
import json
import logging
import os
import sys
import time
from dataclasses import dataclass
from typing import Dict, Iterator, List, Optional, Tuple

import cv2
import numpy as np

from followme.core.perception import defaults
from followme.core.perception.pipeline import FrameResult, PersonObservation
from followme.core.perception.reid import EXTRACTORS, make_extractor
from followme.core.perception.reid.base import masked_crop
from followme.core.perception.segmentation import BACKENDS, make_segmenter
from followme.core.target.metric import METRICS, metric_params_checked
from followme.core.target.model import TargetModel, minimum_samples
from followme.core.target.state import TargetState
from followme.core.tracking.boxes import iou_matrix
from followme.core.tracking.identity import TRACKING
from followme.core.tracking.tracker import PeopleTracker, PersonDetection, TrackerParams
from followme.tools.cli_args import key_value

log = logging.getLogger(__name__)

IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".ppm", ".tif", ".tiff")
KEYS = ("frames", "present", "absent", "recall", "precision", "wrong_frames", "longest_wrong_s",
        "switches", "hz")
CALIBRATION_MIN_IOU = 0.3
CORRECT_IOU = 0.5


def read_labels(path: str) -> Dict[int, Optional[Tuple[float, float, float, float]]]:
    """frame -> (x0, y0, x1, y1) or None (out of view); a bad line is a ValueError naming it."""
    labels = {}
    with open(path) as stream:
        for number, line in enumerate(stream, start=1):
            text = line.split("#", 1)[0].strip()
            if not text:
                continue
            parts = text.replace(",", " ").split()
            try:
                frame, x, y, w, h = int(parts[0]), *(float(v) for v in parts[1:])
            except (ValueError, TypeError, IndexError):
                raise ValueError(f"{path}:{number}: expected 'frame x y w h', "
                                 f"got {line.strip()!r}") from None
            if (len(parts) != 5 or frame < 0 or min(w, h) < 0
                    or not np.all(np.isfinite([x, y, w, h]))):
                raise ValueError(f"{path}:{number}: expected 'frame x y w h' "
                                 f"(frame >= 0, w, h >= 0), got {line.strip()!r}")
            if frame in labels:
                raise ValueError(f"{path}:{number}: frame {frame} is labelled twice")
            labels[frame] = None if w == 0 or h == 0 else (x, y, x + w, y + h)
    return labels


def read_frames(
    source: str, instances: Optional[str] = None
) -> Iterator[Tuple[int, np.ndarray, Optional[np.ndarray]]]:
    """(index, RGB, instance ids or None) of a video file or a folder of images (sorted names)."""
    if os.path.isdir(source):
        names = sorted(n for n in os.listdir(source) if n.lower().endswith(IMAGE_EXTENSIONS))
        if not names:
            raise ValueError(f"{source}: no images ({', '.join(IMAGE_EXTENSIONS)})")
        id_names = None
        if instances is not None:
            id_names = sorted(n for n in os.listdir(instances) if n.lower().endswith(".png"))
            if len(id_names) != len(names):
                raise ValueError(f"{instances}: {len(id_names)} instance images "
                                 f"for {len(names)} frames")
        for index, name in enumerate(names):
            bgr = cv2.imread(os.path.join(source, name), cv2.IMREAD_COLOR)
            if bgr is None:
                raise ValueError(f"{os.path.join(source, name)}: not an image OpenCV can read")
            ids = None if id_names is None else \
                cv2.imread(os.path.join(instances, id_names[index]), cv2.IMREAD_UNCHANGED)
            yield index, np.ascontiguousarray(bgr[..., ::-1]), ids
        return
    if instances is not None:
        raise ValueError("--instances needs VIDEO to be a folder of frames")
    capture = cv2.VideoCapture(source)
    if not capture.isOpened():
        raise ValueError(f"{source}: not a folder and not a video OpenCV can open")
    index = 0
    try:
        while True:
            ok, bgr = capture.read()
            if not ok:
                return
            yield index, np.ascontiguousarray(bgr[..., ::-1]), None
            index += 1
    finally:
        capture.release()


def video_fps(source: str) -> Optional[float]:
    """The frame rate a video file declares, None for a folder or when it declares none."""
    if os.path.isdir(source):
        return None
    capture = cv2.VideoCapture(source)
    fps = capture.get(cv2.CAP_PROP_FPS) if capture.isOpened() else 0.0
    capture.release()
    return float(fps) if fps and np.isfinite(fps) and fps > 0 else None


@dataclass
class FrameScore:
    """One scored frame of one rule."""

    frame: int
    present: bool
    # correct / wrong / missed / none (nobody chosen, target absent)
    outcome: str
    track_id: Optional[int]
    box: Optional[Tuple[float, float, float, float]]
    iou: float
    ratio: Optional[float]            # d / lambda of the chosen (or leading) person
    state: str
    confidence: float
    reid_calls: int


def judge(label, box) -> Tuple[str, float]:
    """(outcome, IoU) of choosing ``box`` (or nobody) when the target is at ``label``
    (or absent)."""
    if box is None:
        return ("missed" if label is not None else "none"), 0.0
    if label is None:
        return "wrong", 0.0
    overlap = float(iou_matrix(np.asarray([box], float), np.asarray([label], float))[0, 0])
    return ("correct" if overlap >= CORRECT_IOU else "wrong"), overlap


def summarise(scores: List[FrameScore], fps: float, seconds: float) -> Dict[str, object]:
    """The issue's metrics of one rule's scored frames."""
    present = sum(s.present for s in scores)
    correct = sum(s.outcome == "correct" for s in scores)
    wrong = sum(s.outcome == "wrong" for s in scores)
    longest = run = 0
    previous_frame = None
    for s in scores:
        consecutive = previous_frame is not None and s.frame == previous_frame + 1
        run = (run + 1 if consecutive else 1) if s.outcome == "wrong" else 0
        longest = max(longest, run)
        previous_frame = s.frame
    chosen = [s.track_id for s in scores if s.box is not None]
    switches = sum(a != b for a, b in zip(chosen, chosen[1:]))
    return {"frames": len(scores), "present": present, "absent": len(scores) - present,
            "recall": round(correct / present, 4) if present else None,
            "precision": round(correct / (correct + wrong), 4) if correct + wrong else None,
            "wrong_frames": wrong, "longest_wrong_s": round(longest / fps, 3), "switches": switches,
            "hz": round(len(scores) / seconds, 2) if seconds > 0 else None}


class Evaluation:
    """Runs the chain frame by frame (see the module docstring); :meth:`run` fills :attr:`scores`.

    One :class:`~followme.core.target.state.TargetState` per rule, as perception_node builds it
    (``identity`` = the rule, ``adapt`` / ``adapt_params`` its online adaptation), set to the model
    calibrated from the labelled frames; each rule computes the features it asks for itself, so its
    ``hz`` and Re-ID calls are its own. Track ids of the paper's choices come from a tracker run
    beside it (not timed).
    """

    def __init__(self, segmenter, extractor, fps: float, calibration_frames: int,
                 threshold_k: float = 2.0, rules=("track",), tracker_params: Optional[dict] = None,
                 identity_params: Optional[dict] = None, adapt: bool = False,
                 adapt_params: Optional[dict] = None, metric: Optional[dict] = None):
        self.segmenter, self.extractor = segmenter, extractor
        self.fps, self.calibration_frames, self.threshold_k = (float(fps), int(calibration_frames),
                                                               float(threshold_k))
        self.rules = tuple(rules)
        # TargetModel.calibrate's metric arguments
        self.metric = dict(metric or {"metric": "paper"})
        metric_params = {k: v for k, v in self.metric.items() if k != "metric"}
        self.states = {rule: TargetState(extractor.name, threshold_k=threshold_k, adapt=adapt,
                                         adapt_params=adapt_params, identity=rule,
                                         tracker_params=tracker_params,
                                         identity_params=identity_params,
                                         metric=self.metric["metric"],
                                         metric_params=metric_params) for rule in self.rules}
        # track ids for the paper's choices only (the track rule's TargetState has its own tracker)
        self.ids = (PeopleTracker(TrackerParams(**(tracker_params or {})))
                    if "paper" in self.rules else None)
        self.model: Optional[TargetModel] = None
        self.calibration_used = 0
        # rule -> track of the last calibration sample
        self._calibration_tracks: Dict[str, Optional[int]] = {}
        self.scores: Dict[str, List[FrameScore]] = {rule: [] for rule in self.rules}
        self.seconds: Dict[str, float] = {rule: 0.0 for rule in self.rules}

    def run(self, frames, labels) -> None:
        samples = []
        for index, rgb, ids in frames:
            if index == self.calibration_frames:
                self._calibrate(samples)
            stamp = index / self.fps
            start = time.perf_counter()
            instances = (self.segmenter.segment(rgb) if ids is None
                         else self.segmenter.segment(rgb, instance_ids=ids))
            segmentation = time.perf_counter() - start
            persons = [PersonObservation(instance, None) for instance in instances]
            track_of = {}
            if self.ids is not None:
                tracks = self.ids.update([PersonDetection(p.box, None) for p in instances], stamp)
                track_of = {t.detection: t.track_id for t in tracks if t.matched}
            if index < self.calibration_frames:
                for state in self.states.values():
                    # the tracker sees every frame
                    state.plan(persons, [None] * len(persons), stamp)
                sample = self._calibration_sample(rgb, instances, labels.get(index))
                if sample is not None:
                    samples.append(sample[1])
                    self._calibration_tracks = {rule: state.tracked.frame.track_ids[sample[0]]
                                                for rule, state in self.states.items()
                                                if state.tracked is not None}
                continue
            for rule in self.rules:
                score = self._step(rule, index, stamp, rgb, persons, labels.get(index), track_of)
                self.seconds[rule] += segmentation
                if index in labels:
                    self.scores[rule].append(score)
        if self.model is None:
            self._calibrate(samples)

    def _calibration_sample(self, rgb, instances, label):
        """(index of the detection best overlapping ``label``, its feature), None when none
        overlaps enough."""
        if label is None or not instances:
            return None
        overlaps = iou_matrix(np.asarray([p.box for p in instances], float),
                              np.asarray([label], float))[:, 0]
        best = int(np.argmax(overlaps))
        if overlaps[best] < CALIBRATION_MIN_IOU:
            return None
        return best, self.extractor.extract([masked_crop(rgb, instances[best].mask,
                                                         instances[best].box)])[0]

    def _calibrate(self, samples) -> None:
        if self.model is not None:
            return
        self.calibration_used = len(samples)
        if len(samples) < minimum_samples():
            raise ValueError(f"only {len(samples)} of the first {self.calibration_frames} frames "
                             f"have a labelled target the segmenter found "
                             f"(IoU >= {CALIBRATION_MIN_IOU}); need >= {minimum_samples()}")
        self.model = TargetModel.calibrate(np.stack(samples), k=self.threshold_k,
                                           extractor=self.extractor.name, **self.metric)
        # the track rule follows the calibration's person at once
        for rule, state in self.states.items():
            state.set_model(self.model, calibration_features=np.stack(samples),
                            target_track=self._calibration_tracks.get(rule))

    def _step(self, rule, index, stamp, rgb, persons, label, track_of) -> FrameScore:
        state = self.states[rule]
        start = time.perf_counter()
        wanted = sorted(state.plan(persons, [None] * len(persons), stamp))
        featured = list(persons)
        if wanted:
            features = self.extractor.extract([masked_crop(rgb, persons[i].instance.mask,
                                                           persons[i].instance.box)
                                               for i in wanted])
            for i, feature in zip(wanted, features):
                featured[i] = dataclasses.replace(persons[i], feature=feature)
        update = state.step(FrameResult(stamp, featured, None, None), None, stamp)
        self.seconds[rule] += time.perf_counter() - start
        identity = update.identity
        chosen = update.result.target_index
        if identity is not None and identity.state == TRACKING:
            # identity is scored: also its outlier frames (seen, not measured)
            chosen = identity.detection
        box = persons[chosen].instance.box if chosen is not None else None
        outcome, overlap = judge(label, box)
        if identity is not None:
            return FrameScore(index, label is not None, outcome,
                              identity.track_id if box else None, box, overlap,
                              identity.ratio, identity.state, identity.confidence, len(wanted))
        ident = update.result.identification
        ratio = None
        if ident is not None and ident.best is not None:
            ratio = float(ident.distances[ident.best]) / update.model.threshold
        return FrameScore(index, label is not None, outcome, track_of.get(chosen), box, overlap,
                          ratio, rule, 0.0, len(wanted))

    def summary(self, rule: str) -> Dict[str, object]:
        return summarise(self.scores[rule], self.fps, self.seconds[rule])


def write_csv(path: str, scores: Dict[str, List[FrameScore]]) -> None:
    """One row per scored frame: every rule's choice side by side."""
    rules = list(scores)
    fields = ("outcome", "state", "track_id", "box", "iou", "ratio", "confidence", "reid_calls")
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["frame", "present"] + [f"{rule}_{f}" for rule in rules for f in fields])
        for row in zip(*(scores[r] for r in rules)):
            cells = [row[0].frame, int(row[0].present)]
            for s in row:
                cells += [s.outcome, s.state, "" if s.track_id is None else s.track_id,
                          "" if s.box is None else " ".join(f"{v:.0f}" for v in s.box),
                          f"{s.iou:.3f}", "" if s.ratio is None else f"{s.ratio:.3f}",
                          f"{s.confidence:.2f}", s.reid_calls]
            writer.writerow(cells)


def write_timeline(path: str, scores: Dict[str, List[FrameScore]], fps: float) -> None:
    """Chosen track, d / lambda and correct / wrong per frame, one row of panels per rule."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    colours = {"correct": "tab:green", "wrong": "tab:red", "missed": "tab:orange",
               "none": "lightgrey"}
    rules = list(scores)
    fig, axes = plt.subplots(3, 1, figsize=(12, 7), sharex=True)
    for r, rule in enumerate(rules):
        s = scores[rule]
        t = np.array([x.frame / fps for x in s])
        chosen = [(ti, -1 if x.track_id is None else x.track_id, colours[x.outcome])
                  for ti, x in zip(t, s) if x.box]
        if chosen:
            axes[0].scatter([c[0] for c in chosen], [c[1] for c in chosen],
                            c=[c[2] for c in chosen], s=8, marker="o" if r == 0 else "x",
                            label=rule)
        ratio = np.array([np.nan if x.ratio is None else x.ratio for x in s])
        axes[1].plot(t, ratio, ".", ms=3, label=rule)
        axes[2].scatter(t, np.full(len(t), r), c=[colours[x.outcome] for x in s], marker="|", s=150)
    present = np.array([x.present for x in scores[rules[0]]])
    t0 = np.array([x.frame / fps for x in scores[rules[0]]])
    axes[2].scatter(t0, np.where(present, len(rules), np.nan), c="k", marker="|", s=150)
    axes[0].set_ylabel("chosen track")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].axhline(1.0, color="tab:red", lw=1)
    axes[1].set_ylabel("d / lambda")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[2].set_yticks(range(len(rules) + 1), rules + ["target in view"])
    axes[2].set_xlabel("s (green correct, red wrong, orange missed)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="evaluate_following",
                                     description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="example: evaluate_following walk.mp4 "
                                            "--labels walk.txt --json")
    parser.add_argument("video", metavar="VIDEO",
                        help="a video file OpenCV reads, or a folder of frames (sorted names)")
    parser.add_argument("--labels", required=True, metavar="FILE",
                        help="'frame x y w h' per line (0 0 0 0: out of view)")
    parser.add_argument("--calibration-frames", type=int, default=200, metavar="N",
                        help="the first N frames calibrate, the target alone in view (default 200)")
    parser.add_argument("--fps", type=float, help="frame rate (default: the video's, else 30)")
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--output-dir", metavar="DIR",
                        help="write frames.csv and timeline.png there")
    parser.add_argument("--rule", choices=("track", "paper", "both"), default="track",
                        help="track-level identity (default), the paper's per-frame rule, or both "
                             "(the paper's numbers under the extra key 'paper')")
    parser.add_argument("--segmenter", choices=sorted(BACKENDS), default=defaults.SEGMENTER)
    parser.add_argument("--segmenter-param", type=key_value, action="append", default=[],
                        metavar="KEY=VALUE")
    parser.add_argument("--instances", metavar="DIR",
                        help="instance-id PNGs per frame, for --segmenter "
                             "ground_truth on simulator-made recordings")
    parser.add_argument("--extractor", choices=sorted(EXTRACTORS), default=defaults.EXTRACTOR)
    parser.add_argument("--extractor-param", type=key_value, action="append", default=[],
                        metavar="KEY=VALUE")
    parser.add_argument("--threshold-k", type=float, default=2.0,
                        help="lambda = mu_d + k sigma_d (default 2)")
    parser.add_argument("--metric", choices=METRICS, default=defaults.METRIC,
                        help="target metric (perception's ~metric; followme.core.target.metric)")
    parser.add_argument("--metric-param", type=key_value, action="append", default=[],
                        metavar="KEY=VALUE",
                        help="a metric parameter (cosine: spread=0.7, margin=0.7)")
    parser.add_argument("--tracker-param", type=key_value, action="append", default=[],
                        metavar="KEY=VALUE",
                        help="a followme.core.tracking.tracker.TrackerParams field "
                             "(a bad one is an error)")
    parser.add_argument("--identity-param", type=key_value, action="append", default=[],
                        metavar="KEY=VALUE",
                        help="a followme.core.tracking.identity.IdentityParams field")
    parser.add_argument("--adapt", action="store_true",
                        help="online adaptation of the target model, as perception's ~adapt "
                             "(every rule run)")
    parser.add_argument("--adapt-param", type=key_value, action="append", default=[],
                        metavar="KEY=VALUE",
                        help="a followme.core.target.adaptation.AdaptiveIdentifier argument "
                             "(with --adapt)")
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    try:
        if args.calibration_frames < minimum_samples():
            raise ValueError(f"--calibration-frames must be >= {minimum_samples()}, "
                             f"got {args.calibration_frames}")
        if (args.instances is None) != (args.segmenter != "ground_truth"):
            raise ValueError("--instances goes with --segmenter ground_truth (and only with it)")
        fps = args.fps or video_fps(args.video) or 30.0
        if not fps > 0:
            raise ValueError(f"--fps must be > 0, got {fps!r}")
        labels = read_labels(args.labels)
        rules = ("track", "paper") if args.rule == "both" else (args.rule,)
        evaluation = Evaluation(make_segmenter(args.segmenter, **dict(args.segmenter_param)),
                                make_extractor(args.extractor, **dict(args.extractor_param)), fps,
                                args.calibration_frames, args.threshold_k, rules,
                                dict(args.tracker_param), dict(args.identity_param), args.adapt,
                                dict(args.adapt_param),
                                metric_params_checked(args.metric, dict(args.metric_param)))
        evaluation.run(read_frames(args.video, args.instances), labels)
    except (ValueError, OSError, TypeError) as exc:
        print(f"evaluate_following: {exc}", file=sys.stderr)
        return 2
    result = evaluation.summary(rules[0])
    if args.rule == "both":
        result["paper"] = evaluation.summary("paper")
    if args.output_dir:
        os.makedirs(args.output_dir, exist_ok=True)
        write_csv(os.path.join(args.output_dir, "frames.csv"), evaluation.scores)
        write_timeline(os.path.join(args.output_dir, "timeline.png"), evaluation.scores, fps)
    if args.json:
        print(json.dumps(result))
    else:
        print(f"calibrated on {evaluation.calibration_used} frames, "
              f"lambda {evaluation.model.threshold:.3f}, {fps:g} fps")
        for rule in rules:
            summary = evaluation.summary(rule)
            print(f"{rule:>5}: " + ", ".join(f"{k} {summary[k]}" for k in KEYS))
    return 0
