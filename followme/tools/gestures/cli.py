"""``scripts/evaluate_gestures``: Table-I metrics of a gesture model on labelled hands.

Inputs, any mix:

* keypoint CSVs (label id + 42 values a row, data/gestures/keypoint.csv's format);
* ``--photos CSV``: photo landmark CSVs (``python -m followme.tools.gestures.photos extract``);
* ``--images DIR``: photos run through MediaPipe here (:func:`followme.tools.gestures.photos.
  labelled_photos`: one folder per class, ``DIR/wait/``, ``DIR/follow/``, ``DIR/other/``, photos
  anywhere below them; or the Sign Language Digits' ``DIR/0/`` ... ``DIR/9/``). A photo whose hand
  is not found counts as predicted ``other`` and is listed. The photos go through gesture_node's
  path (:mod:`followme.tools.gestures.scenes`: the person detector's box, the hand found in the
  person crop; a photo with no person is searched whole); ``--whole-photo``: MediaPipe on the
  whole photo only, as before 2026-12-22.

Prints per-class precision / recall / F1, accuracy, the confusion counts and the hand-detection
rate; ``--output-dir`` also writes confusion.png, pr_curves.png (per-frame precision / recall
against min_confidence), not_found.txt and report.json. ``--cv K`` instead cross-validates the
training recipe (``--layout``, ``--families``, ...) on the CSVs, grouped by recording / person;
``--false-commands`` prints the command rate on shapes left out of training.
"""
import argparse
import json
import os

import numpy as np

from followme.core.gestures.dataset import load_golden_csv
from followme.core.gestures.features import LAYOUTS
from followme.core.gestures.recognition import GestureClassifier
from followme.package_data import share_path
from followme.tools.gestures.evaluation import (
    confusion_counts,
    cross_validate,
    false_command_study,
    format_confusion,
    format_false_commands,
    format_table,
    metrics,
    save_confusion_png,
)
from followme.tools.gestures.operating_point import floor_names, save_curves_png, threshold_curves
from followme.tools.gestures.synthesis import FAMILIES
from followme.tools.gestures.training import (
    DEFAULT_C,
    DEFAULT_FAMILIES,
    DEFAULT_LAYOUT,
    DEFAULT_PER_FAMILY,
    load_hands,
    row_weights,
)

DATA = share_path("data", "gestures")
DEFAULT_MIN_CONFIDENCE = 0.5    # gesture_node's ~min_confidence default
FLOORS = np.round(np.arange(-1.0, 3.01, 0.05), 2)


def image_predictions(model, root, whole_photo=False):
    """(paths, true classes, predicted names, confidences, hand found, person found, photos
    whose hand only the whole-photo fallback found) for the
    photos under ``root``: through the node's path (:class:`followme.tools.gestures.scenes.
    SceneJudge`: person box, person crop), or with ``whole_photo`` MediaPipe on the whole
    photo (framed) as before."""
    from followme.core.gestures.landmarks import HandLandmarker
    from followme.tools.gestures.photos import classify_photo, labelled_photos, read_rgb
    from followme.tools.gestures.scenes import SceneJudge

    photos = labelled_photos(root)
    landmarker = HandLandmarker(max_hands=1, static_image_mode=True, model_complexity=1)
    judge = None if whole_photo else SceneJudge(landmarker, model)
    names, confidence, found, people = [], [], [], []
    try:
        for path, _, _ in photos:
            rgb = read_rgb(path)
            if judge is None:
                result = classify_photo(landmarker, model, rgb) + (False,)
            else:
                result = judge.judge(rgb)
            for values, value in zip((names, confidence, found, people), result):
                values.append(value)
    finally:
        landmarker.close()
        if judge is not None:
            judge.close()
    return ([p for p, _, _ in photos], [c for _, c, _ in photos], np.array(names),
            np.array(confidence), np.array(found, dtype=bool), np.array(people, dtype=bool),
            0 if judge is None else judge.fallbacks)


def source_rows(data, photo_csvs):
    """[(label, row mask)]: "keypoint", then "photo", or "photo:<file name>" per photo CSV when
    there are several (:func:`load_hands` prefixes photo groups with "p<k>:")."""
    parts = []
    if np.any(data.sources == "keypoint"):
        parts.append(("keypoint", data.sources == "keypoint"))
    if len(photo_csvs) == 1:
        parts.append(("photo", data.sources == "photo"))
    for k, path in enumerate(photo_csvs if len(photo_csvs) > 1 else ()):
        rows = (data.sources == "photo") & np.char.startswith(data.groups.astype(str), f"p{k}:")
        parts.append((f"photo:{os.path.basename(path)}", rows))
    return parts


def _parser():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv", nargs="*", help="labelled keypoint CSV file(s)")
    parser.add_argument("--photos", action="append", default=[],
                        help="photo landmark CSV; repeatable")
    parser.add_argument("--images",
                        help="photo folder: wait/ follow/ other/ (or 0/ ... 9/) sub-folders")
    parser.add_argument("--whole-photo", action="store_true",
                        help="--images: MediaPipe on the whole photo, no person box / crop")
    parser.add_argument("--model", default=os.path.join(DATA, "gesture_svm.onnx"))
    parser.add_argument("--min-confidence", type=float, default=DEFAULT_MIN_CONFIDENCE)
    parser.add_argument("--output-dir",
                        help="write confusion.png, pr_curves.png, not_found.txt, report.json")
    parser.add_argument("--confusion", help="also write the confusion matrix PNG here")
    parser.add_argument("--json", action="store_true", help="print the metrics as JSON")
    cv = parser.add_argument_group("cross-validation of the training recipe (--cv)")
    cv.add_argument("--cv", type=int, default=0, metavar="K",
                    help="K-fold CV grouped by recording / person")
    cv.add_argument("--layout", default=DEFAULT_LAYOUT, choices=sorted(LAYOUTS))
    cv.add_argument("--families", default=",".join(DEFAULT_FAMILIES),
                    help="synthetic families or 'none'")
    cv.add_argument("--per-family", type=int, default=DEFAULT_PER_FAMILY)
    cv.add_argument("--photo-weight", type=float, default=1.0)
    cv.add_argument("--C", type=float, default=DEFAULT_C)
    parser.add_argument("--false-commands", action="store_true",
                        help="command rate on shapes left out of training (needs keypoint CSVs)")
    parser.add_argument("--golden", default=os.path.join(DATA, "mediapipe_golden_landmarks.csv"))
    return parser


def _print_report(report, counts, title):
    print(f"== {title}")
    print(format_table(report))
    print(format_confusion(counts))


def main(argv=None):
    parser = _parser()
    args = parser.parse_args(argv)
    if not (args.csv or args.photos or args.images):
        parser.error("give keypoint CSV files, --photos CSV and/or --images DIR")
    if (args.cv or args.false_commands) and not (args.csv or args.photos):
        parser.error("--cv and --false-commands need CSV files")
    families = () if args.families == "none" else tuple(f for f in args.families.split(",") if f)
    if set(families) - set(FAMILIES):
        parser.error(f"--families: unknown {sorted(set(families) - set(FAMILIES))}")
    data = load_hands(args.csv, args.photos) if (args.csv or args.photos) else None
    if args.false_commands:
        if not args.csv:
            parser.error("--false-commands needs keypoint CSV files")
        _, golden, expected = load_golden_csv(args.golden)
        kp = data.subset(data.sources == "keypoint")
        rows = false_command_study(kp.hands, kp.classes, kp.groups, golden, expected,
                                   args.min_confidence)
        print(format_false_commands(rows, args.min_confidence))
        return 0

    # (source label, true, names, confidence, found)
    parts = []
    if args.cv:
        names, confidence = cross_validate(
            data.hands, data.classes, data.groups, args.cv,
            weights=row_weights(data, args.photo_weight),
            families=families, per_family=args.per_family, C=args.C, layout=args.layout)
        title = f"{args.cv}-fold CV grouped by recording / person, layout {args.layout}, " \
                f"families {','.join(families) or 'none'}, C {args.C:g}, " \
                f"photo weight {args.photo_weight:g}"
        for source, rows in source_rows(data, args.photos):
            parts.append((source, data.classes[rows], names[rows], confidence[rows],
                          np.ones(rows.sum(), bool)))
        missed = []
    else:
        model = GestureClassifier.load(args.model)
        title = os.path.basename(args.model)
        if data is not None:
            for source, rows in source_rows(data, args.photos):
                names, confidence = model.predict(data.hands[rows])
                parts.append((source, data.classes[rows], names, confidence,
                              np.ones(rows.sum(), bool)))
        missed = []
        if args.images:
            paths, true, names, confidence, found, people, fallbacks = image_predictions(
                model, args.images, args.whole_photo)
            parts.append(("images", np.array(true), names, confidence, found))
            person_rate = float(np.mean(people))
            missed = [os.path.relpath(p, args.images) for p, f in zip(paths, found) if not f]

    report = {"title": title, "min_confidence": args.min_confidence, "sets": {}}
    if args.images:
        report["person_detection_rate"] = None if args.whole_photo else person_rate
        report["found_by_whole_photo_fallback"] = None if args.whole_photo else fallbacks
    all_true = np.concatenate([p[1] for p in parts])
    all_predicted = np.concatenate([floor_names(p[2], p[3], args.min_confidence) for p in parts])
    all_found = np.concatenate([p[4] for p in parts])
    for label, true, names, confidence, found in parts + ([("all", all_true, None, None, all_found)]
                                                             if len(parts) > 1 else []):
        predicted = (all_predicted if names is None
                     else floor_names(names, confidence, args.min_confidence))
        result = metrics(true, predicted)
        result["hand_detection_rate"] = float(np.mean(found))
        result["confusion"] = confusion_counts(true, predicted)
        report["sets"][label] = result
        if not args.json:
            _print_report(result, result["confusion"], f"{title}: {label}")
            print(f"hand found in {int(np.sum(found))} of {len(found)} ({np.mean(found):.3f})")
    if missed and not args.json:
        print(f"hand not found in {len(missed)} photos:")
        print("\n".join("  " + m for m in missed))
    report["not_found"] = missed
    overall = report["sets"]["all" if len(parts) > 1 else parts[0][0]]
    for key in ("accuracy", "per_class", "hand_detection_rate", "n", "confusion"):
        report[key] = overall[key]
    if args.confusion:
        save_confusion_png(all_true, all_predicted, args.confusion, title=title[:60])
    if args.output_dir:
        os.makedirs(args.output_dir, exist_ok=True)
        save_confusion_png(all_true, all_predicted, os.path.join(args.output_dir, "confusion.png"),
                           title=title[:60])
        curves = {label: threshold_curves(true, names, confidence, FLOORS)
                  for label, true, names, confidence, _ in parts}
        save_curves_png(curves, os.path.join(args.output_dir, "pr_curves.png"),
                        chosen=args.min_confidence)
        with open(os.path.join(args.output_dir, "not_found.txt"), "w") as handle:
            handle.write("".join(m + "\n" for m in missed))
        with open(os.path.join(args.output_dir, "report.json"), "w") as handle:
            json.dump(report, handle, indent=1, sort_keys=True)
        if not args.json:
            print("wrote confusion.png, pr_curves.png, not_found.txt, report.json to "
                  f"{args.output_dir}")
    if args.json:
        print(json.dumps({key: report[key] for key in
                          ("accuracy", "per_class", "hand_detection_rate", "n", "confusion",
                           "not_found", "person_detection_rate", "found_by_whole_photo_fallback")
                          if key in report}))
    return 0
