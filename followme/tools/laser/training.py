"""Training recipe of the leg classifier and the ``scripts/train_leg_detector`` command line.

Reads leg_tracker's bags (:mod:`followme.tools.laser.dataset`), optionally cross-validates by
group (one group per (bag, topic): leave one group out, so no test cluster's scan, person or room
view was seen in training) and prints detection precision / recall at the detector's threshold,
then trains on every group not held out and saves the model with its metadata. Negative-class
weights balance the classes (every room cluster counts 1 / its share). Deterministic: the same
command gives the same model (data/laser/README.md); another CPU may round differently in
the last bits, so the tests compare predictions, never bytes or hashes.
"""

import argparse
import logging
import os
import shlex
import sys
import time
from typing import Dict, List

import numpy as np
from sklearn.model_selection import LeaveOneGroupOut
from sklearn.utils.class_weight import compute_sample_weight

from followme.core.laser.classifier import KINDS, LegClassifier
from followme.core.laser.detector import DetectorParams
from followme.tools.laser.dataset import DEFAULT_LABEL_TOLERANCE, ClusterSet, load_sets

LOG = logging.getLogger(__name__)


def detection_scores(
    is_leg: np.ndarray, probability: np.ndarray, threshold: float
) -> Dict[str, float]:
    """Precision, recall and false-positive rate (of non-leg clusters) at ``threshold``."""
    said = probability >= threshold
    tp, fp, fn = (
        int((said & is_leg).sum()),
        int((said & ~is_leg).sum()),
        int((~said & is_leg).sum()),
    )
    negatives = int((~is_leg).sum())
    return {
        "precision": tp / (tp + fp) if tp + fp else float("nan"),
        "recall": tp / (tp + fn) if tp + fn else float("nan"),
        "false_positive_rate": fp / negatives if negatives else float("nan"),
        "legs": int(is_leg.sum()),
        "non_legs": negatives,
    }


def fit(data: ClusterSet, kind: str, seed: int, trees: int) -> LegClassifier:
    """A classifier of ``kind`` trained on ``data`` with balanced class weights."""
    weights = compute_sample_weight("balanced", data.is_leg)
    return LegClassifier(kind, seed=seed, trees=trees).fit(
        data.features, data.is_leg, sample_weight=weights
    )


def cross_validate(data: ClusterSet, kind: str, seed: int, trees: int) -> np.ndarray:
    """Out-of-fold leg probabilities, leaving one group out at a time (each class needs two
    groups)."""
    for label, name in ((True, "positive"), (False, "negative")):
        if len(set(data.group[data.is_leg == label])) < 2:
            raise ValueError(
                f"cross-validation by group needs at least two groups of {name} clusters"
            )
    probability = np.zeros(len(data))
    for train, test in LeaveOneGroupOut().split(data.features, data.is_leg, data.group):
        probability[test] = fit(data.subset(train), kind, seed, trees).leg_probability(
            data.features[test]
        )
    return probability


def parse_args(argv=None):
    parser = argparse.ArgumentParser(
        prog="train_leg_detector", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--pos",
        nargs=2,
        action="append",
        default=[],
        metavar=("BAG", "TOPIC"),
        help="a bag of scans with labelled leg positions (/leg_cluster_positions) and its scan "
        "topic",
    )
    parser.add_argument(
        "--neg",
        nargs=2,
        action="append",
        default=[],
        metavar=("BAG", "TOPIC"),
        help="a bag of scans with nobody in them and its scan topic",
    )
    parser.add_argument("--output", help="model file to write (.onnx; its .json goes beside it)")
    parser.add_argument("--kind", choices=KINDS, default="hist_gradient_boosting")
    parser.add_argument(
        "--trees",
        type=int,
        help="trees (boosting iterations at most for hist_gradient_boosting); "
        "default 300 for hist_gradient_boosting, 100 for the others",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--hold-out",
        action="append",
        default=[],
        metavar="NAME",
        help="leave the groups whose name (bag base name:topic) contains NAME out of training",
    )
    parser.add_argument(
        "--cv", action="store_true", help="cross-validate by group first and print the scores"
    )
    parser.add_argument(
        "--threshold",
        type=float,
        default=DetectorParams().leg_threshold,
        help="leg probability threshold the scores are reported at",
    )
    parser.add_argument("--label-tolerance", type=float, default=DEFAULT_LABEL_TOLERANCE)
    args = parser.parse_args(argv)
    if args.trees is None:
        args.trees = 300 if args.kind == "hist_gradient_boosting" else 100
    if not args.pos or not args.neg:
        parser.error("give at least one --pos and one --neg bag")
    if not args.output and not args.cv:
        parser.error("nothing to do: give --output and / or --cv")
    return args


def _command(argv: List[str]) -> str:
    root = os.getcwd()
    words = [os.path.relpath(w, root) if os.path.exists(w) else w for w in argv]
    return " ".join(shlex.quote(w) for w in ["scripts/train_leg_detector"] + words)


def main(argv=None) -> int:
    try:
        return _run(argv)
    except (OSError, ValueError) as exc:
        print(f"train_leg_detector: {exc}", file=sys.stderr)
        return 2


def _run(argv=None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stdout, force=True)
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    params = DetectorParams()
    started = time.monotonic()
    data = load_sets(
        [tuple(p) for p in args.pos], [tuple(n) for n in args.neg], params, args.label_tolerance
    )
    LOG.info(
        "%d clusters (%d legs: %d of %d labels matched) from %d groups in %.1f s",
        len(data),
        int(data.is_leg.sum()),
        data.labels_matched,
        data.labels,
        len(set(data.group)),
        time.monotonic() - started,
    )
    if args.cv:
        probability = cross_validate(data, args.kind, args.seed, args.trees)
        for group in sorted(set(data.group)):
            rows = data.group == group
            LOG.info(
                "  held out %-40s %5d clusters, %5.1f %% said leg",
                group,
                int(rows.sum()),
                100.0 * float((probability[rows] >= args.threshold).mean()),
            )
        for threshold in sorted({0.3, 0.5, 0.7, 0.9, args.threshold}):
            scores = detection_scores(data.is_leg, probability, threshold)
            LOG.info(
                "cv %s threshold %.2f: precision %.3f recall %.3f false-positive rate %.4f "
                "(%d legs, %d non-legs)",
                args.kind,
                threshold,
                scores["precision"],
                scores["recall"],
                scores["false_positive_rate"],
                scores["legs"],
                scores["non_legs"],
            )
    if args.output:
        keep = np.array([not any(h in g for h in args.hold_out) for g in data.group])
        train = data.subset(np.flatnonzero(keep))
        classifier = fit(train, args.kind, args.seed, args.trees)
        classifier.save(
            args.output,
            training_command=_command(argv),
            seed=args.seed,
            trees=args.trees,
            cluster_distance=params.cluster_distance,
            min_points=params.min_points,
            max_leg_width=params.max_leg_width,
            max_range=params.max_range,
            groups=sorted(set(train.group)),
            legs=int(train.is_leg.sum()),
            non_legs=int((~train.is_leg).sum()),
        )
        check = write_check_set(
            args.output,
            train.features,
            train.is_leg,
            classifier.leg_probability(train.features),
            params.leg_threshold,
        )
        LOG.info(
            "wrote %s (%d clusters of %d groups; export checked on all of them: probabilities "
            "within %.2g) and %s",
            args.output,
            len(train),
            len(set(train.group)),
            classifier.metadata["export_check"]["max_difference"],
            check,
        )
    return 0


def check_set_path(model_path: str) -> str:
    """The check set that goes with a model file: ``<model>.check.npz``."""
    return os.path.splitext(model_path)[0] + ".check.npz"


def write_check_set(
    model_path: str,
    features: np.ndarray,
    is_leg: np.ndarray,
    probability: np.ndarray,
    threshold: float,
    per_class: int = 600,
    seed: int = 0,
) -> str:
    """Training clusters with scikit-learn's leg probabilities, for checking the model file where
    the bags are not (test_laser.py): every cluster within 0.25 of ``threshold`` (where a float
    difference could change a leg) plus ``per_class`` seeded random legs and non-legs."""
    rng = np.random.default_rng(seed)
    rows = set(np.flatnonzero(np.abs(probability - threshold) <= 0.25).tolist())
    for label in (True, False):
        candidates = np.flatnonzero(is_leg == label)
        rows.update(rng.choice(candidates, min(per_class, len(candidates)), replace=False).tolist())
    rows = np.array(sorted(rows))
    path = check_set_path(model_path)
    np.savez_compressed(
        path, features=features[rows], is_leg=is_leg[rows], probability=probability[rows]
    )
    return path
