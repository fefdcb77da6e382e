"""The openvino Re-ID backend with the shipped Open Model Zoo networks on the real RGB-D frames."""

import builtins
import os
import shutil

import numpy as np
import pytest

from followme.core.perception.reid import EXTRACTORS, make_extractor
from followme.core.perception.reid.openvino_extractor import (
    SHIPPED_MODELS,
    OpenVinoExtractor,
    shipped_model_path,
    verify_files,
)

pytest.importorskip("openvino")


@pytest.fixture(scope="module", params=SHIPPED_MODELS)
def extractor(request):
    return OpenVinoExtractor(model=request.param, num_threads=1)


def test_registered_and_shipped_files_pass_their_checksums():
    assert EXTRACTORS["openvino"] is OpenVinoExtractor
    for model in SHIPPED_MODELS:
        assert verify_files(shipped_model_path(model)) is True
    with pytest.raises(ValueError, match="model must be one of"):
        make_extractor("openvino", model="person-reidentification-retail-9999")


def test_embeddings_are_unit_256_d_and_batching_changes_nothing(extractor, rgbd_frames,
                                                               person_crop):
    assert extractor.dim == 256 and extractor.name.startswith(
        "openvino:person-reidentification-retail-"
    )
    crops = [person_crop(f) for f in rgbd_frames[:3]] + [rgbd_frames[0].rgb[60:480, 470:640]]
    batch = extractor.extract(crops)
    assert batch.shape == (4, 256) and batch.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(batch, axis=1), 1.0, atol=1e-5)
    one_by_one = np.vstack([extractor.extract([c]) for c in crops])
    np.testing.assert_allclose(batch, one_by_one, atol=2e-3)
    assert extractor.extract([]).shape == (0, 256)


def test_the_network_gets_bgr_0_255_from_rgb_crops(extractor, rgbd_frames, person_crop):
    import cv2

    crop = person_crop(rgbd_frames[0])
    bgr = cv2.resize(crop, (128, 256), interpolation=cv2.INTER_LINEAR)[..., ::-1]
    raw = extractor.compiled(np.ascontiguousarray(bgr.transpose(2, 0, 1)[None], np.float32))
    raw = np.asarray(raw[extractor.compiled.output(0)]).ravel()
    np.testing.assert_allclose(extractor.extract([crop])[0], raw / np.linalg.norm(raw), atol=1e-4)
    swapped = extractor.extract([np.ascontiguousarray(crop[..., ::-1])])[0]
    assert float(swapped @ extractor.extract([crop])[0]) < 0.999  # the channel order matters


def test_same_person_is_nearer_by_cosine_than_the_background(extractor, rgbd_frames, person_crop):
    people = extractor.extract([person_crop(f) for f in rgbd_frames])
    others = extractor.extract(
        [
            person_crop(rgbd_frames[1], 0, 110),
            rgbd_frames[0].rgb[60:480, 470:640],
            rgbd_frames[3].rgb[0:200, 0:640],
        ]
    )
    same = people @ people.T
    worst_same = same[np.triu_indices(len(people), 1)].min()
    assert worst_same > (people @ others.T).max(), (same, people @ others.T)


def _copy_model(tmp_path, model=SHIPPED_MODELS[0]):
    source = os.path.dirname(os.path.dirname(shipped_model_path(model)))
    target = tmp_path / model
    shutil.copytree(source, target)
    return str(target / "FP16" / f"{model}.xml")


def test_a_changed_bin_is_refused_by_its_checksum(tmp_path):
    xml = _copy_model(tmp_path)
    binary = os.path.splitext(xml)[0] + ".bin"
    data = bytearray(open(binary, "rb").read())
    data[len(data) // 2] ^= 0xFF
    open(binary, "wb").write(bytes(data))
    with pytest.raises(ValueError, match="SHA-384"):
        OpenVinoExtractor(weights=xml)


def test_an_ir_without_manifest_loads_unchecked_and_a_missing_file_says_where(tmp_path, caplog):
    xml = _copy_model(tmp_path)
    os.remove(os.path.join(os.path.dirname(os.path.dirname(xml)), "model.yml"))
    assert OpenVinoExtractor(weights=xml, num_threads=1).dim == 256
    assert "not checked" in caplog.text
    with pytest.raises(FileNotFoundError, match="data/models"):
        OpenVinoExtractor(weights=str(tmp_path / "none.xml"))


def test_without_the_runtime_the_error_names_the_package(monkeypatch):
    real_import = builtins.__import__

    def no_openvino(name, *args, **kwargs):
        if name == "openvino" or name.startswith("openvino."):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_openvino)
    with pytest.raises(ValueError, match="pip install openvino"):
        make_extractor("openvino")
