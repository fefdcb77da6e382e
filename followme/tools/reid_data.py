"""Re-ID evaluation data: labelled person images (folders, Market-1501, MOTChallenge) and their features.

Person images labelled by identity (:func:`load_dataset`), in either layout

* ``folders``: ``ROOT/<identity>/<any sub-folders>/*.{jpg,jpeg,png}``; the camera of an image is
  its first sub-folder under the identity (``""`` when the image sits in the identity folder);
* ``market``: Market-1501 file names anywhere under ROOT, ``0001_c1s1_000151_01.jpg`` = identity
  0001, camera c1; identities ``-1`` and ``0000`` (junk / distractor images) are skipped;

optionally with masks: a parallel folder holding, for each image, a PNG at the same relative path
with the extension replaced by ``.png``, nonzero = person (pixels outside are set to 0, as the
paper's image x mask). :func:`load_mot` reads MOTChallenge sequences instead (ground-truth boxes
of pedestrians, class 1, active, visibility >= 0.5, cropped in memory; identity
``<sequence>/<id>``, camera = the sequence). Time order is the relative path (folders), the file
name (market) or the frame number (MOT).

:mod:`followme.tools.reid_eval` runs the evaluation protocol on them.
"""
import configparser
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
JUNK_IDENTITIES = ("-1", "0000")


@dataclass(frozen=True)
class Sample:
    """One labelled person image: identity, camera, time-order key, the image file, its mask file
    (or None) and, for MOT frames, the (x0, y0, x1, y1) box to crop (None: the whole image)."""

    identity: str
    camera: str
    key: str
    path: str
    mask_path: Optional[str] = None
    box: Optional[Tuple[float, float, float, float]] = None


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
        samples.append(Sample(parts[0], parts[1] if len(parts) > 2 else "", "/".join(parts[1:]), path,
                              _mask_for(masks, root, path)))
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
        samples.append(Sample(match.group(1), "c" + match.group(2), name, path, _mask_for(masks, root, path)))
    return samples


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
    loaders = {"folders": load_folders, "market": load_market}
    if layout not in loaders:
        raise ValueError(f"layout must be 'auto', 'folders' or 'market', got {layout!r}")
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
        keep = ((rows[:, 7] == 1) & (rows[:, 6] == 1) & (rows[:, 8] >= min_visibility)
                & (rows[:, 5] >= min_height))
        for frame, identity, x, y, w, h in rows[keep][:, :6]:
            key = f"{int(frame):06d}"
            path = os.path.join(image_dir, key + seq.get("imExt", ".jpg"))
            if os.path.isfile(path):
                samples.append(Sample(f"{name}/{int(identity):04d}", name, key, path,
                                      box=(x - 1.0, y - 1.0, x - 1.0 + w, y - 1.0 + h)))  # MOT is 1-based
    return sorted(samples, key=lambda s: (s.identity, s.key))


def _read_rgb(path: str) -> np.ndarray:
    bgr = cv2.imread(path, cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"cannot read image {path}")
    return np.ascontiguousarray(bgr[..., ::-1])


def read_crops(samples: Sequence[Sample]) -> Iterable[np.ndarray]:
    """The RGB uint8 person crop of each sample (masked, cut to its box), one image read at a time."""
    cached_path, cached = None, None
    for sample in samples:
        if sample.path != cached_path:
            cached_path, cached = sample.path, _read_rgb(sample.path)
        image = cached
        if sample.mask_path is not None:
            mask = cv2.imread(sample.mask_path, cv2.IMREAD_GRAYSCALE)
            if mask is None or mask.shape != image.shape[:2]:
                raise ValueError(f"mask {sample.mask_path} is unreadable or not the size of {sample.path}")
            image = image.copy()
            image[mask == 0] = 0
        if sample.box is not None:
            height, width = image.shape[:2]
            x0, y0 = max(int(np.floor(sample.box[0])), 0), max(int(np.floor(sample.box[1])), 0)
            x1, y1 = min(int(np.ceil(sample.box[2])), width), min(int(np.ceil(sample.box[3])), height)
            if x1 <= x0 or y1 <= y0:
                raise ValueError(f"box {sample.box} of {sample.identity} lies outside {sample.path}")
            image = image[y0:y1, x0:x1]
        yield np.ascontiguousarray(image)


def extract_features(samples: Sequence[Sample], extractor: FeatureExtractor, batch_size: int = 32) -> np.ndarray:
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
