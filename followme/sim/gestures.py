"""Scripted gestures as real MediaPipe landmark rows, placed on the person's hand in the image.

The landmarks come from a keypoint CSV (the kinivi / Kazuhito00 hand-gesture-recognition format
shipped in data/gestures/keypoint.csv: column 0 the label id, then 21 (x, y) relative to the wrist,
divided by the row's largest |value|; recorded on a mirrored webcam). :class:`KeypointBank` draws a
random recorded row of the gesture's label for every frame, so the gesture classifier sees real,
varying hands. :func:`place_landmarks` un-mirrors it (negates x: what an ordinary camera sees)
and scales it to the hand's size in pixels at its depth with the wrist on the projected wrist.
"""
import numpy as np

N_LANDMARKS = 21
HAND_LENGTH = 0.19          # m, wrist to middle fingertip: the extent a row's unit value spans
LABELS = {"wait": 0, "follow": 1, "other": 2}   # Open, Close, Pointer


class KeypointBank:
    """Recorded landmark rows of a keypoint CSV, grouped by gesture name."""

    def __init__(self, path, seed=0):
        try:
            data = np.loadtxt(path, delimiter=",", ndmin=2)
        except OSError as exc:
            raise ValueError(f"path: cannot read keypoint CSV {path} ({exc})") from exc
        if data.shape[1] != 1 + 2 * N_LANDMARKS:
            raise ValueError(f"path: {path} has {data.shape[1]} columns, "
                             f"expected 43 (label + 21 x, y)")
        labels = data[:, 0].astype(int)
        self.rows = {}
        for gesture, label in LABELS.items():
            rows = data[labels == label, 1:].reshape(-1, N_LANDMARKS, 2)
            if len(rows) == 0:
                raise ValueError(f"path: {path} has no rows of label {label} ({gesture})")
            self.rows[gesture] = rows
        self.rng = np.random.default_rng(seed)

    def draw(self, gesture):
        """One recorded (21, 2) row of ``gesture`` ('follow', 'wait' or 'other')."""
        if gesture not in self.rows:
            raise ValueError(f"gesture must be one of {sorted(self.rows)}, got {gesture!r}")
        rows = self.rows[gesture]
        return rows[self.rng.integers(len(rows))]


def place_landmarks(row, wrist_uv, depth, fx, mirror=True):
    """(21, 2) pixel landmarks of ``row`` with the wrist at ``wrist_uv``, a hand
    ``depth`` m away."""
    if not depth > 0:
        raise ValueError(f"depth must be > 0, got {depth!r}")
    scale = HAND_LENGTH * fx / depth
    xy = np.array(row, np.float64, copy=True)
    if mirror:
        xy[:, 0] = -xy[:, 0]
    return xy * scale + np.asarray(wrist_uv, np.float64)
