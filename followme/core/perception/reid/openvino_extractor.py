"""``openvino``: Intel Open Model Zoo person Re-ID networks (OpenVINO IR) on the OpenVINO runtime.

The package ships two of them under ``data/models`` (Apache-2.0, Intel; see PROVENANCE.md there):
``person-reidentification-retail-0287`` (the default: small, 6-8 ms a crop on 2 CPU threads) and
``person-reidentification-retail-0277`` (OSNet-based, more accurate, 2-3x slower). Both take
``[N, 3, 256, 128]`` BGR 0-255 (the normalisation is inside the network) and give a 256-d embedding,
which this backend L2-normalises (Re-ID embeddings are compared by their direction).

Every file is checked at load against the SHA-384 of the Open Model Zoo's own ``model.yml`` kept
beside it (``<model>/model.yml``, ``<model>/<precision>/<model>.xml|.bin``): a changed or truncated
file is a ValueError naming it. The IR's fixed batch of 1 is reshaped to a dynamic batch, so a
frame's crops run in one inference.
"""

import logging
import os
from typing import Dict, Optional

import numpy as np

from followme.core.checks import check_file_digest, check_int
from followme.core.perception.reid.base import FeatureExtractor, check_weights_file, preprocess

log = logging.getLogger(__name__)

DEFAULT_MODEL = "person-reidentification-retail-0287"
SHIPPED_MODELS = ("person-reidentification-retail-0287", "person-reidentification-retail-0277")
INPUT_SIZE = (256, 128)  # (H, W) of every Open Model Zoo person Re-ID network
_BGR_0_255 = dict(mean=(0.0, 0.0, 0.0), std=(1.0 / 255.0,) * 3, bgr=True)  # preprocess -> raw BGR


def shipped_model_path(model: str = DEFAULT_MODEL, precision: str = "FP16") -> str:
    """The .xml of a model shipped in the package's ``data/models`` (share path)."""
    from followme.package_data import share_path

    return share_path("data", "models", model, precision, f"{model}.xml")


def upstream_checksums(xml_path: str) -> Optional[Dict[str, str]]:
    """``{file path: sha384}`` from the ``model.yml`` two folders above ``xml_path`` (the Open Model
    Zoo layout), None when there is none; ValueError when it cannot be read."""
    model_dir = os.path.dirname(os.path.dirname(os.path.abspath(xml_path)))
    manifest = os.path.join(model_dir, "model.yml")
    if not os.path.isfile(manifest):
        return None
    import yaml

    try:
        with open(manifest) as stream:
            files = yaml.safe_load(stream)["files"]
        return {
            os.path.join(model_dir, *f["name"].split("/")): str(f["checksum"]).lower()
            for f in files
        }
    except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise ValueError(f"cannot read the model manifest {manifest}: {exc}") from exc


def verify_files(xml_path: str) -> bool:
    """Check the .xml and its .bin against ``model.yml``'s SHA-384 (ValueError on a mismatch or a
    file the manifest does not list); False (nothing checked) without a manifest."""
    checksums = upstream_checksums(xml_path)
    if checksums is None:
        return False
    for path in (xml_path, os.path.splitext(xml_path)[0] + ".bin"):
        path = os.path.abspath(path)
        expected = checksums.get(path)
        if expected is None:
            raise ValueError(f"{path} is not listed in its model.yml: not an Open Model Zoo file")
        check_file_digest(path, expected, "sha384", "model.yml says otherwise: restore the file "
                          "from the package")
    return True


class OpenVinoExtractor(FeatureExtractor):
    """An Open Model Zoo person Re-ID IR on the OpenVINO CPU plugin; L2-normalised ``[N, 256]``.

    ``model``: one of :data:`SHIPPED_MODELS` (default 0287); ``precision``: its IR folder ("FP16");
    ``weights``: another IR's .xml instead (its .bin beside it; checked against a ``model.yml`` two
    folders up when there is one); ``num_threads``: inference threads (None: OpenVINO's choice).
    Profiles name the model (``name`` = ``openvino:<model>``), so a profile calibrated with one
    network is refused by another.
    """

    name = "openvino"

    def __init__(
        self,
        model: str = DEFAULT_MODEL,
        precision: str = "FP16",
        weights: Optional[str] = None,
        num_threads: Optional[int] = None,
    ):
        try:
            import openvino as ov
        except ImportError as exc:
            raise ValueError(
                "the openvino extractor needs the OpenVINO runtime: pip install openvino "
                "(the version pinned in requirements.txt)"
            ) from exc
        if weights is None:
            if model not in SHIPPED_MODELS:
                raise ValueError(
                    f"model must be one of {', '.join(SHIPPED_MODELS)} (or give weights: "
                    f"an IR .xml), got {model!r}"
                )
            if precision not in ("FP16", "FP32"):
                raise ValueError(f"precision must be FP16 or FP32, got {precision!r}")
            weights = shipped_model_path(model, precision)
        path = check_weights_file(
            weights,
            "The package ships data/models/<model>/FP16/<model>.xml; "
            "other Open Model Zoo IRs come with omz_downloader.",
        )
        checked = verify_files(path)
        if not checked:
            log.warning("openvino: no model.yml beside %s: its checksum is not checked", path)
        core = ov.Core()
        config = {}
        if num_threads is not None:
            config["INFERENCE_NUM_THREADS"] = check_int(
                "num_threads (>= 1 or None)", num_threads, low=1
            )
        try:
            network = core.read_model(path)
            if len(network.inputs) != 1 or len(network.input(0).get_partial_shape()) != 4:
                raise ValueError(
                    f"want one NCHW input, got {[x.get_partial_shape() for x in network.inputs]}"
                )
            network.reshape({network.input(0): ov.PartialShape([-1, 3, *INPUT_SIZE])})
            self.compiled = core.compile_model(network, "CPU", config)
        except (RuntimeError, ValueError) as exc:  # OpenVINO raises RuntimeError for a bad IR
            raise ValueError(f"cannot load OpenVINO model {path!r}: {exc}") from exc
        self.path = path
        self.name = f"openvino:{os.path.splitext(os.path.basename(path))[0]}"
        self.input_size = INPUT_SIZE
        self._output = self.compiled.output(0)
        self.dim = int(self._run(np.zeros((1, 3) + INPUT_SIZE, np.float32)).shape[1])
        log.info(
            "openvino: %s, %d-d features, input %dx%d BGR 0-255, checksum %s",
            path,
            self.dim,
            *INPUT_SIZE,
            "verified" if checked else "not checked",
        )

    def _run(self, batch: np.ndarray) -> np.ndarray:
        return np.asarray(self.compiled(batch)[self._output]).reshape(len(batch), -1)

    def _extract(self, crops):
        features = self._run(preprocess(crops, self.input_size, **_BGR_0_255)).astype(np.float32)
        norms = np.linalg.norm(features, axis=1, keepdims=True)
        return features / np.maximum(norms, np.float32(1e-12))
