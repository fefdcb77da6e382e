"""Gestures on real photos: vocabulary, rotation / finger-state features, photo framing, person ids,
the shipped landmark CSV, operating-point maths and evaluate_gestures --images on real photos."""
import json
import os
import shutil

import numpy as np
import pytest

from followme.core.gestures import vocabulary
from followme.core.gestures.dataset import PHOTO_COLUMNS, load_keypoint_csv, load_photo_csv
from followme.core.gestures.features import (
    LAYOUTS,
    feature_vector,
    finger_states,
    upright_landmarks,
)
from followme.core.gestures.landmarks import PhotoFraming
from followme.core.gestures.recognition import GestureClassifier
from followme.tools.gestures import cli as gesture_cli
from followme.tools.gestures.operating_point import (
    command_probability,
    held_shape_rates,
    threshold_curves,
)
from followme.tools.gestures.photos import labelled_photos, sign_digit_people

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(REPO, "data", "gestures")
SAMPLE = os.path.join(DATA, "sign_digits_sample")     # one person's ten digits (Apache-2.0)
MODEL = os.path.join(DATA, "gesture_svm.onnx")


@pytest.fixture(scope="module")
def keypoints():
    return load_keypoint_csv(os.path.join(DATA, "keypoint.csv"))


def turn(hand, degrees):
    theta = np.radians(degrees)
    rotation = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    return hand @ rotation.T


def test_vocabulary_is_the_one_source_of_class_names():
    assert vocabulary.CLASSES == ("wait", "follow", "other")
    assert set(vocabulary.COMMANDS) == {"wait", "follow"}
    assert set(vocabulary.LABEL_CLASSES.values()) == set(vocabulary.CLASSES)
    assert all(vocabulary.LABEL_CLASSES[i] == c for c, i in vocabulary.CLASS_LABELS.items())
    assert [d for d, c in vocabulary.SIGN_DIGIT_CLASSES.items() if c == "wait"] == [5]
    with pytest.raises(ValueError, match="wait"):
        vocabulary.check_class("stop")


def test_rotation_and_finger_features_ignore_tilt_and_size_but_not_shape(keypoints):
    hands, labels = keypoints
    opened, fist = (hands[np.flatnonzero(labels == 0)[10]] * 90,
                    hands[np.flatnonzero(labels == 1)[10]] * 90)
    for layout in ("xy_rot", "fingers", "xy_rot_fingers"):
        reference = feature_vector(opened, layout)
        assert reference.shape == (LAYOUTS[layout],)
        tilted = turn(opened, 40.0) * 1.7 + [300.0, 120.0]
        np.testing.assert_allclose(feature_vector(tilted, layout), reference, atol=1e-9)
        mirrored = opened * [-1.0, 1.0]
        np.testing.assert_allclose(feature_vector(mirrored, layout), reference, atol=1e-9)
        assert np.linalg.norm(feature_vector(fist, layout) - reference) > 1.0
    # the plain layout is not rotation invariant
    assert np.linalg.norm(feature_vector(turn(opened, 40.0), "xy")
                          - feature_vector(opened, "xy")) > 0.5
    upright = upright_landmarks(opened)
    axis = upright[[5, 9, 13, 17]].mean(axis=0)
    assert abs(axis[0]) < 1e-9 and axis[1] < 0        # the palm points up the image
    # an extended index finger is straight; a folded one is not
    straightness = 8 + 6                               # index finger: after the thumb's 8 values
    assert finger_states(opened)[straightness] > 0.9 > finger_states(fist)[straightness] + 0.3
    with pytest.raises(ValueError, match="layout"):
        feature_vector(opened, "polar")


def test_photo_framing_maps_back_to_the_original_pixels():
    rgb = np.zeros((100, 80, 3), dtype=np.uint8)
    rgb[30, 20] = 255
    framed, scale, (dx, dy) = PhotoFraming(pad=0.5, min_side=300).apply(rgb)
    assert scale == 3.0 and dx == dy == 150.0
    assert framed.shape == (300 + 300, 240 + 300, 3)
    y, x = np.unravel_index(np.argmax(framed[:, :, 0]), framed.shape[:2])
    assert abs((x - dx) / scale - 20) <= 1 and abs((y - dy) / scale - 30) <= 1
    assert PhotoFraming().apply(rgb)[0].shape == rgb.shape
    with pytest.raises(ValueError, match="border"):
        PhotoFraming(border="mirror")


def test_sign_digit_people_follow_the_camera_sequence(tmp_path):
    from PIL import Image

    def photo(number, digit, seconds):
        folder = tmp_path / str(digit)
        folder.mkdir(exist_ok=True)
        path = str(folder / f"IMG_{number:04d}.JPG")
        exif = Image.Exif()
        exif[306] = f"2017:12:14 10:{seconds // 60:02d}:{seconds % 60:02d}"
        Image.new("RGB", (8, 8)).save(path, exif=exif)
        return path, "other", digit

    # person A: 0..9 with a retake of 3 out of order; person B: 0..4;
    # person C: 5..9 after a long pause
    shots = [(0, 0), (1, 1), (2, 2), (3, 3), (4, 3), (5, 4), (6, 5), (7, 6), (8, 7), (9, 8),
             (10, 9)]
    shots += [(11 + d, d) for d in range(5)] + [(30 + d, 5 + d) for d in range(5)]
    photos = [photo(n, d, 4 * n if n < 30 else 600 + 4 * n) for n, d in shots]
    people = sign_digit_people(photos)
    assert list(people) == [0] * 11 + [1] * 5 + [2] * 5
    with pytest.raises(ValueError, match="Sign Language Digits"):
        sign_digit_people([(str(tmp_path / "0" / "x.jpg"), "other", 0)])


def test_folder_layouts(tmp_path):
    digits = labelled_photos(SAMPLE)
    assert len(digits) == 10 and [c for _, c, d in digits if d == 5] == ["wait"]
    for name in ("wait", "other"):
        (tmp_path / name / "bob").mkdir(parents=True)
    shutil.copy(os.path.join(SAMPLE, "5", "IMG_4941.JPG"), str(tmp_path / "wait" / "bob" / "a.JPG"))
    shutil.copy(os.path.join(SAMPLE, "1", "IMG_4937.JPG"), str(tmp_path / "other" / "b.png"))
    (tmp_path / "other" / "notes.txt").write_text("not a photo")
    found = labelled_photos(str(tmp_path))
    assert [(os.path.basename(p), c) for p, c, _ in found] == [("a.JPG", "wait"),
                                                               ("b.png", "other")]
    with pytest.raises(ValueError, match="class folders"):
        labelled_photos(str(tmp_path / "wait" / "bob"))


def test_shipped_photo_landmarks_cover_the_data_set():
    photos = load_photo_csv(os.path.join(DATA, "sign_digits_landmarks.csv"))
    assert len(photos.files) == 2062
    assert np.mean(photos.found) >= 0.95
    assert len(set(photos.people)) > 200
    assert all(vocabulary.SIGN_DIGIT_CLASSES[d] == c for d, c in zip(photos.digits, photos.classes))
    found = photos.detected()
    assert np.all(np.isfinite(found.hands)) and found.hands.shape[1:] == (21, 3)
    # every person's photos are one block of the camera sequence: the ids are usable groups
    assert max(np.sum(photos.people == p) for p in set(photos.people)) <= 11


def test_photo_csv_errors(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("file,class\nx.jpg,wait\n")
    with pytest.raises(ValueError, match="missing columns"):
        load_photo_csv(str(bad))
    wrong = tmp_path / "wrong.csv"
    wrong.write_text(",".join(PHOTO_COLUMNS) + "\n"
                     + ",".join(["x.jpg", "stop"] + [""] * 67) + "\n")
    with pytest.raises(ValueError, match="class"):
        load_photo_csv(str(wrong))


def test_command_probability_is_exact_for_small_cases():
    assert command_probability({"wait": 1.0}, 5, 10) == 1.0
    assert command_probability({"wait": 1.0}, 5, 4) == 0.0
    assert command_probability({"wait": 0.5}, 2, 2) == pytest.approx(0.25)
    # of the 8 sequences over {wait, follow}, only wfw and fwf give no pair
    assert command_probability({"wait": 0.5, "follow": 0.5}, 2, 3) == pytest.approx(0.75)
    assert command_probability({"wait": 0.5, "follow": 0.5}, 2, 3,
                               command="wait") == pytest.approx(0.375)
    rng = np.random.default_rng(0)      # against a simulation of the real Debouncer
    from followme.core.gestures.recognition import Debouncer
    fired = 0
    for _ in range(4000):
        debouncer = Debouncer(3)
        frames = rng.choice(["wait", "follow", "other"], size=12, p=[0.5, 0.2, 0.3])
        fired += any(debouncer.update(f) for f in frames)
    assert fired / 4000 == pytest.approx(command_probability({"wait": 0.5, "follow": 0.2}, 3, 12),
                                         abs=0.03)
    with pytest.raises(ValueError, match="xi"):
        command_probability({}, 0, 5)


def test_threshold_curves_and_held_shapes():
    true = np.array(["wait", "wait", "other", "other", "follow"])
    names = np.array(["wait", "wait", "wait", "other", "follow"])
    confidence = np.array([2.0, 0.5, 0.8, 3.0, 1.5])
    curves = threshold_curves(true, names, confidence, [0.0, 1.0])
    assert list(curves["wait_precision"]) == [pytest.approx(2 / 3), 1.0]
    assert list(curves["wait_recall"]) == [1.0, 0.5]
    assert list(curves["false_command"]) == [0.5, 0.0]
    accept, false = held_shape_rates(
        [("wait", ["wait"] * 10), ("other", ["other"] * 9 + ["wait"])], xi=3)
    assert accept == 1.0 and false == pytest.approx(command_probability({"wait": 0.1}, 3, 50))


def test_shipped_model_on_real_photos_and_evaluate_images(tmp_path, capsys):
    model = GestureClassifier.load(MODEL)
    assert model.metadata["layout"] in LAYOUTS
    out = str(tmp_path / "report")
    root = tmp_path / "photos"
    shutil.copytree(SAMPLE, str(root))
    import cv2
    # no hand in it
    cv2.imwrite(str(root / "5" / "blank.png"), np.full((120, 120, 3), 200, np.uint8))
    assert gesture_cli.main(["--images", str(root), "--output-dir", out, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["n"] == 11 and report["not_found"] == [os.path.join("5", "blank.png")]
    assert report["confusion"]["wait"]["wait"] == 1 and report["confusion"]["wait"]["other"] == 1
    assert report["confusion"]["other"]["other"] == 9               # 0-4, 6-9: no command
    for name in ("confusion.png", "pr_curves.png", "not_found.txt", "report.json"):
        assert os.path.getsize(os.path.join(out, name)) > 0
    assert open(os.path.join(out, "not_found.txt")).read().strip() == os.path.join("5", "blank.png")
