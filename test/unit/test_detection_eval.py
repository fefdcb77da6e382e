"""Tests of followme.tools.detection_eval: IoU, optimal matching, counting with ignored boxes,
MOTChallenge loading and the CLI, on hand-made boxes and a synthetic sequence."""
import json

import cv2
import numpy as np
import pytest

from followme.core.perception.segmentation.base import PersonInstance
from followme.tools.detection_eval import (
    Counts,
    box_iou,
    count_frame,
    evaluate_sequence,
    find_sequences,
    load_sequence,
    main,
    match,
)


def test_box_iou_hand_computed():
    iou = box_iou([[0, 0, 10, 10], [5, 0, 15, 10]],
                  [[0, 0, 10, 10], [20, 20, 30, 30], [0, 0, 5, 10]])
    np.testing.assert_allclose(iou, [[1.0, 0.0, 0.5], [50 / 150, 0.0, 0.0]])
    assert box_iou([], [[0, 0, 1, 1]]).shape == (0, 1)


def test_match_is_one_to_one_and_maximises_total_iou():
    # 1-D in x, all 10 px wide and tall. Greedy on the best pair (p0-g0, IoU 0.818) would leave
    # p1 unmatched (p1-g1 is 0.333); the optimum pairs p0-g1 (0.667) and p1-g0 (0.667).
    gt = np.array([[0, 0, 10, 10], [3, 0, 13, 10]], float)
    pred = np.array([[1, 0, 11, 10], [-2, 0, 8, 10]], float)
    np.testing.assert_allclose(box_iou(pred, gt), [[9 / 11, 8 / 12], [8 / 12, 5 / 15]])
    assert sorted(match(pred, gt)) == [(0, 1), (1, 0)]
    assert match(pred, gt, iou_threshold=0.7) == [(0, 0)]
    assert match([], gt) == []
    with pytest.raises(ValueError, match="iou_threshold"):
        match(pred, gt, iou_threshold=0.0)


def test_count_frame_with_ignored_boxes():
    gt = [[0, 0, 10, 20]]
    ignored = [[50, 0, 60, 20]]
    pred = [[0, 0, 10, 19], [50, 0, 60, 20], [100, 0, 110, 20], [1, 0, 11, 20]]
    counts = count_frame(pred, gt, ignored)
    # duplicate and stray are FP, ignored is not
    assert (counts.tp, counts.fp, counts.fn) == (1, 2, 0)
    assert count_frame([], gt) == Counts(0, 0, 1)
    with pytest.raises(ValueError, match="pred"):
        count_frame([[0, 0, 1]], gt)


def test_counts_precision_recall_f1():
    counts = Counts(3, 1, 0) + Counts(3, 1, 4)
    assert (counts.tp, counts.fp, counts.fn) == (6, 2, 4)
    assert counts.precision == pytest.approx(0.75) and counts.recall == pytest.approx(0.6)
    assert counts.f1 == pytest.approx(2 * 0.75 * 0.6 / 1.35)
    assert Counts().precision == Counts().recall == Counts().f1 == 0.0


def _write_sequence(root, name="SEQ-01"):
    seq = root / name
    (seq / "img1").mkdir(parents=True)
    (seq / "gt").mkdir()
    (seq / "seqinfo.ini").write_text(f"[Sequence]\nname={name}\nimDir=img1\nimExt=.jpg\n")
    for number in (1, 2):
        cv2.imwrite(str(seq / "img1" / f"{number:06d}.jpg"), np.full((200, 300, 3), 90, np.uint8))
    rows = [
        "1,1,11,21,30,60,1,1,1.0",     # counted: (10, 20, 40, 80)
        "1,2,101,21,30,60,1,1,0.2",    # pedestrian below the visibility cutoff: ignored
        "1,3,201,21,30,60,0,7,1.0",    # static person: ignored
        "1,4,151,101,40,40,0,3,1.0",   # car: neither
        "2,1,13,21,30,60,1,1,0.9",
        "3,1,13,21,30,60,1,1,0.9",     # no image for frame 3: not loaded
    ]
    (seq / "gt" / "gt.txt").write_text("\n".join(rows) + "\n")
    return seq


def test_load_sequence_filters_classes_and_visibility(tmp_path):
    seq = _write_sequence(tmp_path)
    frames = load_sequence(str(seq), min_visibility=0.5)
    assert len(frames) == 2
    np.testing.assert_array_equal(frames[0].gt, [[10, 20, 40, 80]])
    np.testing.assert_array_equal(frames[0].ignored, [[100, 20, 130, 80], [200, 20, 230, 80]])
    np.testing.assert_array_equal(frames[1].gt, [[12, 20, 42, 80]])
    assert len(load_sequence(str(seq), min_visibility=0.0)[0].gt) == 2
    assert find_sequences(str(tmp_path)) == [str(seq)] and find_sequences(str(seq)) == [str(seq)]
    with pytest.raises(ValueError, match="data"):
        find_sequences(str(tmp_path / "SEQ-01" / "img1"))


def test_load_sequence_reads_mot15_rows_as_visible_pedestrians(tmp_path):
    seq = _write_sequence(tmp_path, "TUD-TEST")
    (seq / "gt" / "gt.txt").write_text("1,1,11,21,30,60,1,-1,-1,-1\n1,2,101,21,30,60,0,4.4,5.5,0\n")
    frames = load_sequence(str(seq), min_visibility=0.5)
    np.testing.assert_array_equal(frames[0].gt, [[10, 20, 40, 80]])        # conf 1: counted
    np.testing.assert_array_equal(frames[0].ignored, [[100, 20, 130, 80]])  # conf 0: ignored
    assert len(frames[1].gt) == 0


class _FixedBoxes:
    """A stand-in segmenter that returns the same boxes on every image."""

    def __init__(self, boxes):
        self.boxes = boxes

    def segment(self, rgb):
        return [PersonInstance(np.zeros(rgb.shape[:2], bool), box, 1.0) for box in self.boxes]


def test_evaluate_sequence_counts_every_frame(tmp_path):
    frames = load_sequence(str(_write_sequence(tmp_path)))
    result = evaluate_sequence(_FixedBoxes([(10, 20, 40, 80), (100, 20, 130, 80),
                                            (250, 150, 290, 190)]), frames)
    # frame 1: TP + ignored + FP; frame 2: TP (IoU 28/32 with the shifted box) + 2 FP
    assert (result["tp"], result["fp"], result["fn"]) == (2, 3, 0)
    assert result["precision"] == 0.4 and result["recall"] == 1.0 and result["frames"] == 2
    assert result["ms_per_frame"] >= 0.0


def test_cli_prints_json(tmp_path, capsys):
    seq = _write_sequence(tmp_path)
    assert main(["--data", str(tmp_path), "--backend", "hog_selfie", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    result = report["sequences"][seq.name]
    assert report["backend"] == "hog_selfie" and report["iou"] == 0.5
    assert (result["tp"], result["fp"], result["fn"]) == (0, 0, 2)     # flat grey: nobody
    with pytest.raises(SystemExit):
        main(["--data", str(tmp_path), "--backend", "nope"])
