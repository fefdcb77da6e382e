"""Re-ID evaluation data: labelled person images (folders, Market-1501, MOTChallenge) and
their features.

Person images labelled by identity (:func:`load_dataset`), in either layout

* ``folders``: ``ROOT/<identity>/<any sub-folders>/*.{jpg,jpeg,png}``; the camera of an image is
  its first sub-folder under the identity (``""`` when the image sits in the identity folder);
* ``market``: Market-1501 file names anywhere under ROOT, ``0001_c1s1_000151_01.jpg`` = identity
  0001, camera c1; identities ``-1`` and ``0000`` (junk / distractor images) are skipped;
* ``cameras``: ``ROOT/<camera>/<identity>.{jpg,png}``;
* ``prid``: PRID 2011 single-shot, ``ROOT/cam_a|cam_b/person_NNNN.png``: persons 1-200 are the same
  people in both cameras, higher numbers are different people in each (``<camera>/NNNN``);
* ``viper``: VIPeR's ``IIIICCCC.png`` anywhere under ROOT (identity IIII,
  camera CCCC = 0001 / 0002);

optionally with masks: a parallel folder holding, for each image, a PNG at the same relative path
with the extension replaced by ``.png``, nonzero = person (pixels outside are set to 0, as the
paper's image x mask). :func:`load_mot` reads MOTChallenge sequences instead (ground-truth boxes
of pedestrians, class 1, active, visibility >= 0.5, cropped in memory; identity
``<sequence>/<id>``, camera = the sequence). Time order is the relative path (folders), the file
name (market) or the frame number (MOT).

:mod:`followme.tools.reid_eval` runs the evaluation protocol on them.
"""
import configparser
import dataclasses
import logging
import os
import re
from dataclasses import dataclass
from typing import Iterable, List, Optional, Sequence, Tuple

import cv2
import numpy as np

from followme.core.checks import check_int, check_number
from followme.core.perception.reid.base import FeatureExtractor

log = logging.getLogger(__name__)

IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png")
MARKET_NAME = re.compile(r"^(-?\d+)_c(\d+)")
VIPER_NAME = re.compile(r"^(\d{4})(\d{4})\.\w+$")
JUNK_IDENTITIES = ("-1", "0000")


@dataclass(frozen=True)
class Sample:
    """One labelled person image: identity, camera, time-order key, the image file, its mask file
    (or None), for MOT frames the (x0, y0, x1, y1) box to crop (None: the whole image) and
    ``view``: 0 the image itself, else a jittered copy (:func:`jitter`; single-shot data's
    calibration views)."""

    identity: str
    camera: str
    key: str
    path: str
    mask_path: Optional[str] = None
    box: Optional[Tuple[float, float, float, float]] = None
    view: int = 0


def _images_under(root: str) -> List[str]:
    found = []
    for directory, _dirs, files in os.walk(root):
        found += [os.path.join(directory, f) for f in files if f.lower().endswith(IMAGE_EXTENSIONS)]
    return sorted(found)


def _mask_for(masks: Optional[str], root: str, path: str) -> Optional[str]:
    if masks is None:
        return None
    mask = os.path.join(masks, os.path.splitext(os.path.relpath(path, root))[0] + ".png")
    if not os.path.isfile(mask):
        raise ValueError(f"masks: no mask {mask} for image {path}")
    return mask


def _check_root(root: str, name: str) -> None:
    if not os.path.isdir(root):
        raise ValueError(f"{name}: {root!r} is not a folder")


def load_folders(root: str, masks: Optional[str] = None) -> List[Sample]:
    """``ROOT/<identity>/<sub-folders>/*.jpg|png`` (module docstring)."""
    _check_root(root, "root")
    samples = []
    for path in _images_under(root):
        parts = os.path.relpath(path, root).split(os.sep)
        if len(parts) < 2:
            continue  # an image directly in ROOT has no identity
        samples.append(Sample(parts[0], parts[1] if len(parts) > 2 else "", "/".join(parts[1:]),
                              path, _mask_for(masks, root, path)))
    return samples


def load_market(root: str, masks: Optional[str] = None) -> List[Sample]:
    """Market-1501 names ``<id>_c<camera>...`` anywhere under ROOT; junk ids -1 / 0000 skipped."""
    _check_root(root, "root")
    samples = []
    for path in _images_under(root):
        name = os.path.basename(path)
        match = MARKET_NAME.match(name)
        if match is None or match.group(1) in JUNK_IDENTITIES or int(match.group(1)) < 0:
            continue
        samples.append(Sample(match.group(1), "c" + match.group(2), name, path,
                              _mask_for(masks, root, path)))
    return samples


def load_cameras(root: str, masks: Optional[str] = None) -> List[Sample]:
    """``ROOT/<camera>/<identity>.<ext>`` (PRID 2011 single-shot)."""
    _check_root(root, "root")
    samples = []
    for path in _images_under(root):
        parts = os.path.relpath(path, root).split(os.sep)
        if len(parts) == 2:
            identity = os.path.splitext(parts[1])[0]
            samples.append(Sample(identity, parts[0], parts[1], path, _mask_for(masks, root, path)))
    return samples


PRID_SHARED = 200      # PRID 2011: persons 1-200 are seen by both cameras, the rest by one


def load_prid(root: str, masks: Optional[str] = None) -> List[Sample]:
    """PRID 2011 single-shot (module docstring): identity ``NNNN`` (<= 200) or ``<camera>/NNNN``."""
    samples = []
    for sample in load_cameras(root, masks):
        match = re.match(r"^person_(\d+)$", sample.identity)
        if match is None:
            continue
        number = int(match.group(1))
        identity = f"{number:04d}" if number <= PRID_SHARED else f"{sample.camera}/{number:04d}"
        samples.append(dataclasses.replace(sample, identity=identity))
    return samples


def load_viper(root: str, masks: Optional[str] = None) -> List[Sample]:
    """VIPeR's ``IIIICCCC.png`` names (identity IIII, camera CCCC) anywhere under ROOT."""
    _check_root(root, "root")
    samples = []
    for path in _images_under(root):
        match = VIPER_NAME.match(os.path.basename(path))
        if match is not None:
            samples.append(Sample(match.group(1), match.group(2), os.path.basename(path), path,
                                  _mask_for(masks, root, path)))
    return samples


def with_views(samples: Sequence[Sample], camera: str, views: int) -> List[Sample]:
    """``samples`` plus ``views - 1`` jittered copies of each image of ``camera`` (calibration
    views of single-shot data, like a robot's near-duplicate calibration frames)."""
    views = check_int("views", views, low=1)
    extra = [dataclasses.replace(s, key=f"{s.key}#{v}", view=v)
             for s in samples if s.camera == camera for v in range(1, views)]
    return list(samples) + extra


def jitter(crop: np.ndarray, view: int) -> np.ndarray:
    """View ``view`` >= 1 of a crop: mirrored on odd views, and 4 % x ((view + 1) // 2) of its width
    and height cut from one corner (which one turns with the view)."""
    height, width = crop.shape[:2]
    cut = 0.04 * ((view + 1) // 2)
    dx, dy = int(round(cut * width)), int(round(cut * height))
    x0, y0 = (dx, dy) if view % 4 in (1, 2) else (0, 0)
    out = crop[y0:height - (dy - y0), x0:width - (dx - x0)]
    return np.ascontiguousarray(out[:, ::-1] if view % 2 else out)


def detect_layout(root: str) -> str:
    """'market' when every image file name under ROOT is a Market-1501 name, else 'folders'."""
    names = [os.path.basename(p) for p in _images_under(root)]
    if names and all(MARKET_NAME.match(n) for n in names):
        return "market"
    return "folders"


def load_dataset(root: str, layout: str = "auto", masks: Optional[str] = None) -> List[Sample]:
    """The labelled images under ``root`` in ``layout`` 'folders' | 'market' | 'auto'."""
    _check_root(root, "root")
    if masks is not None:
        _check_root(masks, "masks")
    if layout == "auto":
        layout = detect_layout(root)
    loaders = {"folders": load_folders, "market": load_market, "cameras": load_cameras,
               "prid": load_prid, "viper": load_viper}
    if layout not in loaders:
        raise ValueError(f"layout must be 'auto' or one of {', '.join(loaders)}, got {layout!r}")
    samples = loaders[layout](root, masks)
    log.info("%s: %d images of %d identities (%s layout)", root, len(samples),
             len({s.identity for s in samples}), layout)
    return samples


def load_mot(root: str, min_visibility: float = 0.5, min_height: float = 0.0) -> List[Sample]:
    """Ground-truth pedestrian boxes (class 1, active, visibility >= ``min_visibility``, height >=
    ``min_height`` px) of the MOTChallenge sequence ``root`` or of its sequence sub-folders."""
    from followme.tools.detection_eval import find_sequences

    min_visibility = check_number("min_visibility", min_visibility, 0.0, 1.0)
    min_height = check_number("min_height", min_height, low=0.0)
    samples = []
    for seq_dir in find_sequences(root):
        info = configparser.ConfigParser()
        info.read(os.path.join(seq_dir, "seqinfo.ini"))
        seq = info["Sequence"]
        name = seq.get("name", os.path.basename(seq_dir))
        image_dir = os.path.join(seq_dir, seq.get("imDir", "img1"))
        rows = np.loadtxt(os.path.join(seq_dir, "gt", "gt.txt"), delimiter=",", ndmin=2)
        if rows.shape[1] == 10:        # MOT15: conf, world x, y, z: every row a visible pedestrian
            rows = np.column_stack([rows[:, :7], np.ones(len(rows)), np.ones(len(rows))])
        keep = ((rows[:, 7] == 1) & (rows[:, 6] == 1) & (rows[:, 8] >= min_visibility)
                & (rows[:, 5] >= min_height))
        for frame, identity, x, y, w, h in rows[keep][:, :6]:
            key = f"{int(frame):06d}"
            path = os.path.join(image_dir, key + seq.get("imExt", ".jpg"))
            if os.path.isfile(path):
                # MOT is 1-based
                samples.append(Sample(f"{name}/{int(identity):04d}", name, key, path,
                                      box=(x - 1.0, y - 1.0, x - 1.0 + w, y - 1.0 + h)))
    return sorted(samples, key=lambda s: (s.identity, s.key))


def _read_rgb(path: str) -> np.ndarray:
    bgr = cv2.imread(path, cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"cannot read image {path}")
    return np.ascontiguousarray(bgr[..., ::-1])


def read_crops(samples: Sequence[Sample]) -> Iterable[np.ndarray]:
    """The RGB uint8 person crop of each sample (masked, cut to its box),
    one image read at a time."""
    cached_path, cached = None, None
    for sample in samples:
        if sample.path != cached_path:
            cached_path, cached = sample.path, _read_rgb(sample.path)
        image = cached
        if sample.mask_path is not None:
            mask = cv2.imread(sample.mask_path, cv2.IMREAD_GRAYSCALE)
            if mask is None or mask.shape != image.shape[:2]:
                raise ValueError(f"mask {sample.mask_path} is unreadable or not the size of "
                                 f"{sample.path}")
            image = image.copy()
            image[mask == 0] = 0
        if sample.box is not None:
            height, width = image.shape[:2]
            x0, y0 = max(int(np.floor(sample.box[0])), 0), max(int(np.floor(sample.box[1])), 0)
            x1, y1 = (min(int(np.ceil(sample.box[2])), width),
                      min(int(np.ceil(sample.box[3])), height))
            if x1 <= x0 or y1 <= y0:
                raise ValueError(f"box {sample.box} of {sample.identity} lies outside "
                                 f"{sample.path}")
            image = image[y0:y1, x0:x1]
        yield jitter(image, sample.view) if sample.view else np.ascontiguousarray(image)


def extract_features(samples: Sequence[Sample], extractor: FeatureExtractor,
                     batch_size: int = 32) -> np.ndarray:
    """``extractor``'s features of every sample's crop, [len(samples), D] float32."""
    batch_size = check_int("batch_size", batch_size, low=1)
    chunks, batch = [], []
    for crop in read_crops(samples):
        batch.append(crop)
        if len(batch) == batch_size:
            chunks.append(extractor.extract(batch))
            batch = []
    if batch:
        chunks.append(extractor.extract(batch))
    return np.concatenate(chunks) if chunks else np.zeros((0, extractor.dim), np.float32)
