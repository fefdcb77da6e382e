"""Labelled hand-landmark files: the keypoint CSV format, its classes, and the golden landmarks.

Keypoint CSV (the format of kinivi/hand-gesture-recognition-mediapipe, shipped in
data/gestures/keypoint.csv, and written by scripts/record_gestures): one row per hand, no
header; column 0 the label id, then the 21 landmarks as x0, y0, ..., x20, y20, made relative
to the wrist and divided by the row's largest absolute value. Label ids:
0 Open -> ``wait``, 1 Close -> ``follow``, 2 Pointer and 3 OK -> ``other``.

Golden CSV (data/gestures/mediapipe_golden_landmarks.csv): header ``source, handedness,
x0, y0, z0, ...``; MediaPipe's normalised image landmarks of its reference photos.

Photo landmark CSV (data/gestures/sign_digits_landmarks.csv, written by
``python -m followme.tools.gestures.photos extract``): ``#`` comment lines (the command that
made it), a header :data:`PHOTO_COLUMNS`, one row per photo: its path, class, digit (blank if
none), person id, the framing that found the hand and MediaPipe's score, then x0, y0, z0, ...
in the photo's pixels; the last 65 fields are blank where no hand was found.
"""
import csv
from dataclasses import dataclass

import numpy as np

from followme.core.gestures.features import N_LANDMARKS, as_landmarks
from followme.core.gestures.vocabulary import GOLDEN_CLASSES, LABEL_CLASSES, OTHER, check_class

PHOTO_COLUMNS = ("file", "class", "digit", "person", "framing", "score") + tuple(
    f"{c}{i}" for i in range(N_LANDMARKS) for c in "xyz")


def load_keypoint_csv(path):
    """(hands (n, 21, 2), label ids (n,)) from a keypoint CSV."""
    data = np.loadtxt(path, delimiter=",", ndmin=2)
    if data.shape[1] != 1 + 2 * N_LANDMARKS:
        raise ValueError(f"path {path}: expected 43 columns (label + 21 x, y), got {data.shape[1]}")
    labels = data[:, 0].astype(int)
    unknown = sorted(set(labels) - set(LABEL_CLASSES))
    if unknown:
        raise ValueError(f"path {path}: unknown label ids {unknown} "
                         f"(known: {sorted(LABEL_CLASSES)})")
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


@dataclass
class PhotoLandmarks:
    """The rows of a photo landmark CSV; ``found`` marks the photos whose hand was found."""

    files: np.ndarray
    classes: np.ndarray
    digits: np.ndarray      # -1 where the photo has no digit
    people: np.ndarray      # person id (str) per photo: the cross-validation group
    found: np.ndarray
    hands: np.ndarray       # (n, 21, 3) pixels; NaN where not found

    def detected(self):
        """The same rows less the photos whose hand was not found."""
        keep = self.found
        return PhotoLandmarks(self.files[keep], self.classes[keep], self.digits[keep],
                              self.people[keep], self.found[keep], self.hands[keep])


def load_photo_csv(path):
    """A :class:`PhotoLandmarks` from a photo landmark CSV."""
    files, classes, digits, people, found, hands = [], [], [], [], [], []
    with open(path, newline="") as handle:
        reader = csv.DictReader(line for line in handle if not line.startswith("#"))
        missing = sorted(set(PHOTO_COLUMNS) - set(reader.fieldnames or ()))
        if missing:
            raise ValueError(f"path {path}: not a photo landmark CSV (missing columns {missing})")
        for number, row in enumerate(reader, start=2):
            check_class(row["class"], f"{path} row {number}: class")
            files.append(row["file"])
            classes.append(row["class"])
            digits.append(int(row["digit"]) if row["digit"] else -1)
            people.append(row["person"])
            found.append(bool(row["x0"]))
            hands.append([float(row[c]) if row[c] else np.nan for c in PHOTO_COLUMNS[6:]])
    return PhotoLandmarks(np.array(files), np.array(classes), np.array(digits, dtype=int),
                          np.array(people), np.array(found, dtype=bool),
                          np.array(hands, dtype=np.float64).reshape(len(files), N_LANDMARKS, 3))


def load_golden_csv(path):
    """(names, hands (n, 21, 3) in normalised image units, expected class per row)."""
    names, hands = [], []
    with open(path, newline="") as handle:
        for row in csv.DictReader(handle):
            names.append(row["source"])
            hands.append([[float(row[f"{c}{i}"]) for c in "xyz"] for i in range(N_LANDMARKS)])
    expected = [GOLDEN_CLASSES.get(name.split("_rotated")[0], OTHER) for name in names]
    return names, np.array(hands).reshape(len(names), N_LANDMARKS, 3), expected
