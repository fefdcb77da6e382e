"""``onnx``: any exported Re-ID network (OSNet, FastReID, ...) run by onnxruntime."""
import logging
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from followme.core.checks import check_int
from followme.core.perception.reid.base import (
    IMAGENET_MEAN,
    IMAGENET_STD,
    FeatureExtractor,
    check_input_size,
    check_normalisation,
    check_weights_file,
    preprocess,
)

log = logging.getLogger(__name__)


class OnnxExtractor(FeatureExtractor):
    """Any exported Re-ID model (NCHW float input) run by onnxruntime; output flattened to
    ``[N, D]``.

    ``weights``: the .onnx file (or a serialised model as ``bytes``); ``input_size`` (H, W),
    default the model's static size; ``mean`` / ``std`` on [0, 1] pixels; ``bgr``: feed BGR
    instead of RGB; ``output_name`` (default the first output); ``device`` 'cpu' | 'cuda' |
    'auto' (CUDA provider when onnxruntime has it); ``num_threads``: intra-op threads. D is read
    from the model. A model exported with a fixed batch size is fed in chunks of that size (the
    last one zero-padded).
    """

    name = "onnx"

    def __init__(self, weights: Union[str, bytes, None] = None,
                 input_size: Optional[Tuple[int, int]] = None,
                 mean: Sequence[float] = IMAGENET_MEAN, std: Sequence[float] = IMAGENET_STD,
                 bgr: bool = False, output_name: Optional[str] = None, device: str = "auto",
                 num_threads: Optional[int] = None):
        import onnxruntime as ort

        if isinstance(weights, bytes):
            path = "<in-memory model>"
        else:
            path = check_weights_file(weights, "Export one yourself, e.g. OSNet from torchreid "
                                      "(torchreid.utils.FeatureExtractor(...).model -> "
                                      "torch.onnx.export) or FastReID's "
                                      "tools/deploy/onnx_export.py.")
        options = ort.SessionOptions()
        if num_threads is not None:
            num_threads = check_int("num_threads (>= 1 or None)", num_threads, low=1)
            options.intra_op_num_threads = num_threads
        if device not in ("cpu", "cuda", "auto"):
            raise ValueError(f"device must be 'cpu', 'cuda' or 'auto', got {device!r}")
        available = ort.get_available_providers()
        if device == "cuda" and "CUDAExecutionProvider" not in available:
            raise ValueError("device 'cuda' requested but onnxruntime has no CUDAExecutionProvider")
        providers = ["CPUExecutionProvider"]
        if device != "cpu" and "CUDAExecutionProvider" in available:
            providers.insert(0, "CUDAExecutionProvider")
        try:
            self.session = ort.InferenceSession(weights if isinstance(weights, bytes) else path,
                                                options, providers=providers)
        except Exception as exc:  # onnxruntime raises its own exception types
            raise ValueError(f"cannot load ONNX model {path!r}: {exc}") from exc
        model_input = self.session.get_inputs()[0]
        if len(model_input.shape) != 4:
            raise ValueError(f"{path!r}: input {model_input.name!r} must be NCHW, "
                             f"has shape {model_input.shape}")
        self.input_name = model_input.name
        static_hw = tuple(model_input.shape[2:])
        if input_size is None:
            if not all(isinstance(v, int) for v in static_hw):
                raise ValueError(f"{path!r} has a dynamic input size {static_hw}: "
                                 "give input_size (H, W)")
            input_size = static_hw
        self.input_size = check_input_size(input_size)
        if all(isinstance(v, int) for v in static_hw) and static_hw != self.input_size:
            raise ValueError(f"input_size {self.input_size} differs from the model's fixed "
                             f"{static_hw}")
        outputs = [o.name for o in self.session.get_outputs()]
        if output_name is not None and output_name not in outputs:
            raise ValueError(f"output_name {output_name!r} is not an output of {path!r} "
                             f"(it has {outputs})")
        self.output_name = output_name or outputs[0]
        self.mean = check_normalisation("mean", mean)
        self.std = check_normalisation("std", std)
        self.bgr = bool(bgr)
        batch = model_input.shape[0]
        self.fixed_batch = batch if isinstance(batch, int) else None
        if self.fixed_batch is not None:
            log.info("onnx: %s has a fixed batch size of %d; crops run in chunks of that size",
                     path, self.fixed_batch)
        probe = np.zeros((self.fixed_batch or 1, 3) + self.input_size, dtype=np.float32)
        self.dim = int(np.prod(self._run(probe).shape[1:]))
        log.info("onnx: %s, output %r, %d-d features, input %dx%d (HxW), providers %s", path,
                 self.output_name, self.dim, *self.input_size, self.session.get_providers())

    def _run(self, batch: np.ndarray) -> np.ndarray:
        return self.session.run([self.output_name], {self.input_name: batch})[0]

    def _extract(self, crops):
        batch = preprocess(crops, self.input_size, self.mean, self.std, self.bgr)
        if self.fixed_batch is None:
            return self._run(batch).reshape(len(crops), -1)
        size = self.fixed_batch
        chunks = []
        for start in range(0, len(batch), size):
            chunk = batch[start:start + size]
            padded = np.concatenate([chunk, np.zeros((size - len(chunk),) + chunk.shape[1:],
                                                     np.float32)])
            chunks.append(self._run(padded).reshape(size, -1)[:len(chunk)])
        return np.concatenate(chunks)
