"""followme.core.perception.pipeline (the per-frame stages), the perception benchmark's plumbing."""
import json
import os

import cv2
import numpy as np
import pytest

from followme.core.perception.camera import PinholeCamera
from followme.core.perception.debug_view import OTHER_RGB, TARGET_RGB, UNKNOWN_RGB, debug_image
from followme.core.perception.pipeline import STAGES, Frame, PerceptionPipeline
from followme.core.perception.reid.base import FeatureExtractor
from followme.core.perception.segmentation.base import PersonInstance, Segmenter
from followme.core.target.model import TargetModel
from followme.tools import perception_benchmark

CAM = PinholeCamera(fx=100.0, fy=100.0, cx=80.0, cy=60.0, width=160, height=120)


class FixedSegmenter(Segmenter):
    """Returns the same persons for every image."""

    name = "fixed"

    def __init__(self, persons):
        self.persons = persons

    def segment(self, rgb):
        return list(self.persons)


class MeanColourExtractor(FeatureExtractor):
    """Feature = mean RGB / 255 of the crop's non-black (masked-in) pixels; counts its calls."""

    name = "mean_colour"
    dim = 3

    def __init__(self):
        self.calls = []

    def _extract(self, crops):
        self.calls.append(len(crops))
        return np.stack([c.reshape(-1, 3)[c.reshape(-1, 3).any(axis=1)].mean(axis=0) / 255.0
                         for c in crops])


def block(x0, x1, y0=20, y1=100, shape=(120, 160)):
    mask = np.zeros(shape, bool)
    mask[y0:y1, x0:x1] = True
    return PersonInstance(mask=mask, box=(float(x0), float(y0), float(x1), float(y1)), score=0.9)


@pytest.fixture
def scene():
    """A red person at 2 m (x 20-50) and a blue one at 4 m (x 100-130), depth NaN elsewhere."""
    rgb = np.zeros((120, 160, 3), np.uint8)
    depth = np.full((120, 160), np.nan, np.float32)
    rgb[20:100, 20:50] = (200, 10, 10)
    depth[20:100, 20:50] = 2.0
    rgb[20:100, 100:130] = (10, 10, 200)
    depth[20:100, 100:130] = 4.0
    return rgb, depth, [block(20, 50), block(100, 130)]


def red_target_model():
    rng = np.random.default_rng(0)
    features = np.array([200, 10, 10]) / 255.0 + rng.normal(0, 0.01, (12, 3))
    return TargetModel.calibrate(features, extractor=MeanColourExtractor.name)


def test_process_runs_every_stage_and_finds_the_target(scene):
    rgb, depth, persons = scene
    extractor = MeanColourExtractor()
    model = red_target_model()
    pipeline = PerceptionPipeline(FixedSegmenter(persons), extractor, model, erode_px=1,
                                  min_points=10)
    result = pipeline.process(Frame(rgb, depth, CAM, stamp=12.5))
    assert result.stamp == 12.5
    assert extractor.calls == [2]                      # one batched forward per frame
    assert result.target_index == 0 and result.target is result.persons[0]
    np.testing.assert_allclose(result.persons[0].feature, [200 / 255, 10 / 255, 10 / 255],
                               atol=1e-6)
    expected = model.distance(np.stack([p.feature for p in result.persons]))
    assert [p.distance for p in result.persons] == pytest.approx(list(expected))
    assert result.identification.distances == pytest.approx(expected)
    # eroded by 1 px: columns 21..48, rows 21..98 -> median pixel (34.5, 59.5) at 2 m
    np.testing.assert_allclose(result.persons[0].centroid_camera,
                               [(34.5 - 80) * 0.02, (59.5 - 60) * 0.02, 2.0])
    assert result.persons[1].centroid_camera[2] == pytest.approx(4.0)
    assert set(result.stage_ms) == set(STAGES) and all(v >= 0 for v in result.stage_ms.values())


def test_half_resolution_depth_and_target_only_localisation(scene):
    rgb, depth, persons = scene
    half = cv2.resize(depth, (80, 60), interpolation=cv2.INTER_NEAREST)
    pipeline = PerceptionPipeline(FixedSegmenter(persons), MeanColourExtractor(),
                                  red_target_model(), localise_all=False, erode_px=0,
                                  min_points=10)
    result = pipeline.process(Frame(rgb, half, CAM, stamp=1.0))
    assert result.persons[1].centroid_camera is None
    full = PerceptionPipeline(FixedSegmenter(persons), MeanColourExtractor(), erode_px=0,
                              min_points=10).process(Frame(rgb, depth, CAM, stamp=1.0))
    np.testing.assert_allclose(result.persons[0].centroid_camera, full.persons[0].centroid_camera,
                               atol=0.02)


def test_without_a_model_no_one_is_the_target_but_everyone_is_localised(scene):
    rgb, depth, persons = scene
    result = PerceptionPipeline(FixedSegmenter(persons), MeanColourExtractor(),
                                min_points=10).process(Frame(rgb, depth, CAM, stamp=0.0))
    assert result.target_index is None and result.identification is None and result.target is None
    assert all(p.distance is None and p.centroid_camera is not None for p in result.persons)


def test_a_person_without_depth_is_kept_without_a_centroid(scene):
    rgb, depth, persons = scene
    depth[:, 100:130] = np.nan
    result = PerceptionPipeline(FixedSegmenter(persons), MeanColourExtractor(), red_target_model(),
                                min_points=10).process(Frame(rgb, depth, CAM, stamp=0.0))
    assert len(result.persons) == 2 and result.persons[1].centroid_camera is None


def test_an_empty_frame_skips_re_id(scene):
    rgb, depth, _ = scene
    extractor = MeanColourExtractor()
    result = PerceptionPipeline(FixedSegmenter([]), extractor, red_target_model()).process(
        Frame(rgb, depth, CAM, stamp=3.0))
    assert result.persons == [] and result.target_index is None and extractor.calls == []
    assert set(result.stage_ms) == set(STAGES)


def test_bad_arguments_raise_naming_them(scene):
    rgb, depth, persons = scene
    with pytest.raises(ValueError, match="method"):
        PerceptionPipeline(FixedSegmenter(persons), MeanColourExtractor(), centroid_method="mean")
    with pytest.raises(ValueError, match="extractor"):
        PerceptionPipeline(FixedSegmenter(persons), object())
    pipeline = PerceptionPipeline(FixedSegmenter(persons), MeanColourExtractor())
    with pytest.raises(ValueError, match="frame"):
        pipeline.process((rgb, depth, CAM, 0.0))
    with pytest.raises(ValueError, match="stamp"):
        pipeline.process(Frame(rgb, depth, CAM, stamp=float("nan")))


def test_top_up_segmenter_always_gives_n_persons():
    truth = [block(20, 50), block(100, 130)]
    false_positive = PersonInstance(block(60, 90).mask, (60.0, 20.0, 90.0, 100.0), 0.95)
    hit = PersonInstance(truth[0].mask, (21.0, 20.0, 50.0, 100.0), 0.8)
    topup = perception_benchmark.TopUpSegmenter(FixedSegmenter([hit, false_positive]))
    topup.truth = truth
    assert topup.segment(None) == [false_positive, hit]
    assert (topup.detected, topup.matched) == (2, 1)
    topup.inner = FixedSegmenter([hit])
    out = topup.segment(None)
    assert out[0] is hit and out[1] is truth[1] and (topup.detected, topup.matched) == (1, 1)
    topup.inner = FixedSegmenter([])
    assert topup.segment(None) == truth and topup.detected == 0


@pytest.mark.torch
def test_benchmark_main_prints_one_json_list(tmp_path, capsys):
    # a MOT17-style folder: one 960x720 image, two pedestrians far apart
    seq = tmp_path / "MOT17-XX" / "img1"
    os.makedirs(seq)
    os.makedirs(tmp_path / "MOT17-XX" / "gt")
    image = np.random.default_rng(0).integers(0, 255, (720, 960, 3), dtype=np.uint8)
    cv2.imwrite(str(seq / "000001.jpg"), image)
    (tmp_path / "MOT17-XX" / "gt" / "gt.txt").write_text(
        "1,1,20,100,80,300,1,1,1.0\n1,2,700,100,80,300,1,1,1.0\n1,3,400,50,30,60,0,7,1.0\n")
    argv = ["--data", str(tmp_path), "--counts", "1", "2", "--repeats", "1", "--scenes", "1",
            "--no-bags", "--json"]
    assert perception_benchmark.main(argv, segmenter=FixedSegmenter([]),
                                     extractor=MeanColourExtractor()) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["persons"] for r in rows] == [1, 2]
    for row in rows:
        assert row["hz"] > 0 and row["detected"] == 0 and row["frames"] == 1
        assert {"segmentation", "reid", "localisation"} <= set(row["stages_ms"])


@pytest.mark.torch
def test_benchmark_without_any_data_runs_on_the_simulators_crowds(tmp_path, monkeypatch, capsys):
    """A clone with nothing beside it: no --data and no fetched set -> rendered
    crowds of N people."""
    monkeypatch.setenv("FOLLOWME_DATA", str(tmp_path / "no-data-here"))
    argv = ["--counts", "1", "5", "--repeats", "1", "--scenes", "1", "--no-bags", "--json"]
    assert perception_benchmark.main(argv, segmenter=FixedSegmenter([]),
                                     extractor=MeanColourExtractor()) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["persons"], r["frames"], r["data"]) for r in rows] == [(1, 1, "sim"), (5, 1, "sim")]
    assert all(r["reid_calls"] >= 0 for r in rows)


def test_the_simulators_crowds_show_exactly_n_people():
    from followme.tools.sim_scenes import crowd_frames
    for count in (1, 2, 10):
        (name, rgb, depth, masks), = crowd_frames(count, 1)
        assert rgb.shape == (480, 640, 3) and depth.shape == (480, 640) and len(masks) == count
        assert all(np.nanmin(depth[m]) > 2.0 for m in masks)  # everyone stands >= 2.5 m away
        assert np.sum(masks, axis=0).max() == 1               # one person per pixel


def test_ground_truth_instance_ids_reach_the_segmenter(scene):
    from followme.core.perception.segmentation.ground_truth import GroundTruthSegmenter

    rgb, depth, _ = scene
    ids = np.zeros((120, 160), np.uint16)
    ids[20:100, 20:50] = 3
    ids[20:100, 100:130] = 7
    pipeline = PerceptionPipeline(GroundTruthSegmenter(), MeanColourExtractor())
    result = pipeline.process(Frame(rgb, depth, CAM, 1.0, instance_ids=ids))
    assert len(result.persons) == 2
    depths = sorted(float(p.centroid_camera[2]) for p in result.persons)
    assert depths == pytest.approx([2.0, 4.0])
    with pytest.raises(ValueError, match="instance_ids"):
        pipeline.process(Frame(rgb, depth, CAM, 1.0))


def test_debug_image_colours_the_target_green_and_the_others_red(scene):
    rgb, depth, persons = scene
    pipeline = PerceptionPipeline(FixedSegmenter(persons), MeanColourExtractor(),
                                  red_target_model(), erode_px=1, min_points=10)
    result = pipeline.process(Frame(rgb, depth, CAM, stamp=1.0))
    image = debug_image(rgb, result, threshold=0.5, mask_alpha=1.0)
    assert image.shape == rgb.shape and image.dtype == np.uint8 and image is not rgb
    assert rgb[60, 35].tolist() == [200, 10, 10]                    # the input is not drawn on
    assert image[60, 35].tolist() == list(TARGET_RGB)               # inside the target's mask
    assert image[60, 115].tolist() == list(OTHER_RGB)               # the rejected person
    assert image[20, 20].tolist() == list(TARGET_RGB)               # the target's box outline
    assert image[5, 80].tolist() == [0, 0, 0]                       # background untouched
    unidentified = PerceptionPipeline(FixedSegmenter(persons), MeanColourExtractor()).process(
        Frame(rgb, depth, CAM, stamp=1.0))
    assert debug_image(rgb, unidentified, mask_alpha=1.0)[60, 35].tolist() == list(UNKNOWN_RGB)
    with pytest.raises(ValueError, match="mask_alpha"):
        debug_image(rgb, result, mask_alpha=1.5)
