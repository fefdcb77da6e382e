"""Labelled hand-landmark files: the keypoint CSV format, its classes, and the golden landmarks.

Keypoint CSV (the format of kinivi/hand-gesture-recognition-mediapipe, shipped in
data/gestures/keypoint.csv, and written by scripts/record_gestures): one row per hand, no
header; column 0 the label id, then the 21 landmarks as x0, y0, ..., x20, y20, made relative
to the wrist and divided by the row's largest absolute value. Label ids:
0 Open -> ``wait``, 1 Close -> ``follow``, 2 Pointer and 3 OK -> ``other``.

Golden CSV (data/gestures/mediapipe_golden_landmarks.csv): header ``source, handedness,
x0, y0, z0, ...``; MediaPipe's normalised image landmarks of its reference photos.
"""
import csv

import numpy as np

from followme.core.gestures.features import N_LANDMARKS, as_landmarks

CLASSES = ("wait", "follow", "other")
COMMANDS = ("wait", "follow")
LABEL_CLASSES = {0: "wait", 1: "follow", 2: "other", 3: "other"}
CLASS_LABELS = {"wait": 0, "follow": 1, "other": 2}   # the id record_gestures writes
GOLDEN_CLASSES = {"fist": "follow"}                   # every other golden shape is "other"


def load_keypoint_csv(path):
    """(hands (n, 21, 2), label ids (n,)) from a keypoint CSV."""
    data = np.loadtxt(path, delimiter=",", ndmin=2)
    if data.shape[1] != 1 + 2 * N_LANDMARKS:
        raise ValueError("path %s: expected 43 columns (label + 21 x, y), got %d"
                         % (path, data.shape[1]))
    labels = data[:, 0].astype(int)
    unknown = sorted(set(labels) - set(LABEL_CLASSES))
    if unknown:
        raise ValueError(f"path {path}: unknown label ids {unknown} (known: {sorted(LABEL_CLASSES)})")
    return data[:, 1:].reshape(-1, N_LANDMARKS, 2), labels


def classes_of(labels):
    """The class name of every label id."""
    return np.array([LABEL_CLASSES[int(label)] for label in labels])


def keypoint_row(points):
    """One hand in the keypoint CSV's value format: 42 values relative to the wrist, max |v| = 1."""
    xy = as_landmarks(points)[:, :2]
    relative = (xy - xy[0]).ravel()
    peak = np.max(np.abs(relative))
    if peak <= 0:
        raise ValueError("points: every landmark is on the wrist")
    return relative / peak


def append_keypoint_rows(path, label, hands):
    """Append hands (each 21 x 2/3, isotropic units) with label id ``label`` to a keypoint CSV."""
    if int(label) not in LABEL_CLASSES:
        raise ValueError(f"label must be one of {sorted(LABEL_CLASSES)}, got {label!r}")
    with open(path, "a", newline="") as handle:
        writer = csv.writer(handle)
        for hand in hands:
            writer.writerow([int(label)] + [repr(float(v)) for v in keypoint_row(hand)])


def recording_groups(hands, labels, jump=1.0):
    """A group id per row: a new group starts where the label changes or the hand jumps.

    The keypoint CSV has no recording id, but its rows are consecutive video frames: a
    recording is a run of rows with the same label whose successive rows differ by less than
    ``jump`` (Euclidean distance of the 42 values). Splitting cross-validation by these groups
    keeps near-identical neighbouring frames out of each other's test folds.
    """
    flat = np.asarray(hands, dtype=np.float64).reshape(len(labels), -1)
    if len(flat) == 0:
        return np.zeros(0, dtype=int)
    steps = np.linalg.norm(np.diff(flat, axis=0), axis=1)
    starts = (steps > jump) | (np.diff(np.asarray(labels)) != 0)
    return np.concatenate([[0], np.cumsum(starts)])


def load_golden_csv(path):
    """(names, hands (n, 21, 3) in normalised image units, expected class per row)."""
    names, hands = [], []
    with open(path, newline="") as handle:
        for row in csv.DictReader(handle):
            names.append(row["source"])
            hands.append([[float(row["%s%d" % (c, i)]) for c in "xyz"] for i in range(N_LANDMARKS)])
    expected = [GOLDEN_CLASSES.get(name.split("_rotated")[0], "other") for name in names]
    return names, np.array(hands).reshape(len(names), N_LANDMARKS, 3), expected
