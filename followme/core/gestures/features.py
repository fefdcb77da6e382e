"""Hand landmarks -> feature vectors invariant to position, size, handedness and in-plane rotation.

MediaPipe Hands gives 21 landmarks per hand (0 wrist, 1-4 thumb, 5-8 index, 9-12 middle,
13-16 ring, 17-20 pinky). :func:`normalise_landmarks` makes them comparable across frames,
cameras and hands:

1. translation: the wrist (landmark 0) becomes the origin;
2. scale: divided by the palm size, the mean wrist -> MCP distance (landmarks 5, 9, 13, 17),
   which does not change when the fingers bend (unlike the largest coordinate);
3. handedness: x is negated when the palm triangle wrist -> index MCP -> pinky MCP turns
   clockwise in the image, so left and right hands (and mirrored images, such as the shipped
   training data) look the same. In 2D a right palm and a left back of hand are the same
   picture, so one mirror makes every hand canonical without needing MediaPipe's handedness.

:func:`upright_landmarks` also turns the hand so that its palm axis (wrist -> mean of the four
finger MCPs) points up the image: a tilted hand or camera gives the same features.
:func:`finger_states` describes each finger by its joint angles instead of positions: the
bend at its three joints, how straight it is, how far its tip is from the wrist, and the
thumb tip's distance to the other fingertips (pinches, the O shape).

Feature layouts (:data:`LAYOUTS`, name -> length), chosen by grouped cross-validation
(data/gestures/README.md): ``xy`` the normalised (x, y) (the paper's 2D vector), ``xyz``
with MediaPipe's relative z, ``xy_rot`` upright (x, y), ``fingers`` finger states only and
``xy_rot_fingers`` both. Input points must be in isotropic units (pixels, or normalised x, y
multiplied by the image width and height).
"""
import numpy as np

N_LANDMARKS = 21
WRIST = 0
PALM_MCPS = (5, 9, 13, 17)
INDEX_MCP, PINKY_MCP = 5, 17
FINGERS = {
    "thumb": (1, 2, 3, 4),
    "index": (5, 6, 7, 8),
    "middle": (9, 10, 11, 12),
    "ring": (13, 14, 15, 16),
    "pinky": (17, 18, 19, 20),
}


def as_landmarks(points, name="points"):
    """``points`` as a float (21, 2) or (21, 3) array; a flat 42 / 63 vector is reshaped."""
    array = np.asarray(points, dtype=np.float64)
    if array.ndim == 1 and array.size in (2 * N_LANDMARKS, 3 * N_LANDMARKS):
        array = array.reshape(N_LANDMARKS, -1)
    if array.shape not in ((N_LANDMARKS, 2), (N_LANDMARKS, 3)):
        raise ValueError(f"{name} must be 21 x 2 or 21 x 3 landmarks, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return array


def chirality(points):
    """+1 when wrist -> index MCP -> pinky MCP turns counter-clockwise in (x, y), else -1."""
    a = points[INDEX_MCP, :2] - points[WRIST, :2]
    b = points[PINKY_MCP, :2] - points[WRIST, :2]
    return 1.0 if a[0] * b[1] - a[1] * b[0] >= 0 else -1.0


def palm_size(points):
    """Mean distance (x, y) from the wrist to the four finger MCP joints."""
    offsets = points[list(PALM_MCPS), :2] - points[WRIST, :2]
    return float(np.mean(np.linalg.norm(offsets, axis=1)))


def normalise_landmarks(points):
    """Wrist at the origin, palm size 1, canonical handedness; same shape as the input."""
    array = as_landmarks(points)
    size = palm_size(array)
    if size <= 1e-9:
        raise ValueError(f"points: degenerate hand (palm size {size:.3g})")
    normalised = (array - array[WRIST]) / size
    if chirality(normalised) < 0:
        normalised[:, 0] = -normalised[:, 0]
    return normalised


def upright_landmarks(points):
    """:func:`normalise_landmarks`, then rotated so the palm axis points up (-y); (21, 2)."""
    hand = normalise_landmarks(as_landmarks(points)[:, :2])
    axis = np.mean(hand[list(PALM_MCPS)], axis=0)
    if np.hypot(*axis) <= 1e-9:
        raise ValueError("points: degenerate hand (the finger MCPs average onto the wrist)")
    theta = -np.pi / 2 - np.arctan2(axis[1], axis[0])
    rotation = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    return hand @ rotation.T


def _bends(hand, joints):
    """Signed 2D turn (rad) at each of a finger's three joints (the first bone from the wrist)."""
    path = hand[[WRIST] + list(joints)]
    bones = np.diff(path, axis=0)
    angles = np.arctan2(bones[:, 1], bones[:, 0])
    return (np.diff(angles) + np.pi) % (2 * np.pi) - np.pi, bones[1:]


def finger_states(points):
    """44 rotation-invariant finger features of one hand (see the module docstring).

    Per finger, thumb first: cos and sin of the bends at its three joints (canonical
    handedness; cos, sin is continuous where a folded joint's angle wraps at 180 deg), its
    straightness (MCP -> tip distance / bone length sum, 1 = straight) and its tip's distance
    to the wrist (palm sizes); then the thumb tip's distance to the four other fingertips.
    """
    hand = normalise_landmarks(as_landmarks(points)[:, :2])
    values = []
    for joints in FINGERS.values():
        bends, bones = _bends(hand, joints)
        length = float(np.sum(np.linalg.norm(bones, axis=1)))
        reach = float(np.linalg.norm(hand[joints[3]] - hand[joints[0]]))
        values += list(np.cos(bends)) + list(np.sin(bends)) + [
            reach / length if length > 1e-9 else 0.0, float(np.linalg.norm(hand[joints[3]]))]
    thumb_tip = hand[FINGERS["thumb"][3]]
    values += [float(np.linalg.norm(hand[FINGERS[name][3]] - thumb_tip))
               for name in ("index", "middle", "ring", "pinky")]
    return np.array(values)


N_FINGER_FEATURES = 44
LAYOUTS = {"xy": 42, "xyz": 63, "xy_rot": 42, "fingers": N_FINGER_FEATURES,
           "xy_rot_fingers": 42 + N_FINGER_FEATURES}


def check_layout(layout):
    """``layout`` if it is a key of :data:`LAYOUTS`, else a ValueError that lists them."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {sorted(LAYOUTS)}, got {layout!r}")
    return layout


def feature_vector(points, layout="xy"):
    """The features of one hand in ``layout`` (a key of :data:`LAYOUTS`)."""
    array = as_landmarks(points)
    check_layout(layout)
    if layout == "xyz":
        if array.shape[1] < 3:
            raise ValueError(f"layout {layout!r} needs z, but points have only (x, y)")
        return normalise_landmarks(array).ravel()
    if layout == "xy":
        return normalise_landmarks(array[:, :2]).ravel()
    parts = []
    if layout.startswith("xy_rot"):
        parts.append(upright_landmarks(array).ravel())
    if layout.endswith("fingers"):
        parts.append(finger_states(array))
    return np.concatenate(parts)


def feature_matrix(hands, layout="xy"):
    """Stack :func:`feature_vector` of every hand into an (n, LAYOUTS[layout]) array."""
    width = LAYOUTS[check_layout(layout)]
    rows = [feature_vector(hand, layout) for hand in hands]
    return np.array(rows, dtype=np.float64).reshape(len(rows), width)


def parse_landmarks(values, dims, normalised=False, width=640, height=480):
    """Flat landmark values + their layout sizes (a Float32MultiArray's data and dim sizes:
    [hands, 21, 2 or 3], or none for one hand of 42 / 63 values) -> (n, 21, c) landmarks in pixels;
    ``normalised`` values are scaled by the image ``width`` / ``height``."""
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        return np.zeros((0, N_LANDMARKS, 2))
    if dims:
        shape = tuple(int(d) for d in dims)
        if len(shape) != 3 or shape[1] != N_LANDMARKS or shape[2] not in (2, 3) \
                or int(np.prod(shape)) != values.size:
            raise ValueError(f"dims must be [hands, 21, 2 or 3] matching {values.size} values, "
                             f"got {list(shape)}")
    elif values.size in (2 * N_LANDMARKS, 3 * N_LANDMARKS):
        shape = (1, N_LANDMARKS, values.size // N_LANDMARKS)
    else:
        raise ValueError(f"values: {values.size} values without a layout (need 42 or 63)")
    hands = values.reshape(shape).copy()
    if normalised:
        hands[:, :, 0] *= width
        hands[:, :, 1] *= height
        if shape[2] == 3:
            hands[:, :, 2] *= width
    return hands
