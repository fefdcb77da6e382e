"""Person-detection precision / recall of a segmenter against MOTChallenge ground-truth boxes.

The segmenter is any :class:`~followme.core.perception.segmentation.base.Segmenter`, the data
e.g. the mot17-mini set of ``make data`` (``$FOLLOWME_DATA/mot17-mini``).

Matching is one-to-one, maximising total IoU (Hungarian, ``scipy.optimize.linear_sum_assignment``)
among pairs with IoU >= ``iou_threshold`` (0.5). Ground truth in ``gt/gt.txt`` has the columns
frame, id, x, y, w, h, active, class, visibility:

* counted: pedestrians (class 1) with active = 1 and visibility >= ``min_visibility`` (0.5 by
  default: HOG and most detectors cannot see a person who is more than half occluded);
* ignored: every other person-like entry (pedestrians below the cutoff or inactive, class 2 person
  on vehicle, 7 static person, 8 distractor, 12 reflection): a detection that matches one of
  them is neither a true nor a false positive, as in the MOTChallenge evaluation;
* everything else (vehicles, occluders) is not a person: a detection there is a false positive.

MOT15 ground truth (10 columns: frame, id, x, y, w, h, conf, world x, y, z: no class, no
visibility; e.g. ``$FOLLOWME_DATA/mot15-tud/TUD-Campus``) counts every row with conf = 1 as a
visible pedestrian.

MOT17 is CC BY-NC-SA 3.0 (non-commercial): it is read from the path given, never copied here.
Run ``scripts/evaluate_detection --data $FOLLOWME_DATA/mot17-mini --backend yolox``.
"""
import argparse
import configparser
import glob
import json
import logging
import os
import time
from dataclasses import asdict, dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from followme.core.checks import check_number
from followme.core.perception import defaults
from followme.tools.cli_args import key_value

log = logging.getLogger(__name__)

# MOT17 pedestrian, on vehicle, static, distractor, reflection
PERSON_CLASSES = frozenset({1, 2, 7, 8, 12})
PEDESTRIAN = 1


def _boxes(boxes, name: str) -> np.ndarray:
    array = np.asarray(boxes, dtype=np.float64)
    if array.size == 0:
        return np.zeros((0, 4))
    if array.ndim != 2 or array.shape[1] != 4 or not np.isfinite(array).all():
        raise ValueError(f"{name} must be an Nx4 array of finite (x0, y0, x1, y1) boxes, "
                         f"got shape {array.shape}")
    return array


def box_iou(a, b) -> np.ndarray:
    """IoU matrix (len(a) x len(b)) of (x0, y0, x1, y1) boxes, ends exclusive."""
    a, b = _boxes(a, "a"), _boxes(b, "b")
    width = np.clip(np.minimum(a[:, None, 2], b[None, :, 2])
                    - np.maximum(a[:, None, 0], b[None, :, 0]), 0, None)
    height = np.clip(np.minimum(a[:, None, 3], b[None, :, 3])
                     - np.maximum(a[:, None, 1], b[None, :, 1]), 0, None)
    inter = width * height
    area_a = (a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1])
    area_b = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    union = area_a[:, None] + area_b[None, :] - inter
    return np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)


def match(pred, gt, iou_threshold: float = 0.5) -> List[Tuple[int, int]]:
    """One-to-one (pred index, gt index) pairs with IoU >= iou_threshold, maximising total IoU."""
    if not check_number("iou_threshold", iou_threshold, high=1.0) > 0.0:
        raise ValueError(f"iou_threshold must be in (0, 1], got {iou_threshold!r}")
    iou = box_iou(pred, gt)
    if iou.size == 0:
        return []
    eligible = iou >= iou_threshold
    rows, cols = linear_sum_assignment(np.where(eligible, iou, 0.0), maximize=True)
    return [(int(r), int(c)) for r, c in zip(rows, cols) if eligible[r, c]]


@dataclass
class Counts:
    """True positives, false positives and false negatives, with precision / recall / F1."""

    tp: int = 0
    fp: int = 0
    fn: int = 0

    def __add__(self, other: "Counts") -> "Counts":
        return Counts(self.tp + other.tp, self.fp + other.fp, self.fn + other.fn)

    @property
    def precision(self) -> float:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else 0.0

    @property
    def recall(self) -> float:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else 0.0

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r else 0.0


def count_frame(pred, gt, ignored=(), iou_threshold: float = 0.5) -> Counts:
    """Counts for one frame: predictions matched to ``gt`` are TPs; the rest that match an
    ``ignored`` box are dropped; what remains is FP; unmatched ``gt`` are FN."""
    pred = _boxes(pred, "pred")
    gt, ignored = _boxes(gt, "gt"), _boxes(ignored, "ignored")
    pairs = match(pred, gt, iou_threshold)
    left = np.setdiff1d(np.arange(len(pred)), [p for p, _ in pairs])
    dropped = match(pred[left], ignored, iou_threshold) if len(left) else []
    return Counts(tp=len(pairs), fp=len(left) - len(dropped), fn=len(gt) - len(pairs))


@dataclass
class Frame:
    """One image of a sequence with its counted and ignored ground-truth boxes (x0, y0, x1, y1)."""

    image_path: str
    gt: np.ndarray
    ignored: np.ndarray


def load_sequence(seq_dir: str, min_visibility: float = 0.5) -> List[Frame]:
    """The frames of one MOTChallenge sequence that have an image, with their boxes."""
    min_visibility = check_number("min_visibility", min_visibility, 0.0, 1.0)
    info = configparser.ConfigParser()
    if not info.read(os.path.join(seq_dir, "seqinfo.ini")):
        raise ValueError(f"seq_dir: {seq_dir} has no seqinfo.ini")
    seq = info["Sequence"]
    rows = np.loadtxt(os.path.join(seq_dir, "gt", "gt.txt"), delimiter=",", ndmin=2)
    frames = []
    for path in sorted(glob.glob(os.path.join(seq_dir, seq.get("imDir", "img1"),
                                              "*" + seq.get("imExt", ".jpg")))):
        number = int(os.path.splitext(os.path.basename(path))[0])
        here = rows[rows[:, 0] == number]
        boxes = np.column_stack([here[:, 2] - 1, here[:, 3] - 1,       # MOT boxes are 1-based
                                 here[:, 2] - 1 + here[:, 4], here[:, 3] - 1 + here[:, 5]])
        classes, visibility = here[:, 7].copy(), here[:, 8].copy()
        if rows.shape[1] == 10:         # MOT15: conf, then world x, y, z; no class, no visibility
            classes[:], visibility[:] = PEDESTRIAN, 1.0
        counted = (classes == PEDESTRIAN) & (here[:, 6] == 1) & (visibility >= min_visibility)
        person = np.isin(classes.astype(int), sorted(PERSON_CLASSES))
        frames.append(Frame(path, boxes[counted], boxes[person & ~counted]))
    return frames


def find_sequences(data_dir: str) -> List[str]:
    """``data_dir`` itself if it is a sequence, else its sub-folders that are."""
    if os.path.isfile(os.path.join(data_dir, "seqinfo.ini")):
        return [data_dir]
    found = sorted(os.path.dirname(p)
                   for p in glob.glob(os.path.join(data_dir, "*", "seqinfo.ini")))
    if not found:
        raise ValueError(f"data: no MOTChallenge sequence (seqinfo.ini) in {data_dir}")
    return found


def evaluate_sequence(segmenter, frames: Sequence[Frame], iou_threshold: float = 0.5) -> Dict:
    """Run ``segmenter`` on every frame: counts, P/R/F1 and the median ms per frame."""
    total, times = Counts(), []
    for frame in frames:
        bgr = cv2.imread(frame.image_path, cv2.IMREAD_COLOR)
        if bgr is None:
            raise ValueError(f"cannot read image {frame.image_path}")
        rgb = np.ascontiguousarray(bgr[..., ::-1])
        start = time.perf_counter()
        persons = segmenter.segment(rgb)
        times.append((time.perf_counter() - start) * 1000.0)
        total = total + count_frame([p.box for p in persons], frame.gt, frame.ignored,
                                    iou_threshold)
    return dict(asdict(total), frames=len(frames), precision=total.precision, recall=total.recall,
                f1=total.f1, ms_per_frame=float(np.median(times)) if times else None)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """CLI: print P/R/F1 per sequence of ``--data`` for ``--backend``."""
    from followme.core.perception.segmentation import make_segmenter

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", required=True, help="a MOTChallenge sequence or a folder of them")
    parser.add_argument("--backend", default=defaults.SEGMENTER,
                        help=f"segmenter name (default {defaults.SEGMENTER}, perception's)")
    parser.add_argument("--param", action="append", type=key_value, default=[], metavar="KEY=VALUE",
                        help="segmenter parameter, repeatable (e.g. working_width=1920)")
    parser.add_argument("--iou", type=float, default=0.5, help="IoU for a match (default 0.5)")
    parser.add_argument("--min-visibility", type=float, default=0.5,
                        help="pedestrians less visible than this are ignored (default 0.5)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    try:
        sequences = find_sequences(args.data)
        segmenter = make_segmenter(args.backend, **dict(args.param))
    except (ValueError, FileNotFoundError, TypeError) as err:
        parser.exit(2, f"evaluate_detection: {err}\n")
    results = {}
    with segmenter:
        for seq_dir in sequences:
            frames = load_sequence(seq_dir, args.min_visibility)
            results[os.path.basename(seq_dir.rstrip(os.sep))] = evaluate_sequence(
                segmenter, frames, args.iou)
    report = dict(backend=args.backend, params=dict(args.param), iou=args.iou,
                  min_visibility=args.min_visibility, sequences=results)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"backend {args.backend} {dict(args.param)}  IoU {args.iou}  "
              f"min visibility {args.min_visibility}")
        print(f"{'sequence':<20}{'frames':>7}{'TP':>6}{'FP':>6}{'FN':>6}{'P':>7}{'R':>7}{'F1':>7}{'ms/frame':>10}")
        for name, r in results.items():
            print(f"{name:<20}{r['frames']:>7}{r['tp']:>6}{r['fp']:>6}{r['fn']:>6}{r['precision']:>7.3f}"
                  f"{r['recall']:>7.3f}{r['f1']:>7.3f}{r['ms_per_frame']:>10.0f}")
    return 0
