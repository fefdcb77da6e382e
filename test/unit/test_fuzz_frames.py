"""Fuzzing the perception core's inputs: colour frames, depth, intrinsics, backend parameters.

Property of every test: the function under test gives a valid result or raises a ValueError-family
error (for a backend's configuration: ValueError or OSError, what node_start turns into one FATAL
line) -- never another exception, and never a crash of the process (an 80x60 frame crashed
OpenCV's HOG with SIGSEGV, issue 18). Real backends, no stand-ins: hog_selfie (OpenCV HOG +
MediaPipe), ground_truth, the shipped MobileNetV2 Re-ID network. Derandomized and modest so that
CI is fast and repeatable (hypothesis picks the same examples on every run).
"""
import inspect
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from followme.core.perception.camera import PinholeCamera, depth_to_metres, masked_centroid
from followme.core.perception.pipeline import Frame, FrameResult, PerceptionPipeline
from followme.core.perception.reid import EXTRACTORS, make_extractor
from followme.core.perception.reid.base import masked_crop
from followme.core.perception.reid.torch_extractors import (
    MobileNetV2ImageNetExtractor,
    ResNet50IbnExtractor,
)
from followme.core.perception.segmentation import BACKENDS, make_segmenter
from followme.core.perception.segmentation.ground_truth import GroundTruthSegmenter
from followme.core.perception.segmentation.hog_selfie import HogSelfieSegmenter
from followme.core.perception.segmentation.yolo_onnx import letterbox


def fuzz(examples):
    """The suite's settings: ``examples`` per test,
    no deadline (CI machines are slow), repeatable."""
    return settings(max_examples=examples, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


#: the extractors that need torch (marked `torch`: optional on the robot's Python 3.8)
TORCH_EXTRACTORS = {MobileNetV2ImageNetExtractor.name, ResNet50IbnExtractor.name}
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
DTYPES = st.sampled_from([np.uint8, np.uint16, np.int16, np.int32, np.float32, np.float64,
                          np.bool_])
#: numbers and containers a YAML ``*_params`` dict may hold
PARAM_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-5, 700), ANY_FLOAT, st.text(max_size=4),
    st.lists(st.one_of(st.integers(-2, 700), st.floats(), st.text(max_size=2)), max_size=4),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2))


def images(max_side=12):
    """Arrays that may or may not be images: any dtype, 0-4 dimensions, sides 0..max_side."""
    return hnp.arrays(DTYPES, hnp.array_shapes(min_dims=0, max_dims=4, min_side=0,
                                               max_side=max_side))


def colour_frames():
    """HxWx3 uint8 frames of any size up to 320 x 240 (constant grey plus a few drawn pixels),
    and the odd non-frame."""
    sizes = st.tuples(st.integers(0, 240), st.integers(0, 320), st.sampled_from([3, 3, 3, 1, 4]))
    frames = sizes.map(lambda shape: np.full(shape, 114, np.uint8))
    return st.one_of(frames, images())


@pytest.fixture(scope="module")
def hog():
    with HogSelfieSegmenter() as segmenter:
        yield segmenter


@pytest.fixture(scope="module")
def extractor():
    return make_extractor("mobilenetv2_imagenet", num_threads=1)


@fuzz(60)
@given(rgb=colour_frames())
def test_hog_selfie_takes_any_array(hog, rgb):
    try:
        persons = hog.segment(rgb)
    except ValueError:
        return
    assert rgb.dtype == np.uint8 and rgb.ndim == 3 and rgb.shape[2] == 3
    for person in persons:
        assert person.mask.shape == rgb.shape[:2] and 0.0 <= person.score <= 1.0


_SEGMENTERS = {}


def _hog_with(working_width, border):
    key = (working_width, border)
    if key not in _SEGMENTERS:
        _SEGMENTERS[key] = HogSelfieSegmenter(working_width=working_width, border=border)
    return _SEGMENTERS[key]


@fuzz(60)
@given(width=st.integers(1, 140), height=st.integers(1, 140),
       border=st.sampled_from([0.0, 0.25, 1.0]),
       working_width=st.sampled_from([64, 96, 320]), stride=st.sampled_from([4, 8]))
def test_hog_selfie_small_frames_are_refused_before_opencv_sees_them(width, height, border,
                                                                     working_width, stride):
    """The size check is exact: every frame it lets through runs in the real HOG (in this process: a
    crash would end the test run), every one it refuses says why."""
    segmenter = _hog_with(working_width, border)
    segmenter.win_stride = stride
    rgb = np.full((height, width, 3), 114, np.uint8)
    try:
        segmenter.check_size(rgb)
    except ValueError as exc:
        assert "too small for hog_selfie" in str(exc)
        return
    (w, h), pad_y, pad_x = segmenter.working_size(width, height)
    assert w + 2 * pad_x >= 48 and h + 2 * pad_y >= 112
    assert segmenter.detect(rgb) == []


def test_hog_selfie_sizes_of_issue_18(hog):
    for width, height in ((80, 60), (96, 72), (1, 1), (2000, 100)):
        with pytest.raises(ValueError, match="too small for hog_selfie"):
            hog.segment(np.zeros((height, width, 3), np.uint8))
    assert hog.segment(np.full((480, 640, 3), 114, np.uint8)) == []


@fuzz(100)
@given(rgb=st.tuples(st.integers(1, 3000),
                     st.integers(1, 3000)).map(lambda hw: np.zeros((*hw, 3), np.uint8)),
       size=st.tuples(st.sampled_from([32, 64, 640]), st.sampled_from([32, 64, 640])))
def test_letterbox_any_aspect_ratio(rgb, size):
    try:
        image, ratio, (left, top) = letterbox(rgb, size)
    except ValueError as exc:
        assert "aspect ratio" in str(exc)
        return
    assert image.shape == (size[0], size[1], 3) and ratio > 0 and left >= 0 and top >= 0


@fuzz(200)
@given(rgb=hnp.arrays(np.uint8, st.tuples(st.integers(1, 20), st.integers(1, 20), st.just(3))),
       ids=images(max_side=20).filter(lambda a: a.size <= 2000))
def test_ground_truth_takes_any_instance_image(rgb, ids):
    try:
        persons = GroundTruthSegmenter().segment(rgb, instance_ids=ids)
    except ValueError:
        return
    assert all(p.mask.shape == rgb.shape[:2] and p.mask.any() for p in persons)


@fuzz(200)
@given(raw=images(max_side=12),
       encoding=st.sampled_from(["16UC1", "mono16", "32FC1", "rgb8", "8UC1", ""]))
def test_depth_images(raw, encoding):
    try:
        metres = depth_to_metres(raw, encoding)
    except ValueError:
        return
    assert metres.dtype == np.float32 and metres.shape == raw.shape
    valid = metres[np.isfinite(metres)]
    assert np.all(valid > 0) and not np.isinf(metres).any()


CAMERA = PinholeCamera(100.0, 100.0, 5.0, 5.0, 10, 10)


@fuzz(200)
@given(depth=hnp.arrays(st.sampled_from([np.float32, np.float64, np.uint16]),
                        st.tuples(st.integers(0, 12), st.integers(0, 12))),
       mask=hnp.arrays(st.sampled_from([np.bool_, np.uint8]),
                       hnp.array_shapes(min_dims=1, max_dims=3, max_side=12)),
       erode=st.integers(-1, 4), method=st.sampled_from(["median", "trimmed_mean", "mean"]))
def test_masked_centroid(depth, mask, erode, method):
    """Empty depth or mask images reached cv2.resize (cv2.error) before issue 18."""
    try:
        centroid = masked_centroid(depth, mask, CAMERA, erode_px=erode, method=method, min_points=1)
    except ValueError:
        return
    assert centroid is None or (centroid.shape == (3,) and np.all(np.isfinite(centroid)))


@fuzz(300)
@given(K=st.lists(ANY_FLOAT, max_size=12),
       width=st.one_of(st.integers(-3, 5000), ANY_FLOAT, st.none()),
       height=st.one_of(st.integers(-3, 5000), ANY_FLOAT))
def test_intrinsics(K, width, height):
    try:
        camera = PinholeCamera.from_intrinsics(K, width, height)
        scaled = camera.scaled(max(1, camera.width // 3), max(1, camera.height // 2))
    except ValueError:
        return
    for c in (camera, scaled):
        assert c.fx > 0 and c.fy > 0 and math.isfinite(c.fx * c.fy * c.cx * c.cy) and c.width >= 1


@fuzz(150)
@given(rgb=hnp.arrays(np.uint8, st.tuples(st.integers(1, 20), st.integers(1, 20), st.just(3))),
       box=st.lists(ANY_FLOAT, max_size=5))
def test_masked_crops(rgb, box):
    try:
        crop = masked_crop(rgb, np.ones(rgb.shape[:2], bool), box)
    except ValueError:
        return
    assert crop.ndim == 3 and crop.shape[0] >= 1 and crop.shape[1] >= 1


@pytest.mark.torch
@fuzz(25)
@given(data=st.data())
def test_the_pipeline_on_generated_frames(extractor, data):
    """ground_truth + the real MobileNetV2 network on frames whose parts need not agree."""
    h, w = data.draw(st.integers(1, 40)), data.draw(st.integers(1, 40))
    rgb = data.draw(hnp.arrays(np.uint8, (h, w, 3)))
    depth = data.draw(hnp.arrays(np.float32, st.tuples(st.integers(1, 40), st.integers(1, 40)),
                                 elements=st.floats(-1, 20, width=32) | st.just(np.nan)))
    ids = data.draw(hnp.arrays(np.uint16, st.tuples(st.integers(1, 40), st.integers(1, 40)),
                               elements=st.integers(0, 3)))
    camera = PinholeCamera(data.draw(st.floats(1, 1e4)), data.draw(st.floats(1, 1e4)), 0.0, 0.0,
                           w, h)
    stamp = data.draw(st.one_of(st.floats(0, 2e9), st.just(math.nan)))
    pipeline = PerceptionPipeline(GroundTruthSegmenter(), extractor, None, min_points=1)
    try:
        result = pipeline.process(Frame(rgb, depth, camera, stamp, instance_ids=ids))
    except ValueError:
        return
    assert isinstance(result, FrameResult) and result.target_index is None
    for person in result.persons:
        assert person.feature.shape == (extractor.dim,) and np.all(np.isfinite(person.feature))
        assert person.centroid_camera is None or np.all(np.isfinite(person.centroid_camera))


def _keywords(factory):
    return sorted(inspect.signature(factory).parameters) + ["no_such_parameter"]


@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_segmenter_parameters(name):
    """Issue 18 #8: unknown keys, wrong types and a missing model_path gave a TypeError (exit 1)."""
    @fuzz(60)
    @given(params=st.dictionaries(st.sampled_from(_keywords(BACKENDS[name])), PARAM_VALUES,
                                  max_size=3))
    def check(params):
        try:
            make_segmenter(name, **params).close()
        except (ValueError, OSError):
            pass
    check()


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=[pytest.mark.torch] if n in TORCH_EXTRACTORS else [])
    for n in sorted(EXTRACTORS)])
def test_extractor_parameters(name):
    @fuzz(25)
    @given(params=st.dictionaries(st.sampled_from(_keywords(EXTRACTORS[name])), PARAM_VALUES,
                                  max_size=2))
    def check(params):
        try:
            make_extractor(name, **params)
        except (ValueError, OSError):
            pass
    check()


@pytest.mark.torch
def test_a_missing_model_path_and_an_unknown_key_name_the_problem():
    with pytest.raises(FileNotFoundError, match="model_path: no ONNX model at None"):
        make_segmenter("yolo_onnx")
    with pytest.raises(ValueError, match="unknown parameter 'working_widht'; valid: working_width"):
        make_segmenter("hog_selfie", working_widht=320)
    with pytest.raises(ValueError, match="ignore_ids must be a list"):
        make_segmenter("ground_truth", ignore_ids=5)
    with pytest.raises(ValueError, match="device must be"):
        make_extractor("mobilenetv2_imagenet", device=["cpu"])
