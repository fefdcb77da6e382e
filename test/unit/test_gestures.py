"""Gesture core: feature invariances, synthesis, debouncer, target box, model files, classifier."""

import json
import os
import shlex
import shutil

import numpy as np
import pytest

from followme.core.gestures import recognition
from followme.core.gestures.dataset import (
    classes_of,
    load_golden_csv,
    load_keypoint_csv,
    recording_groups,
)
from followme.core.gestures.features import (
    LAYOUTS,
    feature_matrix,
    feature_vector,
    normalise_landmarks,
)
from followme.core.gestures.recognition import (
    DECISION_TOLERANCE,
    Debouncer,
    GestureClassifier,
    GestureModelError,
    GestureRecognizer,
    hands_in_box,
)
from followme.core.model_file import agreement
from followme.tools.gestures import cli as gesture_cli
from followme.tools.gestures import training as gesture_train
from followme.tools.gestures.synthesis import compose, synthesise

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(REPO, "data", "gestures")
MODEL = os.path.join(DATA, "gesture_svm.onnx")


@pytest.fixture(scope="module")
def data():
    hands, labels = load_keypoint_csv(os.path.join(DATA, "keypoint.csv"))
    return hands, labels, classes_of(labels)


@pytest.fixture(scope="module")
def shipped():
    return GestureClassifier.load(MODEL)


def pixels(row, wrist=(300.0, 200.0), size=90.0):
    """A keypoint-CSV row as landmarks in pixels."""
    return np.asarray(wrist) + size * np.asarray(row)


def test_features_are_invariant_to_translation_scale_and_handedness(data):
    hand = pixels(data[0][2000])
    reference = feature_vector(hand)
    assert reference.shape == (42,)
    np.testing.assert_allclose(feature_vector(hand + [123.0, -45.0]), reference, atol=1e-9)
    np.testing.assert_allclose(feature_vector(hand * 3.7), reference, atol=1e-9)
    mirrored = hand * [-1.0, 1.0] + [640.0, 0.0]  # the other hand / an unmirrored camera
    np.testing.assert_allclose(feature_vector(mirrored), reference, atol=1e-9)
    # but not to the shape itself: a fist is far from an open hand
    assert np.linalg.norm(feature_vector(pixels(data[0][0])) - reference) > 1.0


def test_xyz_layout_is_63_values_and_needs_z(data):
    hand3 = np.column_stack([pixels(data[0][5]), np.linspace(0, 20, 21)])
    assert feature_vector(hand3, "xyz").shape == (63,)
    with pytest.raises(ValueError, match="needs z"):
        feature_vector(hand3[:, :2], "xyz")
    with pytest.raises(ValueError, match="points"):
        normalise_landmarks(np.zeros((20, 2)))


def test_composing_every_finger_open_from_a_hand_gives_that_hand(data):
    hand = normalise_landmarks(data[0][100])
    fist = normalise_landmarks(data[0][1600])
    np.testing.assert_allclose(compose(hand, hand, fist, [1, 1, 1, 1, 1]), hand, atol=1e-9)
    np.testing.assert_allclose(compose(hand, hand, hand, [0, 0, 0, 0, 0]), hand, atol=1e-9)
    thumbs_up = compose(fist, hand, fist, [1, 0, 0, 0, 0])
    np.testing.assert_allclose(thumbs_up[5:], fist[5:], atol=1e-9)  # the fingers stay folded
    assert not np.allclose(thumbs_up[1:5], fist[1:5])


def test_synthesis_is_deterministic_for_a_seed(data):
    hands, _, classes = data
    opened = np.array([normalise_landmarks(h) for h in hands[classes == "wait"][:50]])
    fists = np.array([normalise_landmarks(h) for h in hands[classes == "follow"][:50]])
    a = synthesise(opened, fists, "call", 10, np.random.default_rng(3))
    b = synthesise(opened, fists, "call", 10, np.random.default_rng(3))
    assert a.shape == (10, 21, 2)
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="family"):
        synthesise(opened, fists, "wave", 1, np.random.default_rng(0))


def test_debouncer_emits_after_xi_equal_outputs_once_and_resets():
    debouncer = Debouncer(xi=3)
    assert [debouncer.update("follow") for _ in range(5)] == [None, None, "follow", None, None]
    assert [debouncer.update(o) for o in ("wait", "wait", "other", "wait", "wait")] == [None] * 5
    assert debouncer.update("wait") == "wait"
    debouncer.update("follow")
    debouncer.update("follow")
    debouncer.update(None)  # lost hand
    assert debouncer.update("follow") is None
    assert [Debouncer(1).update("other"), Debouncer(1).update("wait")] == [None, "wait"]
    with pytest.raises(ValueError, match="xi"):
        Debouncer(0)


def test_only_hands_with_the_wrist_in_the_expanded_box_count():
    hand = np.zeros((21, 2))
    inside, edge, outside = hand + [150, 150], hand + [208, 150], hand + [400, 150]
    box = (100, 100, 100, 100)
    assert len(hands_in_box([inside, edge, outside], box)) == 1
    assert len(hands_in_box([inside, edge, outside], box, margin=0.1)) == 2
    with pytest.raises(ValueError, match="box"):
        hands_in_box([inside], (0, 0, 0, 10))


def test_recognizer_needs_a_target_box_and_a_hand_inside_it(data, shipped):
    fist = pixels(data[0][1600], wrist=(300, 300))
    recognizer = GestureRecognizer(shipped, Debouncer(2), min_confidence=0.0)
    assert recognizer.update([fist], None) == (None, 0.0, None)
    assert recognizer.update([fist], (0, 0, 100, 100))[0] is None
    outputs = [recognizer.update([fist], (200, 100, 200, 400)) for _ in range(3)]
    assert [o[0] for o in outputs] == ["follow"] * 3
    assert [o[2] for o in outputs] == [None, "follow", None]


def test_shipped_model_metadata_names_the_training_command(shipped):
    assert shipped.layout == gesture_train.DEFAULT_LAYOUT and shipped.classes == (
        "follow",
        "other",
        "wait",
    )
    assert shipped.metadata["training_command"].startswith("scripts/train_gestures")
    assert (
        "--photos data/gestures/sign_digits_landmarks.csv" in shipped.metadata["training_command"]
    )
    assert shipped.metadata["feature_size"] == LAYOUTS[shipped.layout]


def test_the_shipped_command_retrains_the_shipped_model(tmp_path, shipped):
    """What must hold on any CPU, Python and scikit-learn (3.11 / 1.9.1, the robot's 3.8 / 1.3.2):
    the model the shipped command trains now has the shipped file's classes, layout and features,
    the same class for every real row in the repository, decision values within DECISION_TOLERANCE.
    (Not bytes or hashes: another CPU rounds differently in the last bits.) The command itself
    checked its export against its scikit-learn pipeline on the training rows."""
    args = shlex.split(shipped.metadata["training_command"])[1:]
    args[args.index("--output") + 1] = str(tmp_path / "again.onnx")
    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        assert gesture_train.main(args) == 0
    finally:
        os.chdir(cwd)
    again = GestureClassifier.load(str(tmp_path / "again.onnx"))
    for key in ("layout", "feature_size", "classes", "format_version"):
        assert again.metadata[key] == shipped.metadata[key]
    assert again.metadata["export_check"]["max_difference"] <= DECISION_TOLERANCE
    assert shipped.metadata["training_files"] == [
        "data/gestures/keypoint.csv",
        "data/gestures/sign_digits_landmarks.csv",
    ]
    real = gesture_train.load_hands(
        [os.path.join(DATA, "keypoint.csv")], [os.path.join(DATA, "sign_digits_landmarks.csv")]
    )
    features = feature_matrix(real.hands[:, :, :2], shipped.layout)
    check = agreement(*again.decide(features), *shipped.decide(features), DECISION_TOLERANCE)
    assert check["rows"] == len(real) == 6849


def test_saving_checks_the_export_and_writes_nothing_that_disagrees(tmp_path, data, monkeypatch):
    hands, _, classes = data
    rows = np.concatenate([np.flatnonzero(classes == c)[:40] for c in ("wait", "follow", "other")])
    model = GestureClassifier(layout="fingers", C=1.0).fit(hands[rows], classes[rows])
    with pytest.raises(ValueError, match="must end with .onnx"):
        model.save(str(tmp_path / "m.joblib"))
    monkeypatch.setattr(recognition, "DECISION_TOLERANCE", 0.0)  # float32 in onnxruntime: > 0
    with pytest.raises(ValueError, match="scores differ by up to"):
        model.save(str(tmp_path / "m.onnx"))
    assert not os.path.exists(tmp_path / "m.onnx")
    monkeypatch.undo()
    model.save(str(tmp_path / "m.onnx"))
    loaded = GestureClassifier.load(str(tmp_path / "m.onnx"))
    names, confidence = loaded.predict(hands[::50])
    expected_names, expected_confidence = model.predict(hands[::50])
    assert list(names) == list(expected_names)
    np.testing.assert_allclose(confidence, expected_confidence, atol=DECISION_TOLERANCE)
    with pytest.raises(ValueError, match="fit first"):
        loaded.save(str(tmp_path / "again.onnx"))


def test_missing_incompatible_and_corrupt_models_fail_clearly(tmp_path):
    with pytest.raises(GestureModelError, match="no file at"):
        GestureClassifier.load(str(tmp_path / "absent.onnx"))
    with pytest.raises(GestureModelError, match="scikit-learn pickle.*train_gestures"):
        GestureClassifier.load(str(tmp_path / "gesture_svm.joblib"))
    model = str(tmp_path / "m.onnx")
    meta = str(tmp_path / "m.json")
    shutil.copy(MODEL, model)
    with pytest.raises(GestureModelError, match="no file at .*m.json"):
        GestureClassifier.load(model)
    open(meta, "w").write("{not json")
    with pytest.raises(GestureModelError, match="unreadable metadata"):
        GestureClassifier.load(model)
    info = json.load(open(os.path.join(DATA, "gesture_svm.json")))
    json.dump(dict(info, layout="polar"), open(meta, "w"))
    with pytest.raises(GestureModelError, match="layout 'polar'"):
        GestureClassifier.load(model)
    json.dump(dict(info, layout="xyz", feature_size=63), open(meta, "w"))
    with pytest.raises(GestureModelError, match="takes 44 features, its metadata says 63"):
        GestureClassifier.load(model)
    json.dump(dict(info, classes=["follow", "stop", "wait"]), open(meta, "w"))
    with pytest.raises(GestureModelError, match="has classes"):
        GestureClassifier.load(model)
    json.dump(info, open(meta, "w"))
    GestureClassifier.load(model)
    with open(model, "r+b") as handle:
        handle.seek(1000)
        handle.write(b"garbage")
    with pytest.raises(GestureModelError, match="checksum"):
        GestureClassifier.load(model)
    open(model, "wb").write(b"not a model")
    json.dump(
        dict(info, sha256=__import__("hashlib").sha256(b"not a model").hexdigest()), open(meta, "w")
    )
    with pytest.raises(GestureModelError, match="cannot be loaded by onnxruntime.*train_gestures"):
        GestureClassifier.load(model)


def test_a_model_made_by_another_scikit_learn_loads_and_gives_the_same_answers(
    tmp_path, shipped, data
):
    """The point of ONNX files: the versions that made a file are recorded, never required."""
    model = str(tmp_path / "m.onnx")
    shutil.copy(MODEL, model)
    info = json.load(open(os.path.join(DATA, "gesture_svm.json")))
    json.dump(
        dict(info, made_with=dict(info["made_with"], sklearn="9.0.0", python="3.14.0")),
        open(str(tmp_path / "m.json"), "w"),
    )
    hands = data[0][::100]
    names, confidence = GestureClassifier.load(model).predict(hands)
    expected_names, expected_confidence = shipped.predict(hands)
    assert list(names) == list(expected_names)
    np.testing.assert_array_equal(confidence, expected_confidence)


def test_classifier_trained_on_some_recordings_classifies_the_others(data):
    hands, labels, classes = data
    groups = recording_groups(hands, labels)
    test = groups % 4 == 0  # every 4th recording held out
    model = gesture_train.train(hands[~test], classes[~test], per_family=100)
    names, confidence = model.predict(hands[test])
    assert np.mean(names == classes[test]) > 0.85
    for name in ("wait", "follow"):
        assert np.mean(names[classes[test] == name] == name) > 0.8


def test_shipped_model_on_mediapipe_golden_landmarks(shipped):
    names, golden, expected = load_golden_csv(os.path.join(DATA, "mediapipe_golden_landmarks.csv"))
    predicted = [shipped.classify(hand * [640, 480, 640], 0.5)[0] for hand in golden]
    assert dict(zip(names, predicted))["fist"] == "follow"
    assert [p for p, e in zip(predicted, expected) if e == "other"] == ["other"] * 5


def test_recording_groups_split_on_label_changes_and_jumps():
    hands = np.zeros((5, 21, 2))
    hands[3:] += 0.5
    groups = recording_groups(hands, np.array([0, 0, 1, 1, 1]))
    assert list(groups) == [0, 0, 1, 2, 2]


def test_train_and_evaluate_commands(tmp_path, capsys, data):
    hands, labels, _ = data
    rows = np.concatenate([np.flatnonzero(labels == k)[:60] for k in range(4)])
    csv_path = str(tmp_path / "small.csv")
    np.savetxt(
        csv_path,
        np.column_stack([labels[rows], hands[rows].reshape(len(rows), -1)]),
        delimiter=",",
        fmt="%.6g",
    )
    model = str(tmp_path / "small.onnx")
    assert gesture_train.main([csv_path, "--output", model, "--per-family", "20"]) == 0
    info = json.load(open(str(tmp_path / "small.json")))
    assert (
        info["training_command"]
        == f"scripts/train_gestures {csv_path} --output {model} --per-family 20"
    )
    capsys.readouterr()
    png = str(tmp_path / "confusion.png")
    assert gesture_cli.main([csv_path, "--model", model, "--json", "--confusion", png]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) == {
        "accuracy",
        "per_class",
        "hand_detection_rate",
        "n",
        "confusion",
        "not_found",
    }
    assert set(report["per_class"]) == {"wait", "follow", "other"}
    assert set(report["per_class"]["wait"]) == {"precision", "recall", "f1"}
    assert report["n"] == 240 and report["hand_detection_rate"] == 1.0
    assert report["accuracy"] > 0.8
    assert open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
