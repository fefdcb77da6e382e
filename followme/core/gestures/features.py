"""Hand landmarks -> feature vectors invariant to position, size and handedness.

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

Input points must be in isotropic units (pixels, or normalised x, y multiplied by the image
width and height). :func:`feature_vector` flattens the result to the paper's 63-d (x, y, z)
vector or the 42-d (x, y) one.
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
LAYOUTS = {"xy": 2, "xyz": 3}   # feature layout name -> coordinates per landmark (42-d, 63-d)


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


def feature_vector(points, layout="xy"):
    """The normalised landmarks flattened: 42 values for ``"xy"``, 63 for ``"xyz"``."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {sorted(LAYOUTS)}, got {layout!r}")
    array = as_landmarks(points)
    if LAYOUTS[layout] > array.shape[1]:
        raise ValueError(f"layout {layout!r} needs z, but points have only (x, y)")
    return normalise_landmarks(array[:, :LAYOUTS[layout]]).ravel()


def feature_matrix(hands, layout="xy"):
    """Stack :func:`feature_vector` of every hand into an (n, 42) or (n, 63) array."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {sorted(LAYOUTS)}, got {layout!r}")
    width = N_LANDMARKS * LAYOUTS[layout]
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
            raise ValueError("dims must be [hands, 21, 2 or 3] matching %d values, got %s"
                             % (values.size, list(shape)))
    elif values.size in (2 * N_LANDMARKS, 3 * N_LANDMARKS):
        shape = (1, N_LANDMARKS, values.size // N_LANDMARKS)
    else:
        raise ValueError("values: %d values without a layout (need 42 or 63)" % values.size)
    hands = values.reshape(shape).copy()
    if normalised:
        hands[:, :, 0] *= width
        hands[:, :, 1] *= height
        if shape[2] == 3:
            hands[:, :, 2] *= width
    return hands
