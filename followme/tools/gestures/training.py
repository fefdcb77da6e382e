"""Training recipe of the gesture SVM and the ``scripts/train_gestures`` command line.

Real rows: keypoint CSVs (kinivi webcam video frames, grouped by recording) and photo landmark
CSVs (Sign Language Digits photos, grouped by person), plus optional synthetic ``other``
shapes folded from the training rows themselves (:mod:`followme.tools.gestures.synthesis`),
so cross-validation folds never see shapes made from their test rows. Deterministic for a
given seed: the same command gives the same model (data/gestures/README.md); another CPU may
round differently in the last bits, so the tests compare predictions, never bytes or hashes.
"""

import argparse
import logging
import shlex
import sys
from dataclasses import dataclass

import numpy as np

from followme.core.gestures.dataset import (
    classes_of,
    load_keypoint_csv,
    load_photo_csv,
    recording_groups,
)
from followme.core.gestures.features import LAYOUTS, normalise_landmarks
from followme.core.gestures.recognition import GestureClassifier
from followme.core.gestures.vocabulary import FOLLOW, OTHER, WAIT
from followme.tools.gestures.synthesis import FAMILIES, synthesise

LOG = logging.getLogger(__name__)
DEFAULT_PER_FAMILY = 250
# The shipped recipe, chosen by grouped cross-validation (data/gestures/README.md): finger-state
# features, C 1, and the synthetic families that still measurably help next to the real photos.
DEFAULT_C = 1.0
DEFAULT_LAYOUT = "fingers"
DEFAULT_FAMILIES = ("thumbs_up", "call", "rock", "half_closed")


@dataclass
class LabelledHands:
    """Real training rows: (n, 21, 3) hands (z = 0 where the source has none), class names, a
    group id (str), source and file (photos: relative to the photo root; else "") per row."""

    hands: np.ndarray
    classes: np.ndarray
    groups: np.ndarray
    sources: np.ndarray
    files: np.ndarray

    def __len__(self):
        return len(self.classes)

    def subset(self, rows):
        return LabelledHands(
            self.hands[rows],
            self.classes[rows],
            self.groups[rows],
            self.sources[rows],
            self.files[rows],
        )


def load_hands(keypoint_csvs=(), photo_csvs=()):
    """:class:`LabelledHands` of keypoint CSVs (source "keypoint", groups = recordings) and photo
    landmark CSVs (source "photo", groups = people; photos without a found hand are skipped)."""
    hands, classes, groups, sources, files = [], [], [], [], []
    for k, path in enumerate(keypoint_csvs):
        rows, labels = load_keypoint_csv(path)
        hands.append(np.concatenate([rows, np.zeros(rows.shape[:2] + (1,))], axis=2))
        classes.append(classes_of(labels))
        groups.append(np.array([f"k{k}:{g}" for g in recording_groups(rows, labels)]))
        sources.append(np.full(len(rows), "keypoint"))
        files.append(np.full(len(rows), ""))
    for k, path in enumerate(photo_csvs):
        photos = load_photo_csv(path).detected()
        hands.append(photos.hands)
        classes.append(photos.classes)
        groups.append(np.array([f"p{k}:{p}" for p in photos.people]))
        sources.append(np.full(len(photos.classes), "photo"))
        files.append(photos.files)
    if not hands:
        raise ValueError("no training files given")
    return LabelledHands(
        np.concatenate(hands).astype(np.float64),
        np.concatenate(classes),
        np.concatenate(groups),
        np.concatenate(sources),
        np.concatenate(files).astype(str),
    )


def training_set(hands, classes, families=DEFAULT_FAMILIES, per_family=DEFAULT_PER_FAMILY, seed=0):
    """(hands, classes, synthetic mask): the real rows plus ``per_family`` synthetic ``other``
    hands per family, folded from the real ``wait`` (extended) and ``follow`` (folded) rows."""
    hands = np.asarray(hands, dtype=np.float64)[:, :, :2]
    classes = np.asarray(classes)
    if len(hands) != len(classes):
        raise ValueError(f"classes must have one entry per hand ({len(classes)} != {len(hands)})")
    if not families:
        return hands, classes, np.zeros(len(classes), dtype=bool)
    rng = np.random.default_rng(seed)
    open_hands = np.array([normalise_landmarks(h) for h in hands[classes == WAIT]])
    fist_hands = np.array([normalise_landmarks(h) for h in hands[classes == FOLLOW]])
    extra = np.concatenate(
        [synthesise(open_hands, fist_hands, family, per_family, rng) for family in families]
    )
    return (
        np.concatenate([hands, extra]),
        np.concatenate([classes, np.full(len(extra), OTHER)]),
        np.concatenate([np.zeros(len(classes), dtype=bool), np.ones(len(extra), dtype=bool)]),
    )


def train(
    hands,
    classes,
    families=DEFAULT_FAMILIES,
    per_family=DEFAULT_PER_FAMILY,
    seed=0,
    C=DEFAULT_C,
    layout=DEFAULT_LAYOUT,
    weights=None,
):
    """A fitted :class:`GestureClassifier` from real hands + synthetic ``other`` families.

    ``weights``: optional per real row sample weights (synthetic rows weigh 1).
    """
    all_hands, all_classes, synthetic = training_set(hands, classes, families, per_family, seed)
    sample_weight = None
    if weights is not None:
        sample_weight = np.ones(len(all_classes))
        sample_weight[~synthetic] = weights
    return GestureClassifier(layout=layout, C=C).fit(all_hands, all_classes, sample_weight)


def row_weights(data, photo_weight=1.0):
    """Sample weights: ``photo_weight`` for photo rows, 1 for keypoint rows (None when all are
    1)."""
    if photo_weight == 1.0:
        return None
    return np.where(data.sources == "photo", float(photo_weight), 1.0)


def main(argv=None):
    """``scripts/train_gestures``: train on keypoint / photo landmark CSVs; save the model and its
    metadata."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv", nargs="*", help="keypoint CSV file(s) (label id + 42 values a row)")
    parser.add_argument(
        "--photos",
        action="append",
        default=[],
        help="photo landmark CSV (python -m followme.tools.gestures.photos extract); repeatable",
    )
    parser.add_argument(
        "--output",
        required=True,
        help="model file to write (.onnx; a .json with the same name is written beside it)",
    )
    parser.add_argument(
        "--layout", default=DEFAULT_LAYOUT, choices=sorted(LAYOUTS), help="feature layout"
    )
    parser.add_argument(
        "--families",
        default=",".join(DEFAULT_FAMILIES),
        help="synthetic 'other' families, comma-separated, or 'none' (default: %(default)s; "
        f"known: {', '.join(FAMILIES)})",
    )
    parser.add_argument("--per-family", type=int, default=DEFAULT_PER_FAMILY)
    parser.add_argument(
        "--photo-weight", type=float, default=1.0, help="sample weight of photo rows"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--C", type=float, default=DEFAULT_C, help="SVM regularisation")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    if not args.csv and not args.photos:
        parser.error("give keypoint CSV files and/or --photos CSV")
    families = () if args.families == "none" else tuple(f for f in args.families.split(",") if f)
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        parser.error("--families: unknown {} (known: {})".format(unknown, ", ".join(FAMILIES)))
    if args.photo_weight <= 0:
        parser.error("--photo-weight must be > 0")
    data = load_hands(args.csv, args.photos)
    model = train(
        data.hands,
        data.classes,
        families,
        args.per_family,
        args.seed,
        args.C,
        args.layout,
        row_weights(data, args.photo_weight),
    )
    command = " ".join(
        ["scripts/train_gestures"]
        + [shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv)]
    )
    counts = {
        source: {
            name: int(np.sum((data.classes == name) & (data.sources == source)))
            for name in sorted(set(data.classes))
        }
        for source in sorted(set(data.sources))
    }
    model.save(
        args.output,
        training_command=command,
        training_files=list(args.csv) + list(args.photos),
        real_rows=counts,
        synthetic_families=list(families),
        per_family=args.per_family,
        photo_weight=args.photo_weight,
        seed=args.seed,
        C=args.C,
    )
    LOG.info(
        "trained (%s) on %d real rows %s + %d synthetic 'other' (%s); wrote %s",
        args.layout,
        len(data),
        counts,
        args.per_family * len(families),
        ", ".join(families) or "none",
        args.output,
    )
    return 0
