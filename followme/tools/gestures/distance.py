"""Hand-found rate against distance, on close photos shrunk into 640x480 frames (synthetic).

No real whole-scene gesture photos are in the mirror, so ``python -m followme.tools.gestures.
distance ROOT --labels CSV`` makes them: each close photo (class folders, the SubhiH layout) is
scaled so that its labelled hand box is as large as a real hand at distance d would be in the
robot's camera (focal length ``--fy`` px; a hand with fingers out 0.19 m long, a fist 0.11 m),
and pasted on a grey 640x480 frame with the hand box's centre at (320, 200). Per distance it
prints the hand-found rate and the class metrics of:

* ``whole``: MediaPipe on the whole frame, unframed (gesture_node before 2026-12-22);
* ``crop``: :class:`followme.core.gestures.hand_finder.HandFinder` (no tracking) with the box
  a standing person's would have at that distance (0.5 m x 1.7 m, clipped to the frame, the
  hand's centre a quarter of the box height from its top and 0.3 of its width from its right
  side). The pasted close photo shows only a face, a shoulder and the hand, so the person
  detector is not asked for this box (it finds no person in such a patch far away).

Synthetic: say so wherever the numbers go. ``--output CSV`` also writes the landmarks the crop
path found as a photo landmark CSV (file ``<photo>@<d>m``, person = the session folder), e.g. to
train on shrunk hands.
"""
import argparse
import csv
import json
import os
import sys

import numpy as np

from followme.core.gestures.vocabulary import FOLLOW
from followme.tools.gestures.photos import labelled_photos, read_rgb

FRAME = (640, 480)
HAND_CENTRE = (320.0, 200.0)
FY = 537.0                   # the RGB-D frames' camera (shared/data/rgbd: fy 537.56)
HAND_M = {FOLLOW: 0.11}      # metres along the hand box's longer side; others 0.19
OPEN_HAND_M = 0.19
PERSON_M = 1.7
PERSON_WIDTH_M = 0.5
MIN_CONFIDENCE = 0.5         # gesture_node's ~min_confidence


def hand_boxes(labels_csv):
    """{file name: (x0, y0, x1, y1)} of a SubhiH train_labels.csv (one box a photo)."""
    with open(labels_csv, newline="") as handle:
        return {row["filename"]: tuple(int(row[k]) for k in ("xmin", "ymin", "xmax", "ymax"))
                for row in csv.DictReader(handle)}


def place(rgb, box, size_px, frame=FRAME, centre=HAND_CENTRE, value=114):
    """(frame image, pasted rectangle (x, y, w, h)): ``rgb`` scaled so the box's longer side is
    ``size_px``, with the box's centre at ``centre`` of a grey frame."""
    import cv2

    x0, y0, x1, y1 = box
    scale = size_px / float(max(x1 - x0, y1 - y0))
    small = cv2.resize(rgb, (max(1, int(round(rgb.shape[1] * scale))),
                             max(1, int(round(rgb.shape[0] * scale)))),
                       interpolation=cv2.INTER_AREA)
    out = np.full((frame[1], frame[0], 3), value, np.uint8)
    left = int(round(centre[0] - (x0 + x1) / 2.0 * scale))
    top = int(round(centre[1] - (y0 + y1) / 2.0 * scale))
    fx0, fy0 = max(0, left), max(0, top)
    fx1, fy1 = min(frame[0], left + small.shape[1]), min(frame[1], top + small.shape[0])
    out[fy0:fy1, fx0:fx1] = small[fy0 - top:fy1 - top, fx0 - left:fx1 - left]
    return out, (fx0, fy0, fx1 - fx0, fy1 - fy0)


def person_box(distance, fy=FY, frame=FRAME, centre=HAND_CENTRE):
    """(x, y, w, h) of a standing person's box with the hand at ``centre``, clipped."""
    width, height = fy * PERSON_WIDTH_M / distance, fy * PERSON_M / distance
    x0, y0 = centre[0] - 0.7 * width, centre[1] - 0.25 * height
    x1, y1 = min(frame[0], x0 + width), min(frame[1], y0 + height)
    x0, y0 = max(0.0, x0), max(0.0, y0)
    return x0, y0, x1 - x0, y1 - y0


def _label(model, hands):
    if not hands:
        return "other"
    names, confidence = model.predict(hands[:1])
    return str(names[0]) if confidence[0] >= MIN_CONFIDENCE else "other"


def sweep(photos, boxes, distances, model, every=1, fy=FY, finder_options=None, found=None):
    """{distance: {mode: {"found", "n", "true", "predicted"}}} over every ``every``-th photo;
    ``found``: a list that gets (photo, distance, hand landmarks) of each hand the crop found."""
    from followme.core.gestures.hand_finder import HandFinder
    from followme.core.gestures.landmarks import HandLandmarker
    from followme.core.gestures.recognition import hands_in_box

    landmarker = HandLandmarker(max_hands=1, static_image_mode=True, model_complexity=1)
    finder = HandFinder(landmarker, track=False, **(finder_options or {}))
    chosen = [p for p in photos[::every] if os.path.basename(p[0]) in boxes]
    results = {}
    try:
        for distance in distances:
            rows = {"whole": ([], []), "crop": ([], [])}
            box = person_box(distance, fy)
            for path, true, _ in chosen:
                size = fy * HAND_M.get(true, OPEN_HAND_M) / distance
                frame, _ = place(read_rgb(path), boxes[os.path.basename(path)], size)
                whole = [hand.landmarks for hand in landmarker.detect(frame)]
                crop = hands_in_box([hand.landmarks for hand in finder.find(frame, box)], box,
                                    finder.margin)
                if crop and found is not None:
                    found.append((path, distance, crop[0]))
                for mode, hands in (("whole", whole), ("crop", crop)):
                    rows[mode][0].append(bool(hands))
                    rows[mode][1].append(_label(model, hands))
            true = [c for _, c, _ in chosen]
            results[distance] = {mode: {"found": float(np.mean(found)), "n": len(found),
                                        "true": true, "predicted": predicted}
                                 for mode, (found, predicted) in rows.items()}
            print(f"{distance:.1f} m: " + format_row(distance, results[distance], fy), flush=True)
    finally:
        landmarker.close()
    return results


def _precision_recall(true, predicted, name):
    true, predicted = np.asarray(true), np.asarray(predicted)
    hit = np.sum((true == name) & (predicted == name))
    said = np.sum(predicted == name)
    return (hit / said if said else float("nan")), hit / max(1, np.sum(true == name))


def format_row(distance, row, fy=FY):
    cells = [f"{fy * PERSON_M / distance:.0f}"]
    for mode in ("whole", "crop"):
        m = row[mode]
        cells.append(f"{m['found']:.3f}")
        for name in ("follow", "wait"):
            p, r = _precision_recall(m["true"], m["predicted"], name)
            cells.append(f"{p:.3f} / {r:.3f}")
        cells.append(str(m["n"]))
    return " | ".join(cells)


HEADER = ("| distance | person box px (1.7 m) | whole: hand found | whole: follow "
          "P / R | whole: wait P / R | n | crop: hand found | crop: follow P / R | crop: wait "
          "P / R | n |")


def write_found(path, root, photos, found):
    """The crop path's hands as a photo landmark CSV (followme.core.gestures.dataset)."""
    from followme.core.gestures.dataset import PHOTO_COLUMNS
    from followme.tools.gestures.photos import folder_people

    classes = {p: c for p, c, _ in photos}
    people = dict(zip([p for p, _, _ in photos], folder_people(root, photos)))
    with open(path, "w", newline="") as handle:
        handle.write("# made by: python -m followme.tools.gestures.distance " +
                     " ".join(sys.argv[1:]) + "\n")
        writer = csv.writer(handle)
        writer.writerow(PHOTO_COLUMNS)
        for photo, distance, hand in found:
            name = os.path.relpath(photo, root).replace(os.sep, "/") + f"@{distance:g}m"
            writer.writerow([name, classes[photo], "", people[photo], "", ""]
                            + [f"{v:.3f}" for v in np.asarray(hand).ravel()])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", help="class folders wait/ follow/ other/ of close photos")
    parser.add_argument("--labels", required=True, help="train_labels.csv: the hand boxes")
    parser.add_argument("--distances", default="1,2,3,4")
    parser.add_argument("--every", type=int, default=1, help="every n-th photo only")
    parser.add_argument("--model", default=None, help="gesture model (default: the shipped one)")
    parser.add_argument("--fy", type=float, default=FY)
    parser.add_argument("--json", help="also write the numbers here")
    parser.add_argument("--output", help="write the crop path's landmarks to this photo CSV")
    parser.add_argument("--upper", type=float, default=None,
                        help="HandFinder's upper part of a tall person box (default: its own)")
    args = parser.parse_args(argv)
    from followme.core.gestures.recognition import GestureClassifier
    from followme.package_data import share_path

    model = GestureClassifier.load(args.model or share_path("data", "gestures",
                                                            "gesture_svm.onnx"))
    distances = [float(d) for d in args.distances.split(",")]
    print(HEADER)
    options = {} if args.upper is None else {"upper": args.upper}
    photos, found = labelled_photos(args.root), []
    results = sweep(photos, hand_boxes(args.labels), distances, model, args.every, args.fy,
                    options, found)
    if args.output:
        write_found(args.output, args.root, photos, found)
    print(HEADER)
    for distance, row in results.items():
        print(f"| {distance:.1f} m | " + format_row(distance, row, args.fy) + " |")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({str(d): {k: {"found": v["found"], "n": v["n"],
                                    "predicted": v["predicted"]} for k, v in row.items()}
                       for d, row in results.items()}, handle, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
