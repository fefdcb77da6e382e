"""Tests of followme.core.perception.segmentation: hog_selfie on the real RGB-D frames, yolo_onnx
on a tiny ONNX model built here with known outputs, ground_truth on id images, and input
validation."""
import warnings

import numpy as np
import pytest
import torch
from scipy import ndimage

from followme.core.perception.segmentation import make_segmenter
from followme.core.perception.segmentation.base import PersonInstance, mask_box
from followme.core.perception.segmentation.ground_truth import GroundTruthSegmenter
from followme.core.perception.segmentation.hog_selfie import HogSelfieSegmenter
from followme.core.perception.segmentation.yolo_onnx import YoloOnnxSegmenter, letterbox

pytestmark = pytest.mark.torch   # imports torch

torch.set_num_threads(1)

PERSON_RANGE_M = (1.3, 2.3)     # the standing person is 1.5-2.1 m away; margin for the body depth


@pytest.fixture(scope="module")
def hog():
    with HogSelfieSegmenter() as segmenter:
        yield segmenter


def person_blob(depth):
    """The standing person's depth blob: the largest 8-connected set of valid pixels in range."""
    near = np.isfinite(depth) & (depth > PERSON_RANGE_M[0]) & (depth < PERSON_RANGE_M[1])
    labels, count = ndimage.label(near, structure=np.ones((3, 3)))
    assert count > 0
    sizes = ndimage.sum(near, labels, range(1, count + 1))
    return labels == 1 + int(np.argmax(sizes))


def test_hog_selfie_finds_the_standing_person_in_every_real_frame(hog, rgbd_frames):
    assert len(rgbd_frames) == 5
    for frame in rgbd_frames:
        persons = hog.segment(frame.rgb)
        blob = person_blob(frame.depth)
        assert blob.sum() > 5000, frame.name
        valid = np.isfinite(frame.depth)
        best = None
        for person in persons:
            assert person.mask.shape == frame.rgb.shape[:2] and person.mask.dtype == bool
            assert 0.0 <= person.score <= 1.0
            x0, y0, x1, y1 = person.box
            assert 0 <= x0 < x1 <= frame.width and 0 <= y0 < y1 <= frame.height
            coverage = (person.mask & blob).sum() / blob.sum()
            if best is None or coverage > best[0]:
                best = (coverage, person)
        assert best is not None, f"{frame.name}: nobody found"
        for i, a in enumerate(persons):        # no box left lying inside another (a limb window)
            for b in persons[i + 1:]:
                small, large = sorted((a.box, b.box), key=lambda r: (r[2] - r[0]) * (r[3] - r[1]))
                inter = (max(0, min(small[2], large[2]) - max(small[0], large[0]))
                         * max(0, min(small[3], large[3]) - max(small[1], large[1])))
                assert inter < 0.7 * (small[2] - small[0]) * (small[3] - small[1]), frame.name
        coverage, person = best
        # the mask covers most of the person's depth blob ...
        assert coverage >= 0.8, f"{frame.name}: mask covers {coverage:.2f} of the depth blob"
        # ... its valid-depth pixels lie on the person (median depth in range, little background)
        on_depth = person.mask & valid
        assert PERSON_RANGE_M[0] < np.median(frame.depth[on_depth]) < PERSON_RANGE_M[1], frame.name
        assert (on_depth & blob).sum() / on_depth.sum() >= 0.9, frame.name
        # ... and the box holds the blob's centre
        cy, cx = np.argwhere(blob).mean(axis=0)
        x0, y0, x1, y1 = person.box
        assert x0 <= cx < x1 and y0 <= cy < y1, frame.name


def test_hog_selfie_finds_nobody_without_a_person(hog, rgbd_frames):
    blank = np.full((480, 640, 3), 128, np.uint8)
    ramp = np.linspace(0, 255, 640, dtype=np.float64)[None, :, None] * np.ones((480, 1, 3))
    background = rgbd_frames[0].rgb[:160, 400:]          # ceiling, lights and wall: nobody there
    for image in (blank, ramp.astype(np.uint8), np.ascontiguousarray(background)):
        assert hog.segment(image) == []


def test_hog_selfie_boxes_scale_back_from_the_working_resolution(rgbd_frames):
    frame = rgbd_frames[0]
    big = np.ascontiguousarray(np.repeat(np.repeat(frame.rgb, 2, axis=0), 2, axis=1))
    with HogSelfieSegmenter(working_width=320) as segmenter:
        small_boxes = [box for box, _ in segmenter.detect(frame.rgb)]
        big_boxes = [box for box, _ in segmenter.detect(big)]
    assert small_boxes and len(big_boxes) == len(small_boxes)
    # the same 320-px working image, so the boxes double (up to the working image's rounding)
    np.testing.assert_allclose(np.array(big_boxes), 2 * np.array(small_boxes), atol=2.0)


# ---------------------------------------------------------------- yolo_onnx, tiny model
IN_H = IN_W = 128          # model input
IMG_H, IMG_W = 128, 256    # letterbox: ratio 0.5, content 64 rows, 32 grey rows above and below
NM, PROTO = 2, 32          # mask coefficients, prototype size (stride 4)


def _candidates():
    """(cx, cy, w, h, person score, other score, coeff0, coeff1) in letterbox pixels."""
    return np.array([
        [40, 64, 32, 48, 0.90, 0.05, 1, 0],     # A: person, mask = prototype 0
        [41, 65, 32, 48, 0.80, 0.05, 1, 0],     # B: duplicate of A, suppressed by NMS
        [160 / 2, 64, 20, 20, 0.30, 0.95, 0, 1],  # C: another class, filtered
        [20, 100, 16, 16, 0.10, 0.00, 0, 1],    # D: below the confidence threshold
        [96, 64, 24, 40, 0.60, 0.10, 0, 1],     # E: person, mask = prototype 1
    ], dtype=np.float32)


def _prototypes():
    protos = np.full((NM, PROTO, PROTO), -10.0, np.float32)
    protos[0, :, :10] = 10.0      # letterbox x < 40: cuts A's box (x 24..56) at x = 40
    protos[1, 16:, :] = 10.0      # letterbox y >= 64: the lower part of E's box (y 44..84)
    return protos


class _ConstantYolo(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.register_buffer("preds", torch.from_numpy(_candidates().T[None].copy()))
        self.register_buffer("protos", torch.from_numpy(_prototypes()[None].copy()))

    def forward(self, images):
        zero = images.mean() * 0.0          # keeps the input in the graph
        return self.preds + zero, self.protos + zero


@pytest.fixture(scope="module")
def yolo_model(tmp_path_factory):
    path = tmp_path_factory.mktemp("yolo") / "tiny-seg.onnx"
    with warnings.catch_warnings():      # the TorchScript exporter is deprecated, still fine here
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(_ConstantYolo(), torch.zeros(1, 3, IN_H, IN_W), str(path), dynamo=False,
                          input_names=["images"], output_names=["output0", "output1"])
    return str(path)


def test_letterbox_keeps_the_ratio_and_pads_grey():
    image, ratio, pad = letterbox(np.zeros((IMG_H, IMG_W, 3), np.uint8), (IN_H, IN_W))
    assert image.shape == (IN_H, IN_W, 3) and ratio == 0.5 and pad == (0, 32)
    assert (image[:32] == 114).all() and (image[96:] == 114).all() and (image[32:96] == 0).all()


def test_yolo_onnx_decodes_boxes_scores_classes_nms_and_masks(yolo_model):
    with YoloOnnxSegmenter(yolo_model, providers=["CPUExecutionProvider"]) as segmenter:
        assert segmenter.input_size == (IN_H, IN_W)
        persons = segmenter.segment(np.zeros((IMG_H, IMG_W, 3), np.uint8))
    assert [round(p.score, 6) for p in persons] == [0.9, 0.6]
    a, e = persons
    # letterbox undone: x_img = x / 0.5, y_img = (y - 32) / 0.5
    np.testing.assert_allclose(a.box, (48, 16, 112, 112))
    np.testing.assert_allclose(e.box, (168, 24, 216, 104))
    expected_a = np.zeros((IMG_H, IMG_W), bool)
    expected_a[16:112, 48:80] = True           # prototype 0 (x < 40 -> 80) cropped to A's box
    expected_e = np.zeros((IMG_H, IMG_W), bool)
    expected_e[64:104, 168:216] = True         # prototype 1 (y >= 64 -> 64) cropped to E's box
    assert a.mask.shape == (IMG_H, IMG_W) and a.mask.dtype == bool
    np.testing.assert_array_equal(a.mask, expected_a)
    np.testing.assert_array_equal(e.mask, expected_e)


def test_yolo_onnx_class_filter_and_thresholds(yolo_model):
    image = np.zeros((IMG_H, IMG_W, 3), np.uint8)
    with YoloOnnxSegmenter(yolo_model, classes=(1,), providers=["CPUExecutionProvider"]) as other:
        (c,) = other.segment(image)
    assert c.score == pytest.approx(0.95)
    np.testing.assert_allclose(c.box, (140, 44, 180, 84))
    with YoloOnnxSegmenter(yolo_model, conf_threshold=0.05, nms_threshold=0.99,
                           providers=["CPUExecutionProvider"]) as loose:
        scores = [round(p.score, 6) for p in loose.segment(image)]
    assert scores == [0.9, 0.8, 0.6, 0.1]      # B survives a 0.99 NMS, D a 0.05 threshold


def test_yolo_onnx_missing_model_says_how_to_export(tmp_path):
    with pytest.raises(FileNotFoundError, match="yolo export model=yolov8n-seg.pt format=onnx"):
        YoloOnnxSegmenter(str(tmp_path / "missing.onnx"))


def test_yolo_onnx_rejects_an_input_size_the_model_does_not_take(yolo_model):
    with pytest.raises(ValueError, match="input_size"):
        YoloOnnxSegmenter(yolo_model, input_size=640)


# ---------------------------------------------------------------- ground_truth
def test_ground_truth_masks_and_boxes_from_ids():
    ids = np.zeros((6, 8), np.uint16)
    ids[1:3, 2:5] = 7
    ids[4, 0] = 3
    ids[5, 6:8] = 9
    persons = GroundTruthSegmenter(ignore_ids={9}).segment_ids(ids)
    assert [p.box for p in persons] == [(0.0, 4.0, 1.0, 5.0), (2.0, 1.0, 5.0, 3.0)]
    np.testing.assert_array_equal(persons[0].mask, ids == 3)
    np.testing.assert_array_equal(persons[1].mask, ids == 7)
    assert all(p.score == 1.0 for p in persons)
    rgb = np.zeros((6, 8, 3), np.uint8)
    assert len(GroundTruthSegmenter().segment(rgb, instance_ids=ids.astype(np.int32))) == 3
    assert GroundTruthSegmenter().segment_ids(np.zeros((6, 8), np.int64)) == []
    assert mask_box(np.zeros((2, 2), bool)) is None


def test_ground_truth_rejects_bad_id_images():
    rgb = np.zeros((6, 8, 3), np.uint8)
    segmenter = GroundTruthSegmenter()
    with pytest.raises(ValueError, match="instance_ids"):
        segmenter.segment(rgb)
    with pytest.raises(ValueError, match="instance_ids"):
        segmenter.segment(rgb, instance_ids=np.zeros((5, 8), np.uint16))
    with pytest.raises(ValueError, match="instance_ids"):
        segmenter.segment_ids(np.zeros((6, 8), np.float32))


# ---------------------------------------------------------------- validation and factory
BAD_IMAGES = [np.zeros((4, 4), np.uint8), np.zeros((4, 4, 4), np.uint8),
              np.zeros((4, 4, 3), np.float32), np.zeros((0, 4, 3), np.uint8), [[0, 0, 0]]]


@pytest.mark.parametrize("image", BAD_IMAGES, ids=["gray", "rgba", "float", "empty", "list"])
def test_every_backend_rejects_a_bad_image(image, hog, yolo_model):
    with YoloOnnxSegmenter(yolo_model, providers=["CPUExecutionProvider"]) as yolo:
        for segmenter in (hog, yolo):
            with pytest.raises(ValueError, match="rgb"):
                segmenter.segment(image)
    with pytest.raises(ValueError, match="rgb"):
        GroundTruthSegmenter().segment(image, instance_ids=np.zeros((4, 4), np.uint16))


def test_make_segmenter_builds_by_name_and_lists_the_valid_names(yolo_model):
    assert isinstance(make_segmenter("ground_truth", ignore_ids=[1]), GroundTruthSegmenter)
    with make_segmenter("yolo_onnx", model_path=yolo_model) as yolo:
        assert yolo.name == "yolo_onnx"
    with pytest.raises(ValueError, match="ground_truth, hog_selfie, yolo_onnx"):
        make_segmenter("yolact")


@pytest.mark.parametrize("params", [dict(working_width=10), dict(score_threshold=1.5),
                                    dict(win_stride=3), dict(model_selection=2),
                                    dict(mask_threshold=-0.1), dict(working_width=320.5),
                                    dict(border=True), dict(scale=float("nan")),
                                    dict(win_stride=True)])
def test_hog_selfie_rejects_bad_parameters(params):
    name = next(iter(params))
    with pytest.raises(ValueError, match=name):
        HogSelfieSegmenter(**params)


@pytest.mark.parametrize("params, name", [(dict(min_pixels=0), "min_pixels"),
                                          (dict(min_pixels=1.5), "min_pixels"),
                                          (dict(ignore_ids=[1, "two"]), "ignore_ids")])
def test_ground_truth_rejects_bad_parameters(params, name):
    with pytest.raises(ValueError, match=name):
        GroundTruthSegmenter(**params)


def test_person_instance_fields():
    person = PersonInstance(mask=np.ones((2, 2), bool), box=(0.0, 0.0, 2.0, 2.0), score=0.5)
    assert person.box == (0.0, 0.0, 2.0, 2.0) and person.score == 0.5


def test_score_threshold_is_settable_live_where_the_backend_has_one():
    hog = HogSelfieSegmenter()
    try:
        assert hog.score_threshold_value == pytest.approx(0.6)
        assert hog.set_score_threshold(0.8)
        assert hog.score_threshold_value == pytest.approx(0.8)
        assert hog._hit_threshold == pytest.approx(np.log(0.8 / 0.2))
        with pytest.raises(ValueError, match="score_threshold"):
            hog.set_score_threshold(1.5)
    finally:
        hog.close()
    truth = GroundTruthSegmenter()
    assert truth.score_threshold_value is None
    assert truth.set_score_threshold(0.5) is False
