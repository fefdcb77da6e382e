"""Model selection of the gesture SVM: grouped CV table, held-out people, operating point.

``python -m followme.tools.gestures.selection [--stage cv|holdout|operating]`` with the shipped
data (data/gestures/keypoint.csv + sign_digits_landmarks.csv):

* the photo people and keypoint recordings with ``group index % 5 == 4`` are held out
  (:func:`holdout_split`) and never used to choose anything;
* ``cv``: 5-fold cross-validation grouped by person / recording on the rest, for every
  feature layout x synthetic families x C x photo weight of the grid; one table row each:
  out-of-fold metrics of the photos (other recall, wait precision, false follows) and of the
  keypoint rows (follow recall), the photo accuracy when the test hands are turned in the
  image plane (``roll``, +-45 deg) or about their vertical axis (``yaw``, +-35 deg, with
  MediaPipe's z: another camera angle), plus the golden MediaPipe landmarks (never trained on);
* ``holdout``: the chosen recipe trained on the rest, and the model shipped before, on the
  held-out people (before / after);
* ``operating``: per-frame precision / recall against min_confidence (out-of-fold) and the
  debouncer requirements (:mod:`followme.tools.gestures.operating_point`) for xi = 1..12;
* ``photos``: the real webcam photos (data/gestures/subhih_landmarks.csv, grouped by capture
  session) added: per recipe of :data:`PHOTO_RECIPES`, out-of-fold metrics of every real set
  (the same folds for every recipe; a recipe without the webcam photos is still tested on them)
  at min_confidence 0.5 and at the lowest floor with no false follow on any photo set.
"""
import argparse
import itertools
import os
import sys

import numpy as np
from sklearn.model_selection import GroupKFold

from followme.core.gestures.dataset import load_golden_csv
from followme.core.gestures.recognition import Debouncer, GestureClassifier
from followme.core.gestures.vocabulary import COMMANDS, FOLLOW, OTHER, WAIT
from followme.package_data import share_path
from followme.tools.gestures.evaluation import cross_validate, golden_hands, metrics
from followme.tools.gestures.operating_point import floor_names, held_shape_rates, threshold_curves
from followme.tools.gestures.synthesis import FAMILIES
from followme.tools.gestures.training import load_hands, row_weights, train

DATA = share_path("data", "gestures")
KEYPOINTS = os.path.join(DATA, "keypoint.csv")
PHOTOS = os.path.join(DATA, "sign_digits_landmarks.csv")
GOLDEN = os.path.join(DATA, "mediapipe_golden_landmarks.csv")
WEBCAM = os.path.join(DATA, "subhih_landmarks.csv")
#: name -> (train on the webcam photos, synthetic families, webcam photo weight)
PHOTO_RECIPES = {
    "shipped recipe, no webcam photos": (False, "thumbs_up+call+rock+half_closed", 1.0),
    "+ webcam photos": (True, "thumbs_up+call+rock+half_closed", 1.0),
    "+ webcam photos, no synthetic": (True, "none", 1.0),
    "+ webcam photos, thumbs_up only": (True, "thumbs_up", 1.0),
    "+ webcam photos x3": (True, "thumbs_up+call+rock+half_closed", 3.0),
}
#: the real sets by group prefix (load_hands: k<i>: keypoint CSV i, p<i>: photo CSV i)
REAL_SETS = (("keypoint", "k0:"), ("digits", "p0:"), ("webcam", "p1:"))
GRID = {"layout": ("xy", "xy_rot", "fingers", "xy_rot_fingers"), "families": ("all", "none"),
        "C": (3.0, 10.0, 30.0), "photo_weight": (1.0, 3.0)}


def holdout_split(data, every=5, keep=4):
    """Boolean mask of the held-out rows:
    groups whose index (order of appearance) % every == keep."""
    _, first = np.unique(data.groups, return_index=True)
    order = {g: i for i, g in enumerate(data.groups[np.sort(first)])}
    return np.array([order[g] % every == keep for g in data.groups])


def summarise(data, names, confidence, floor=0.0):
    """One table row's numbers from predictions of ``data``'s rows."""
    predicted = floor_names(names, confidence, floor)
    row = {}
    for source, tag in (("photo", "ph"), ("keypoint", "kp")):
        rows = data.sources == source
        if not rows.any():
            continue
        m = metrics(data.classes[rows], predicted[rows])
        row[f"{tag}_acc"] = m["accuracy"]
        for name in (WAIT, FOLLOW, OTHER):
            row[f"{tag}_{name}_p"] = m["per_class"][name]["precision"]
            row[f"{tag}_{name}_r"] = m["per_class"][name]["recall"]
        row[f"{tag}_false_follow"] = int(np.sum((predicted[rows] == FOLLOW)
                                                & (data.classes[rows] != FOLLOW)))
    return row


def golden_correct(model, floor=0.0):
    """(right, total) over the golden landmarks at every aspect ratio tried."""
    _, golden, expected = load_golden_csv(GOLDEN)
    hands = golden_hands(golden)
    names, confidence = model.predict(hands)
    expected = np.tile(np.asarray(expected), len(hands) // len(expected))
    return int(np.sum(floor_names(names, confidence, floor) == expected)), len(hands)


def parse_families(spec):
    """"all", "none", "all-a-b" (all but a and b) or "a+b" -> a tuple of family names."""
    if spec == "none":
        return ()
    if spec.startswith("all"):
        dropped = set(filter(None, spec[3:].split("-")))
        return tuple(f for f in FAMILIES if f not in dropped)
    return tuple(spec.split("+"))


def _options(layout, families, C, photo_weight):
    return {"layout": layout, "families": parse_families(families), "C": C}, photo_weight


def perturb(hands, kind, seed=0):
    """Test hands turned by a random angle per hand: ``roll`` in the image plane (+-45 deg) about
    the wrist, ``yaw`` about the image's vertical axis through the wrist (+-35 deg, uses z)."""
    rng = np.random.default_rng(seed)
    out = np.array(hands, dtype=np.float64, copy=True)
    limit = np.radians(45.0 if kind == "roll" else 35.0)
    for hand, angle in zip(out, rng.uniform(-limit, limit, len(out))):
        c, s = np.cos(angle), np.sin(angle)
        relative = hand - hand[0]
        if kind == "roll":
            x, y = relative[:, 0].copy(), relative[:, 1].copy()
            relative[:, 0], relative[:, 1] = c * x - s * y, s * x + c * y
        else:
            x, z = relative[:, 0].copy(), relative[:, 2].copy()
            relative[:, 0], relative[:, 2] = c * x + s * z, -s * x + c * z
        hand[:] = hand[0] + relative
    return out


def grouped_cv(dev, folds, weights, options):
    """Out-of-fold (names, confidences) of every row and {kind: photo accuracy} with the test
    photo hands perturbed (roll, yaw); one model per fold (the same folds as cross_validate)."""
    photos = dev.sources == "photo"
    names = np.empty(len(dev), dtype=object)
    confidence = np.zeros(len(dev))
    right = {"roll": 0, "yaw": 0}
    for train_rows, test_rows in GroupKFold(n_splits=folds).split(
            dev.hands, dev.classes, dev.groups):
        model = train(dev.hands[train_rows], dev.classes[train_rows],
                      weights=None if weights is None else weights[train_rows], **options)
        names[test_rows], confidence[test_rows] = model.predict(dev.hands[test_rows])
        test_rows = test_rows[photos[test_rows]]
        for kind in right:
            turned, _ = model.predict(perturb(dev.hands[test_rows], kind, seed=len(test_rows)))
            right[kind] += int(np.sum(turned == dev.classes[test_rows]))
    return names.astype(str), confidence, {kind: n / float(max(1, photos.sum()))
                                           for kind, n in right.items()}


def cv_table(dev, folds=5, grid=GRID):
    """Rows of the CV grid (dicts), in grid order."""
    rows = []
    for layout, families, C, weight in itertools.product(*grid.values()):
        options, photo_weight = _options(layout, families, C, weight)
        weights = row_weights(dev, photo_weight)
        names, confidence, turned = grouped_cv(dev, folds, weights, options)
        row = {"layout": layout, "families": families, "C": C, "photo_weight": weight}
        row.update(summarise(dev, names, confidence))
        row["ph_roll_acc"], row["ph_yaw_acc"] = turned["roll"], turned["yaw"]
        model = train(dev.hands, dev.classes, weights=row_weights(dev, photo_weight), **options)
        row["golden"] = "{}/{}".format(*golden_correct(model))
        rows.append(row)
        print(format_row(row), flush=True)
    return rows


COLUMNS = ("ph_acc", "ph_roll_acc", "ph_yaw_acc", "ph_other_r", "ph_wait_p", "ph_wait_r",
           "ph_false_follow", "kp_acc", "kp_follow_r", "kp_follow_p", "kp_wait_r")


def format_row(row):
    head = "{:<15} {:<16} {:>5g} {:>4g}".format(row["layout"], row["families"], row["C"],
                                                row["photo_weight"])
    return head + " " + " ".join(f"{row[c]:>7.3f}" if isinstance(row[c], float) else f"{row[c]:>7}"
                                 for c in COLUMNS) + "  " + row["golden"]


def header():
    return "{:<15} {:<16} {:>5} {:>4} ".format("layout", "synth", "C", "w") + " ".join(
        f"{c:>7}" for c in COLUMNS) + "  golden"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stage", choices=("cv", "holdout", "operating", "photos"),
                        default="cv")
    parser.add_argument("--layout", default="xy_rot_fingers")
    parser.add_argument("--families", default="all",
                        help="all, none, all-a-b or a+b (synthesis families)")
    parser.add_argument("--C", type=float, default=10.0)
    parser.add_argument("--photo-weight", type=float, default=1.0)
    parser.add_argument("--grid", help="restrict the grid, e.g. 'layout=xy,fingers;C=10'")
    parser.add_argument("--jitter", metavar="ROOT",
                        help="operating: the photo folder (Sign Language Digits) "
                             "to jitter the first fold's photos from")
    parser.add_argument("--before", default=os.path.join(DATA, "gesture_svm.onnx"),
                        help="holdout: the model to compare with")
    args = parser.parse_args(argv)
    data = load_hands([KEYPOINTS], [PHOTOS, WEBCAM] if args.stage == "photos" else [PHOTOS])
    held = holdout_split(data)
    dev, test = data.subset(~held), data.subset(held)
    print(f"dev: {len(dev)} rows ({len(set(dev.groups))} groups); held out: {len(test)} rows "
          f"({len(set(test.groups[test.sources == 'photo']))} people, "
          f"{len(set(test.groups[test.sources == 'keypoint']))} recordings)")
    if args.stage == "cv":
        grid = dict(GRID)
        for part in filter(None, (args.grid or "").split(";")):
            key, values = part.split("=")
            grid[key] = tuple(type(GRID[key][0])(v) for v in values.split(","))
        for spec in grid["families"]:
            unknown = set(parse_families(spec)) - set(FAMILIES)
            if unknown:
                parser.error(f"--grid families: unknown {sorted(unknown)} "
                             f"(known: {', '.join(FAMILIES)})")
        print(header())
        cv_table(dev, grid=grid)
        return 0
    if args.stage == "photos":
        photo_study(dev, test, args.C)
        return 0
    options, weight = _options(args.layout, args.families, args.C, args.photo_weight)
    if args.stage == "holdout":
        after = train(dev.hands, dev.classes, weights=row_weights(dev, weight), **options)
        for label, model in (("before", GestureClassifier.load(args.before)), ("after", after)):
            names, confidence = model.predict(test.hands)
            for floor in (0.0, 0.5, 1.0):
                row = summarise(test, names, confidence, floor)
                print(f"{label} floor {floor:.1f}: "
                      + " ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
                                 for k, v in row.items())
                      + " golden {}/{}".format(*golden_correct(model, floor)))
        return 0
    operating_point(dev, options, weight, args.jitter)
    return 0


def set_rows(data):
    """{set name: row mask} of :data:`REAL_SETS` present in ``data``."""
    groups = data.groups.astype(str)
    found = {name: np.char.startswith(groups, prefix) for name, prefix in REAL_SETS}
    return {name: rows for name, rows in found.items() if rows.any()}


def set_summary(data, names, confidence, floor):
    """{set: (accuracy, follow P, follow R, wait P, wait R, false follows)} at ``floor``."""
    predicted = floor_names(names, confidence, floor)
    out = {}
    for name, rows in set_rows(data).items():
        m = metrics(data.classes[rows], predicted[rows])["per_class"]
        out[name] = (float(np.mean(data.classes[rows] == predicted[rows])),
                     m[FOLLOW]["precision"], m[FOLLOW]["recall"],
                     m[WAIT]["precision"], m[WAIT]["recall"],
                     int(np.sum((predicted[rows] == FOLLOW) & (data.classes[rows] != FOLLOW))))
    return out


SAFE_FLOORS = np.round(np.arange(0.0, 3.01, 0.05), 2)


def safe_floor(data, names, confidence, floors=SAFE_FLOORS):
    """The lowest floor with no false follow on any photo set (None: none of ``floors``)."""
    photo = data.sources == "photo"
    for floor in floors:
        predicted = floor_names(names[photo], confidence[photo], floor)
        if not np.any((predicted == FOLLOW) & (data.classes[photo] != FOLLOW)):
            return float(floor)
    return None


def recipe_predictions(data, recipe, C, folds=5):
    """Out-of-fold (names, confidences) of every row for a :data:`PHOTO_RECIPES` value."""
    webcam_too, families, weight = recipe
    webcam = set_rows(data).get("webcam", np.zeros(len(data), bool))
    weights = np.where(webcam, weight, 1.0)
    names = np.empty(len(data), dtype=object)
    confidence = np.zeros(len(data))
    for train_rows, test_rows in GroupKFold(n_splits=folds).split(
            data.hands, data.classes, data.groups):
        if not webcam_too:
            train_rows = train_rows[~webcam[train_rows]]
        model = train(data.hands[train_rows], data.classes[train_rows],
                      families=parse_families(families), C=C, layout="fingers",
                      weights=None if weight == 1.0 else weights[train_rows])
        names[test_rows], confidence[test_rows] = model.predict(data.hands[test_rows])
    return names.astype(str), confidence


def format_summary(summary):
    return "  ".join(f"{name}: acc {a:.3f} fP {fp:.3f} fR {fr:.3f} wP {wp:.3f} wR {wr:.3f} "
                     f"ff {ff}" for name, (a, fp, fr, wp, wr, ff) in summary.items())


def photo_study(dev, test, C):
    """The ``photos`` stage: every recipe's out-of-fold sets at 0.5 and at its safe floor, then
    the recipes trained on dev and judged on the held-out rows at the dev safe floor."""
    print(f"webcam photos: dev {int(set_rows(dev)['webcam'].sum())} rows, held out "
          f"{int(set_rows(test)['webcam'].sum())} rows "
          f"(sessions {sorted(set(test.groups[set_rows(test)['webcam']]))})")
    for label, recipe in PHOTO_RECIPES.items():
        names, confidence = recipe_predictions(dev, recipe, C)
        floor = safe_floor(dev, names, confidence)
        print(f"== {label} (C {C:g}) 5-fold grouped CV on dev")
        print("   floor 0.50: " + format_summary(set_summary(dev, names, confidence, 0.5)))
        if floor is not None:
            print(f"   floor {floor:.2f}: "
                  + format_summary(set_summary(dev, names, confidence, floor)), flush=True)


def keypoint_windows(data, names, confidence, floor, xi, accept=10, held=50):
    """Debouncer over real consecutive keypoint frames (out-of-fold predictions) of every
    recording: (accepted fraction of 10-frame windows of a command recording, false-command
    windows / all 50-frame windows of ``other`` recordings (shorter ones whole), windows
    counted)."""
    predicted = floor_names(names, confidence, floor)
    accepted, commands, false, others = 0, 0, 0, 0
    for group in np.unique(data.groups[data.sources == "keypoint"]):
        rows = np.flatnonzero(data.groups == group)
        true = data.classes[rows[0]]
        size = accept if true in COMMANDS else held
        starts = range(0, max(1, len(rows) - size + 1), max(1, size // 2))
        for start in starts:
            window = predicted[rows[start:start + size]]
            if true in COMMANDS and len(window) < size:
                continue
            debouncer = Debouncer(xi)
            fired = [c for c in (debouncer.update(f) for f in window) if c]
            if true in COMMANDS:
                commands += 1
                accepted += bool(fired) and fired[0] == true
            else:
                others += 1
                false += bool(fired)
    return accepted / max(1, commands), false / max(1, others), commands, others


def jittered_shapes(model, photos, count, seed=0):
    """[(true class, names, confidences)] of ``count`` jittered frames of every photo."""
    from followme.core.gestures.landmarks import HandLandmarker
    from followme.tools.gestures.photos import classify_photo, jitter, read_rgb

    rng = np.random.default_rng(seed)
    landmarker = HandLandmarker(max_hands=1, static_image_mode=True, model_complexity=1)
    shapes = []
    try:
        for path, true in photos:
            rgb = read_rgb(path)
            names, confidence = [], []
            for _ in range(count):
                name, conf, _found = classify_photo(landmarker, model, jitter(rgb, rng))
                names.append(name)
                confidence.append(conf)
            shapes.append((true, np.array(names), np.array(confidence)))
    finally:
        landmarker.close()
    return shapes


def operating_point(dev, options, weight, jitter_root, folds=5, jitter_count=10):
    """Print per-frame curves and, per floor and xi, the held-gesture requirements."""
    names, confidence = cross_validate(dev.hands, dev.classes, dev.groups, folds,
                                       weights=row_weights(dev, weight), **options)
    floors = np.round(np.arange(0.0, 2.01, 0.1), 2)
    for source in ("photo", "keypoint"):
        rows = dev.sources == source
        curves = threshold_curves(dev.classes[rows], names[rows], confidence[rows], floors)
        print(f"== per-frame curves, {source} rows (out-of-fold)")
        print("floor " + " ".join(f"{k:>16}" for k in curves if k != "floor"))
        for k, floor in enumerate(floors):
            print(f"{floor:5.2f} " + " ".join(f"{curves[key][k]:16.4f}" for key in curves
                                              if key != "floor"))
    shapes = []
    if jitter_root:
        # the photos of the first fold's people, jittered,
        # through a model trained on the other folds
        train_rows, test_rows = next(
            GroupKFold(n_splits=folds).split(dev.hands, dev.classes, dev.groups))
        model = train(dev.hands[train_rows], dev.classes[train_rows],
                      weights=(None if row_weights(dev, weight) is None
                               else row_weights(dev, weight)[train_rows]),
                      **options)
        test_rows = test_rows[dev.sources[test_rows] == "photo"]
        photos = [(os.path.join(jitter_root, f), c)
                  for f, c in zip(dev.files[test_rows], dev.classes[test_rows])]
        shapes = jittered_shapes(model, photos, jitter_count)
        found = np.mean([np.isfinite(c).mean() for _, _, c in shapes])
        print(f"== {len(shapes)} photos x {jitter_count} jittered frames "
              f"(hand found in {found:.3f} of the frames)")
    print("floor  xi | keypoint windows: accept 1 s, false 5 s | "
          "jittered photos: accept 1 s, false 5 s")
    for floor in floors[::2]:
        for xi in range(2, 11):
            accept, false, n_commands, n_others = keypoint_windows(
                dev, names, confidence, floor, xi)
            line = f"{floor:5.2f} {xi:3d} | {accept:.3f} ({n_commands}) {false:.4f} ({n_others})"
            if shapes:
                photo_accept, photo_false = held_shape_rates(
                    [(t, floor_names(n, c, floor)) for t, n, c in shapes], xi)
                line += f" | {photo_accept:.3f} {photo_false:.4f}"
            print(line, flush=True)


if __name__ == "__main__":
    sys.exit(main())
