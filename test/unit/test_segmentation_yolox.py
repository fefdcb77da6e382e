"""The yolox segmenter: the shipped YOLOX-nano on the real RGB-D frames, grid decoding, checks."""

import os
import shutil

import numpy as np
import pytest
from test_segmentation import person_blob

from followme.core.perception.segmentation import BACKENDS, make_segmenter
from followme.core.perception.segmentation import yolox as yolox_module
from followme.core.perception.segmentation.yolox import (
    INPUT_SIZE,
    YoloxSegmenter,
    grid,
    letterbox_top_left,
)

pytestmark = pytest.mark.torch  # imports torch


@pytest.fixture(scope="module")
def yolox():
    with YoloxSegmenter(num_threads=1) as segmenter:
        yield segmenter


def _iou(a, b):
    w = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    h = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - w * h
    return w * h / union


def test_yolox_boxes_and_masks_the_standing_person_in_every_real_frame(yolox, rgbd_frames):
    assert BACKENDS["yolox"] is YoloxSegmenter
    for frame in rgbd_frames:
        persons = yolox.segment(frame.rgb)
        assert persons and [p.score for p in persons] == sorted(
            (p.score for p in persons), reverse=True
        )
        blob = person_blob(frame.depth)
        ys, xs = np.nonzero(blob)
        blob_box = (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)
        best = max(persons, key=lambda p: _iou(p.box, blob_box))
        assert best is persons[0], frame.name  # the nearest person scores highest
        assert _iou(best.box, blob_box) > 0.6, (frame.name, best.box, blob_box)
        assert best.mask.shape == frame.rgb.shape[:2] and best.mask.dtype == bool
        valid = np.isfinite(frame.depth)
        assert (best.mask & blob).sum() > 0.7 * blob.sum(), frame.name
        far = best.mask & valid & (frame.depth > 3.0)  # the hall behind, seen through the box
        assert far.sum() < 0.15 * best.mask.sum(), frame.name
        # the seated people at the left edge are found too (hog_selfie misses most of them)
        assert sum(p.box[2] < 200 for p in persons) >= 2, frame.name


def test_yolox_finds_nobody_in_the_empty_wall(yolox, rgbd_frames):
    empty = np.ascontiguousarray(
        rgbd_frames[0].rgb[0:60, :, :].repeat(8, axis=0)
    )  # the ceiling lights
    assert yolox.segment(empty) == []


def test_decode_places_a_cell_s_box_where_the_grid_says():
    segmenter = YoloxSegmenter.__new__(YoloxSegmenter)
    segmenter.score_threshold, segmenter.nms_threshold = 0.3, 0.45
    segmenter._cells, segmenter._strides = grid()
    cells, strides = segmenter._cells, segmenter._strides
    assert (
        len(cells) == 3549 and (strides == 8).sum() == 52 * 52 and (strides == 32).sum() == 13 * 13
    )
    output = np.zeros((1, 3549, 85), np.float32)
    row = 52 * 52 + 26 * 5 + 7  # stride 16, cell x 7, y 5
    output[0, row, :4] = (0.5, 0.25, np.log(4.0), np.log(8.0))
    output[0, row, 4], output[0, row, 5] = 0.9, 0.8  # objectness x person = 0.72
    other = 10
    output[0, other, 4], output[0, other, 6] = 0.9, 0.9  # a bicycle: not a person
    ratio = 0.5  # a 832-px image scaled to 416
    ((box, score),) = segmenter.decode(output, ratio, width=832, height=600)
    cx, cy, w, h = (7.5 * 16, 5.25 * 16, 4 * 16, 8 * 16)
    np.testing.assert_allclose(
        box,
        [(cx - w / 2) / ratio, (cy - h / 2) / ratio, (cx + w / 2) / ratio, (cy + h / 2) / ratio],
        rtol=1e-5,
    )
    assert score == pytest.approx(0.72)
    output[0, row, 4] = 0.3  # 0.24 < score_threshold
    assert segmenter.decode(output, ratio, 832, 600) == []


def test_letterbox_is_bgr_top_left_on_grey():
    rgb = np.zeros((100, 200, 3), np.uint8)
    rgb[..., 0] = 255  # red
    blob, ratio = letterbox_top_left(rgb)
    assert blob.shape == (1, 3, INPUT_SIZE, INPUT_SIZE) and ratio == pytest.approx(INPUT_SIZE / 200)
    assert tuple(blob[0, :, 10, 10]) == (0, 0, 255)  # BGR: red is the last channel
    assert tuple(blob[0, :, INPUT_SIZE - 1, 10]) == (114, 114, 114)  # padded below, not centred


def test_a_changed_shipped_model_is_refused(tmp_path, monkeypatch):
    broken = tmp_path / "yolox_nano.onnx"
    shutil.copy(yolox_module.shipped_model_path(), broken)
    with open(broken, "r+b") as stream:
        stream.seek(os.path.getsize(broken) // 2)
        stream.write(b"\0\0\0\0")
    monkeypatch.setattr(yolox_module, "shipped_model_path", lambda: str(broken))
    with pytest.raises(ValueError, match="sha256"):
        YoloxSegmenter()
    with pytest.raises(FileNotFoundError, match="data/models/yolox_nano"):
        YoloxSegmenter(model_path=str(tmp_path / "none.onnx"))


@pytest.mark.parametrize(
    "params",
    [
        dict(score_threshold=1.0),
        dict(nms_threshold=-1),
        dict(model_selection=3),
        dict(num_threads=-1),
    ],
)
def test_yolox_rejects_bad_parameters(params):
    with pytest.raises(ValueError, match=next(iter(params))):
        make_segmenter("yolox", **params)


def test_live_score_threshold(yolox, rgbd_frames):
    before = len(yolox.detect(rgbd_frames[1].rgb))
    assert yolox.set_score_threshold(0.8)
    try:
        assert 1 <= len(yolox.detect(rgbd_frames[1].rgb)) < before
    finally:
        yolox.set_score_threshold(0.3)
