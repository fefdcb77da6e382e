"""Labelled hand photos -> MediaPipe landmarks: layouts, person ids, framing sweep, landmark CSV.

Folder layouts (:func:`labelled_photos`), under the root given:

* one folder per class: ``wait/``, ``follow/``, ``other/`` (photos anywhere below them);
* one folder per digit, ``0/`` ... ``9/`` (the Sign Language Digits data set, also with its
  ``Dataset/`` level): 5 -> ``wait``, every other digit -> ``other``
  (:data:`followme.core.gestures.vocabulary.SIGN_DIGIT_CLASSES`).

Photos: .jpg / .jpeg / .png / .bmp, any case. ``python -m followme.tools.gestures.photos``:
``sweep ROOT`` prints the hand-detection rate of each framing (pad / upscale), ``extract ROOT
--output CSV`` writes the landmark CSV (:mod:`followme.core.gestures.dataset`) with a person
id per photo (:func:`sign_digit_people` for the digits; else the folder below the class).
"""
import argparse
import csv
import datetime
import logging
import os
import re
import shlex
import sys
import time

import numpy as np

from followme.core.gestures.dataset import PHOTO_COLUMNS
from followme.core.gestures.landmarks import PHOTO_FRAMINGS, PhotoFraming
from followme.core.gestures.vocabulary import CLASSES, OTHER, SIGN_DIGIT_CLASSES

LOG = logging.getLogger(__name__)
IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png", ".bmp")
SESSION_GAP_S = 60.0        # a fragment this close in time to its neighbour is the same person
SESSION_MAX_PHOTOS = 11     # ten digits and one retake
SESSION_SPLIT_S = 300.0     # a pause this long starts a new person even if the digits go on rising


def _photos_below(folder):
    found = []
    for base, dirs, files in os.walk(folder):
        dirs.sort()
        found += [os.path.join(base, f) for f in sorted(files)
                  if f.lower().endswith(IMAGE_EXTENSIONS)]
    return found


def labelled_photos(root):
    """[(path, class, digit or None)] of the photos under ``root`` in one of the layouts above."""
    if not os.path.isdir(root):
        raise ValueError(f"images: {root} is not a folder")
    names = {n.lower(): n for n in os.listdir(root) if os.path.isdir(os.path.join(root, n))}
    if "dataset" in names and not set(names) & set(CLASSES):
        return labelled_photos(os.path.join(root, names["dataset"]))
    photos = []
    if set(names) & set(CLASSES):
        for name in CLASSES:
            if name in names:
                photos += [(p, name, None) for p in _photos_below(os.path.join(root, names[name]))]
    else:
        for digit in range(10):
            if str(digit) in names:
                photos += [(p, SIGN_DIGIT_CLASSES[digit], digit)
                           for p in _photos_below(os.path.join(root, str(digit)))]
    if not photos:
        raise ValueError(f"images: no photos under {root}; expected class folders "
                         f"{'/, '.join(CLASSES)}/ or digit folders 0/ ... 9/ "
                         "(Sign Language Digits)")
    return photos


def _exif_time(path):
    from PIL import Image  # pillow comes with matplotlib

    with Image.open(path) as image:
        stamp = image.getexif().get(306)   # DateTime
    return datetime.datetime.strptime(stamp, "%Y:%m:%d %H:%M:%S") if stamp else None


def _seconds(before, after):
    """Seconds from ``before`` to ``after`` (EXIF times), infinite when either is missing."""
    return float("inf") if before is None or after is None else (after - before).total_seconds()


def sign_digit_people(photos):
    """A person id per photo of the Sign Language Digits set (it ships none).

    Every student was photographed showing 0, 1, ..., 9 in turn, so in camera order
    (IMG_<n>.JPG) a new person starts where the digit does not increase (or after a pause of
    more than 5 min). Retakes and
    out-of-order shots split a person into fragments; a fragment is merged into its previous
    neighbour when both together hold at most 11 photos and the EXIF times are less than 60 s
    apart. Merging two people only makes a cross-validation group larger; it never puts one
    person into two groups. Returns ints (0 = earliest person) in the order of ``photos``.
    """
    keys = []
    for path, _, digit in photos:
        match = re.match(r"IMG_(\d+)\.", os.path.basename(path), re.IGNORECASE)
        if digit is None or match is None:
            raise ValueError(f"{path}: not a Sign Language Digits photo "
                             "(digit folder, IMG_<n>.JPG)")
        keys.append((int(match.group(1)), digit, _exif_time(path)))
    order = sorted(range(len(photos)), key=lambda i: keys[i][0])
    fragments = []
    for i in order:
        last = fragments[-1][-1] if fragments else None
        if (last is None or keys[i][1] <= keys[last][1]
                or _seconds(keys[last][2], keys[i][2]) > SESSION_SPLIT_S):
            fragments.append([])
        fragments[-1].append(i)
    people = [fragments[0]]
    for fragment in fragments[1:]:
        near = _seconds(keys[people[-1][-1]][2], keys[fragment[0]][2]) < SESSION_GAP_S
        if near and len(people[-1]) + len(fragment) <= SESSION_MAX_PHOTOS:
            people[-1] = people[-1] + fragment
        else:
            people.append(fragment)
    ids = np.zeros(len(photos), dtype=int)
    for person, rows in enumerate(people):
        ids[rows] = person
    return ids


def folder_people(root, photos):
    """Person id per photo for the class-folder layout: the first folder below the class folder
    (``other/alice/1.jpg`` -> "alice"), else the file's own name (every photo its own person)."""
    ids = []
    for path, _, _ in photos:
        parts = os.path.relpath(path, root).split(os.sep)
        ids.append(parts[1] if len(parts) > 2 else os.path.splitext(parts[-1])[0])
    return ids


def read_rgb(path):
    """The photo at ``path`` as RGB uint8, or None when OpenCV cannot read it."""
    import cv2

    bgr = cv2.imread(path, cv2.IMREAD_COLOR)
    return None if bgr is None else cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def classify_photo(landmarker, model, rgb):
    """(class, confidence, hand found) of the first hand MediaPipe finds in ``rgb`` (None: an
    unreadable photo); no hand -> ``other`` with confidence -inf."""
    hands = landmarker.detect_photo(rgb)[0] if rgb is not None else []
    if not hands:
        return OTHER, -np.inf, False
    names, confidence = model.predict([hands[0].landmarks])
    return str(names[0]), float(confidence[0]), True


def jitter(rgb, rng, max_turn_deg=10.0, max_zoom=0.1, max_shift=0.05, max_gain=0.15, noise=3.0):
    """One "video frame" of a still photo: a random small turn, zoom, shift (edge replicate),
    brightness gain and sensor noise, as a hand held still in front of a camera varies."""
    import cv2

    height, width = rgb.shape[:2]
    matrix = cv2.getRotationMatrix2D((width / 2.0, height / 2.0),
                                     rng.uniform(-max_turn_deg, max_turn_deg),
                                     1.0 + rng.uniform(-max_zoom, max_zoom))
    matrix[:, 2] += rng.uniform(-max_shift, max_shift, 2) * [width, height]
    moved = cv2.warpAffine(rgb, matrix, (width, height), borderMode=cv2.BORDER_REPLICATE)
    frame = moved * rng.uniform(1 - max_gain, 1 + max_gain) + rng.normal(0.0, noise, moved.shape)
    return np.clip(frame, 0, 255).astype(np.uint8)


def detect_all(photos, framings, model_complexity=1):
    """[(hands, framing index or None)] per photo, :meth:`HandLandmarker.detect_photo` each."""
    from followme.core.gestures.landmarks import HandLandmarker

    landmarker = HandLandmarker(max_hands=1, static_image_mode=True,
                                model_complexity=model_complexity)
    results = []
    try:
        for path, _, _ in photos:
            rgb = read_rgb(path)
            results.append(([], None) if rgb is None else landmarker.detect_photo(rgb, framings))
    finally:
        landmarker.close()
    return results


SWEEP = tuple(PhotoFraming(pad, side, border, value)
              for side in (0, 200, 300)
              for pad, border, value in ((0.0, "replicate", 0), (0.25, "replicate", 0),
                                         (0.5, "replicate", 0), (1.0, "replicate", 0),
                                         (0.5, "constant", 0), (0.5, "constant", 255)))


def sweep(photos, framings=SWEEP, model_complexity=1):
    """[(framing, found, seconds)]: hands found by each framing alone, and by PHOTO_FRAMINGS."""
    rows = []
    for framing in tuple(framings) + (None,):
        start = time.time()
        found = detect_all(photos, PHOTO_FRAMINGS if framing is None else (framing,),
                           model_complexity)
        label = ("cascade: " + " -> ".join(map(str, PHOTO_FRAMINGS)) if framing is None
                 else str(framing))
        rows.append((label, sum(1 for hands, _ in found if hands), time.time() - start))
        LOG.info("%-60s %4d / %d", label, rows[-1][1], len(photos))
    return rows


def write_landmark_csv(path, photos, people, results, root, command):
    """One row per photo (landmarks blank where no hand was found), header PHOTO_COLUMNS."""
    with open(path, "w", newline="") as handle:
        handle.write(f"# made by: {command}\n")
        writer = csv.writer(handle)
        writer.writerow(PHOTO_COLUMNS)
        for (photo, name, digit), person, (hands, framing) in zip(photos, people, results):
            row = [os.path.relpath(photo, root).replace(os.sep, "/"), name,
                   "" if digit is None else digit, person]
            if hands:
                row += ([framing, f"{hands[0].score:.4f}"]
                        + [f"{v:.3f}" for v in hands[0].landmarks.ravel()])
            else:
                row += ["", ""] + [""] * 63
            writer.writerow(row)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=("sweep", "extract"))
    parser.add_argument("root", help="photo folder (class or digit folders)")
    parser.add_argument("--output", help="extract: the landmark CSV to write")
    parser.add_argument("--model-complexity", type=int, choices=(0, 1), default=1)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    photos = labelled_photos(args.root)
    if args.action == "sweep":
        for label, found, seconds in sweep(photos, model_complexity=args.model_complexity):
            print(f"{label:<70} {found:5d} / {len(photos)}  {found / len(photos):.3f}  "
                  f"({seconds:.0f} s)")
        return 0
    if not args.output:
        parser.error("extract needs --output")
    digits = all(digit is not None for _, _, digit in photos)
    people = sign_digit_people(photos) if digits else folder_people(args.root, photos)
    results = detect_all(photos, PHOTO_FRAMINGS, args.model_complexity)
    command = " ".join(["python -m followme.tools.gestures.photos"]
                       + [shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv)])
    write_landmark_csv(args.output, photos, people, results, args.root, command)
    found = sum(1 for hands, _ in results if hands)
    LOG.info("%d photos, %d people, hand found in %d (%.3f); wrote %s", len(photos),
             len(set(people)), found, found / len(photos), args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
