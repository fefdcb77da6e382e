"""Synthetic hand shapes made from real landmark rows by folding and extending fingers.

The shipped data's ``other`` class holds only Pointer and OK, so a classifier trained on it
calls a thumbs-up ``follow``. :func:`synthesise` builds the missing shapes kinematically from
real canonical hands (see :mod:`followme.core.gestures.features`): every finger is a chain of
three bones described by bone lengths and joint angles relative to the previous bone (the
first relative to the palm bone wrist -> MCP). A finger is *extended* by copying the chain of
a real open hand, *folded* by copying that of a real fist, and *half-closed* by interpolating
the angles and lengths of the two, then re-attached to the palm of a real hand. A small
in-plane rotation and landmark jitter are added per sample.
"""
import numpy as np

from followme.core.gestures.features import FINGERS, WRIST, normalise_landmarks

_ORDER = ("thumb", "index", "middle", "ring", "pinky")
# Which fingers are extended (1) or folded (0), thumb first; None = every finger half-closed.
FAMILIES = {
    "thumbs_up": (1, 0, 0, 0, 0),
    "call": (1, 0, 0, 0, 1),
    "victory": (0, 1, 1, 0, 0),
    "three": (1, 1, 1, 0, 0),
    "rock": (0, 1, 0, 0, 1),
    "half_closed": None,
}
HALF_CLOSED_RANGE = (0.3, 0.7)


def _chain(points, joints):
    """(lengths, relative angles) of the three bones of a finger, from the palm bone on."""
    path = points[[WRIST] + list(joints)]
    bones = np.diff(path, axis=0)
    angles = np.arctan2(bones[:, 1], bones[:, 0])
    relative = (np.diff(angles) + np.pi) % (2 * np.pi) - np.pi
    return np.linalg.norm(bones[1:], axis=1), relative


def _attach(points, joints, lengths, relative):
    """Rebuild a finger's joints 2..4 on ``points``' palm bone from lengths and angles."""
    base = points[joints[0]] - points[WRIST]
    angle = np.arctan2(base[1], base[0])
    position = points[joints[0]].copy()
    for k, joint in enumerate(joints[1:]):
        angle += relative[k]
        position = position + lengths[k] * np.array([np.cos(angle), np.sin(angle)])
        points[joint] = position


def compose(palm, extended, folded, openness):
    """A new hand: ``palm``'s palm, each finger blended ``openness`` (0 fist .. 1 open).

    ``palm``, ``extended`` and ``folded`` are canonical (21, 2) hands; ``openness`` has one
    value per finger, thumb first.
    """
    if len(openness) != len(_ORDER):
        raise ValueError(f"openness must have 5 values (thumb first), got {len(openness)}")
    hand = np.array(palm, dtype=np.float64)[:, :2].copy()
    for name, t in zip(_ORDER, openness):
        joints = FINGERS[name]
        open_len, open_ang = _chain(np.asarray(extended)[:, :2], joints)
        fist_len, fist_ang = _chain(np.asarray(folded)[:, :2], joints)
        _attach(hand, joints, t * open_len + (1 - t) * fist_len, t * open_ang + (1 - t) * fist_ang)
    return hand


def synthesise(open_hands, fist_hands, family, count, rng, max_rotation_deg=25.0, jitter=0.02):
    """``count`` canonical (21, 2) hands of ``family`` (a key of :data:`FAMILIES`).

    ``open_hands`` / ``fist_hands``: real hands (n, 21, 2) of the open and closed classes, the
    donors of extended and folded fingers; ``rng``: a ``numpy.random.Generator``.
    """
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {sorted(FAMILIES)}, got {family!r}")
    if len(open_hands) == 0 or len(fist_hands) == 0:
        raise ValueError("open_hands and fist_hands must not be empty")
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count}")
    pattern = FAMILIES[family]
    hands = []
    for _ in range(count):
        extended = open_hands[rng.integers(len(open_hands))]
        folded = fist_hands[rng.integers(len(fist_hands))]
        if pattern is None:
            openness = rng.uniform(*HALF_CLOSED_RANGE, size=len(_ORDER))
            palm = extended if rng.random() < 0.5 else folded
        else:
            openness = np.asarray(pattern, dtype=np.float64)
            palm = folded
        hand = compose(palm, extended, folded, openness)
        theta = np.radians(rng.uniform(-max_rotation_deg, max_rotation_deg))
        rotation = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        hand = hand @ rotation.T + rng.normal(0.0, jitter, size=hand.shape)
        hands.append(normalise_landmarks(hand))
    return np.array(hands).reshape(count, 21, 2)
