"""Training recipe of the gesture SVM and the ``scripts/train_gestures`` command line.

Real rows (keypoint CSV) plus synthetic ``other`` shapes folded from the training rows
themselves (:mod:`followme.tools.gestures.synthesis`), so cross-validation folds never see
shapes made from their test rows. Deterministic for a given seed; seconds on one core.
"""
import argparse
import logging
import shlex
import sys

import numpy as np

from followme.core.gestures.dataset import classes_of, load_keypoint_csv
from followme.core.gestures.features import normalise_landmarks
from followme.core.gestures.recognition import GestureClassifier
from followme.tools.gestures.synthesis import FAMILIES, synthesise

LOG = logging.getLogger(__name__)
DEFAULT_PER_FAMILY = 250
DEFAULT_C = 10.0


def training_set(hands, classes, families=tuple(FAMILIES), per_family=DEFAULT_PER_FAMILY, seed=0):
    """(hands, classes): the real rows plus ``per_family`` synthetic ``other`` hands per family."""
    hands = np.asarray(hands, dtype=np.float64)[:, :, :2]
    classes = np.asarray(classes)
    if len(hands) != len(classes):
        raise ValueError("classes must have one entry per hand (%d != %d)" % (len(classes), len(hands)))
    if not families:
        return hands, classes
    rng = np.random.default_rng(seed)
    open_hands = np.array([normalise_landmarks(h) for h in hands[classes == "wait"]])
    fist_hands = np.array([normalise_landmarks(h) for h in hands[classes == "follow"]])
    synthetic = [synthesise(open_hands, fist_hands, family, per_family, rng) for family in families]
    extra = np.concatenate(synthetic)
    return (np.concatenate([hands, extra]),
            np.concatenate([classes, np.full(len(extra), "other")]))


def train(hands, classes, families=tuple(FAMILIES), per_family=DEFAULT_PER_FAMILY, seed=0,
          C=DEFAULT_C, layout="xy"):
    """A fitted :class:`GestureClassifier` from real hands + synthetic ``other`` families."""
    all_hands, all_classes = training_set(hands, classes, families, per_family, seed)
    return GestureClassifier(layout=layout, C=C).fit(all_hands, all_classes)


def main(argv=None):
    """``scripts/train_gestures``: train on keypoint CSVs and save the model + metadata."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv", nargs="+", help="keypoint CSV file(s) (label id + 42 values a row)")
    parser.add_argument("--output", required=True, help="model file to write (.joblib; a .json "
                        "with the same name is written beside it)")
    parser.add_argument("--families", default=",".join(FAMILIES),
                        help="synthetic 'other' families, comma-separated, or 'none' (default: all)")
    parser.add_argument("--per-family", type=int, default=DEFAULT_PER_FAMILY)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--C", type=float, default=DEFAULT_C, help="SVM regularisation")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    families = () if args.families == "none" else tuple(f for f in args.families.split(",") if f)
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        parser.error("--families: unknown {} (known: {})".format(unknown, ", ".join(FAMILIES)))
    loaded = [load_keypoint_csv(path) for path in args.csv]
    hands = np.concatenate([h for h, _ in loaded])
    classes = classes_of(np.concatenate([labels for _, labels in loaded]))
    model = train(hands, classes, families, args.per_family, args.seed, args.C)
    command = " ".join(["scripts/train_gestures"] + [shlex.quote(a) for a in
                                                      (sys.argv[1:] if argv is None else argv)])
    counts = {name: int(np.sum(classes == name)) for name in sorted(set(classes))}
    model.save(args.output, training_command=command, training_files=list(args.csv),
               real_rows=counts, synthetic_families=list(families), per_family=args.per_family,
               seed=args.seed, C=args.C)
    LOG.info("trained on %d real rows %s + %d synthetic 'other' (%s); wrote %s",
             len(hands), counts, args.per_family * len(families), ", ".join(families) or "none",
             args.output)
    return 0
