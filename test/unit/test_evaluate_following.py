"""followme.tools.evaluate_following on a simulator-made recording (followme.tools.sim_recording),
with the real MobileNetV2 Re-ID and the real tracker; labels, scoring and CLI errors."""
import json
import os

import numpy as np
import pytest

from followme.tools import evaluate_following as ef
from followme.tools.sim_recording import write_recording

FPS = 5.0


DURATION = 14.0       # the calibration (7 s), the look-alike crossing in front of the target (11 s)


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("sim_recording"))
    write_recording(out, "lookalike", fps=FPS, width=320, height=240, duration=DURATION,
                    min_pixels=100)
    return out


def test_the_recording_has_frames_and_labels(recording):
    frames = sorted(os.listdir(os.path.join(recording, "frames")))
    labels = ef.read_labels(os.path.join(recording, "labels.txt"))
    assert (len(frames) == len(labels) == len(os.listdir(os.path.join(recording, "instances")))
            == int(DURATION * FPS))
    # alone in view while calibrating
    assert all(labels[f] is not None for f in range(int(7 * FPS)))


@pytest.mark.torch
def test_evaluate_following_json_both_rules(recording, capsys):
    args = [os.path.join(recording, "frames"), "--labels", os.path.join(recording, "labels.txt"),
            "--calibration-frames", str(int(7 * FPS)), "--fps", str(FPS),
            "--segmenter", "ground_truth", "--instances", os.path.join(recording, "instances"),
            "--rule", "both", "--json", "--output-dir", os.path.join(recording, "out")]
    assert ef.main(args) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    result = json.loads(line)
    assert list(result) == list(ef.KEYS) + ["paper"] and list(result["paper"]) == list(ef.KEYS)
    assert result["frames"] == int(DURATION * FPS) - int(7 * FPS)
    assert result["present"] + result["absent"] == result["frames"]
    assert result["wrong_frames"] <= result["paper"]["wrong_frames"]
    assert result["longest_wrong_s"] <= result["paper"]["longest_wrong_s"]
    assert result["recall"] > 0.3 and result["hz"] > 0
    with open(os.path.join(recording, "out", "frames.csv")) as stream:
        rows = stream.read().splitlines()
    assert rows[0].startswith("frame,present,track_outcome") and len(rows) == result["frames"] + 1
    assert os.path.getsize(os.path.join(recording, "out", "timeline.png")) > 10000


@pytest.mark.torch
def test_adapt_runs_perceptions_adaptation_in_both_rules(recording, capsys):
    args = [os.path.join(recording, "frames"), "--labels", os.path.join(recording, "labels.txt"),
            "--calibration-frames", str(int(7 * FPS)), "--fps", str(FPS),
            "--segmenter", "ground_truth", "--instances", os.path.join(recording, "instances"),
            "--extractor", "mobilenetv2_imagenet", "--metric", "paper",  # the adaptation's (paper)
            "--rule", "both", "--json", "--adapt", "--adapt-param", "damping=0.1"]
    assert ef.main(args) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["frames"] == result["paper"]["frames"] == int(DURATION * FPS) - int(7 * FPS)
    assert result["recall"] > 0.3 and result["paper"]["recall"] > 0.3
    assert ef.main(args[:-2] + ["--adapt-param", "dampening=0.1"]) == 2   # a wrong name is an error
    assert "dampening" in capsys.readouterr().err


def test_labels_are_parsed_and_bad_lines_named(tmp_path):
    path = tmp_path / "labels.txt"
    path.write_text("# comment\n0 10 20 30 40\n\n2 0 0 0 0\n")
    assert ef.read_labels(str(path)) == {0: (10.0, 20.0, 40.0, 60.0), 2: None}
    for bad, message in (("0 1 2 3\n", "frame x y w h"), ("a 1 2 3 4\n", "frame x y w h"),
                         ("0 1 2 -3 4\n", "w, h >= 0"), ("1 0 0 0 0\n1 0 0 0 0\n", "twice")):
        path.write_text(bad)
        with pytest.raises(ValueError, match=message):
            ef.read_labels(str(path))


def score(frame, outcome, track=1, present=True):
    box = None if outcome in ("missed", "none") else (0, 0, 10, 10)
    return ef.FrameScore(frame, present, outcome, track if box else None, box, 0.0, None,
                         "tracking", 0.0, 1)


def test_the_metrics_follow_the_issue_definitions():
    scores = [score(0, "correct"), score(1, "wrong", 2), score(2, "wrong", 2), score(3, "correct"),
              score(4, "missed"), score(5, "none", present=False),
              score(7, "wrong", 3, present=False), score(8, "wrong", 3, present=False)]
    m = ef.summarise(scores, fps=10.0, seconds=2.0)
    assert m == {"frames": 8, "present": 5, "absent": 3, "recall": 0.4,
                 "precision": round(2 / 6, 4), "wrong_frames": 4, "longest_wrong_s": 0.2,
                 "switches": 3, "hz": 4.0}
    assert ef.judge(None, None) == ("none", 0.0)
    assert ef.judge((0, 0, 10, 10), None) == ("missed", 0.0)
    assert ef.judge((0, 0, 10, 10), (0, 0, 10, 12))[0] == "correct"
    assert ef.judge((0, 0, 10, 10), (5, 0, 15, 10))[0] == "wrong"
    assert ef.summarise([score(0, "missed")], 10.0, 1.0)["precision"] is None


@pytest.mark.torch
def test_cli_errors_exit_2(tmp_path, capsys):
    labels = tmp_path / "labels.txt"
    labels.write_text("0 0 0 0 0\n")
    assert ef.main([str(tmp_path / "missing.mp4"), "--labels", str(labels)]) == 2
    assert "not a video" in capsys.readouterr().err
    assert ef.main([str(tmp_path), "--labels", str(labels), "--calibration-frames", "2"]) == 2
    assert "--calibration-frames" in capsys.readouterr().err
    assert ef.main([str(tmp_path), "--labels", str(labels), "--instances", str(tmp_path)]) == 2
    assert "ground_truth" in capsys.readouterr().err
    frames = tmp_path / "frames"
    frames.mkdir()
    assert ef.main([str(frames), "--labels", str(labels)]) == 2
    assert "no images" in capsys.readouterr().err
    np.testing.assert_equal(ef.video_fps(str(frames)), None)
