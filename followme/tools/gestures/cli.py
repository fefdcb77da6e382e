"""``scripts/evaluate_gestures``: Table-I metrics of a gesture model on labelled hands.

Inputs: keypoint CSVs (label id + 42 values a row) and/or ``--images DIR`` with one sub-folder
per class (``wait/``, ``follow/``, ``other/``) of photos run through MediaPipe (a photo whose
hand is missed counts as predicted ``other``). ``--cv K`` instead cross-validates the training
recipe on the CSVs, split by recording (:func:`followme.core.gestures.dataset.recording_groups`);
``--false-commands`` prints the command rate on shapes left out of training.
"""
import argparse
import glob
import json
import os

import numpy as np

from followme.core.gestures.dataset import CLASSES, classes_of, load_golden_csv, load_keypoint_csv, recording_groups
from followme.core.gestures.recognition import GestureClassifier
from followme.package_data import share_path
from followme.tools.gestures.evaluation import (
    cross_validate,
    false_command_study,
    format_false_commands,
    format_table,
    metrics,
    predict_with_confidence,
    save_confusion_png,
)

DATA = share_path("data", "gestures")
IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png", ".bmp")


def image_predictions(model, root, min_confidence):
    """(true classes, predicted classes, detected count) for ``root``/<class>/* photos."""
    import cv2

    from followme.core.gestures.landmarks import HandLandmarker

    landmarker = HandLandmarker(max_hands=1, static_image_mode=True)
    true, predicted, detected = [], [], 0
    try:
        for name in CLASSES:
            for path in sorted(glob.glob(os.path.join(root, name, "*"))):
                if not path.lower().endswith(IMAGE_EXTENSIONS):
                    continue
                bgr = cv2.imread(path)
                if bgr is None:
                    continue
                hands = landmarker.detect(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
                true.append(name)
                if hands:
                    detected += 1
                    predicted.append(predict_with_confidence(
                        model, [hands[0].landmarks], min_confidence)[0])
                else:
                    predicted.append("other")
    finally:
        landmarker.close()
    return true, predicted, detected


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv", nargs="*", help="labelled keypoint CSV file(s)")
    parser.add_argument("--images", help="folder with wait/ follow/ other/ photo sub-folders")
    parser.add_argument("--model", default=os.path.join(DATA, "gesture_svm.joblib"))
    parser.add_argument("--min-confidence", type=float, default=0.5)
    parser.add_argument("--cv", type=int, default=0, metavar="K",
                        help="K-fold cross-validation of the training recipe on the CSVs")
    parser.add_argument("--false-commands", action="store_true",
                        help="command rate on shapes left out of training (needs the CSVs)")
    parser.add_argument("--golden", default=os.path.join(DATA, "mediapipe_golden_landmarks.csv"))
    parser.add_argument("--confusion", default="gesture_confusion.png", help="PNG to write")
    parser.add_argument("--json", action="store_true", help="print the metrics as JSON")
    args = parser.parse_args(argv)
    if not args.csv and not args.images:
        parser.error("give keypoint CSV files and/or --images DIR")
    if (args.cv or args.false_commands) and not args.csv:
        parser.error("--cv and --false-commands need keypoint CSV files")

    loaded = [load_keypoint_csv(path) for path in args.csv]
    hands = np.concatenate([h for h, _ in loaded]) if loaded else np.zeros((0, 21, 2))
    labels = np.concatenate([lab for _, lab in loaded]) if loaded else np.zeros(0, dtype=int)
    true = list(classes_of(labels))
    if args.false_commands:
        names, golden, expected = load_golden_csv(args.golden)
        rows = false_command_study(hands, np.array(true), recording_groups(hands, labels),
                                   golden, expected, args.min_confidence)
        print(format_false_commands(rows, args.min_confidence))
        return 0
    if args.cv:
        predicted = list(cross_validate(hands, np.array(true), recording_groups(hands, labels),
                                        args.cv, args.min_confidence))
        detected, title = len(true), "%d-fold CV by recording" % args.cv
    else:
        model = GestureClassifier.load(args.model)
        predicted = list(predict_with_confidence(model, hands, args.min_confidence)) if true else []
        detected, title = len(true), os.path.basename(args.model)
        if args.images:
            image_true, image_predicted, image_detected = image_predictions(
                model, args.images, args.min_confidence)
            true, predicted = true + image_true, predicted + image_predicted
            detected += image_detected
    if not true:
        parser.error("no labelled hands found")
    report = metrics(true, predicted)
    report["hand_detection_rate"] = detected / float(len(true))
    save_confusion_png(true, predicted, args.confusion, title=title)
    if args.json:
        print(json.dumps({key: report[key] for key in
                          ("accuracy", "per_class", "hand_detection_rate", "n")}))
    else:
        print(format_table(report))
        print("hand detection rate {:.3f}; confusion matrix: {}".format(report["hand_detection_rate"], args.confusion))
    return 0

