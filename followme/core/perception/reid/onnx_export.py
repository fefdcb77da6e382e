"""Export a torch Re-ID network to an in-memory ONNX model, for onnxruntime on the CPU.

MobileNetV2 runs about 3x faster in onnxruntime than in eager torch on a 2-core CPU (measured:
1 crop 19.3 -> 3.8 ms, 10 crops 99 -> 35 ms, features within 5e-6), so the torch backends export
their network once at start-up (about a second; nothing is written to disk, nothing downloads)
and run it there unless ``runtime`` says otherwise.
"""
import inspect
import io
import warnings
from typing import Tuple

OPSET = 13


def export_onnx(network, input_size: Tuple[int, int]) -> bytes:
    """The serialised ONNX model of ``network`` (eval mode, on the CPU) for NCHW float input of
    ``input_size`` (H, W), with a dynamic batch dimension; the output is the network's features."""
    import torch

    network = network.to("cpu").eval()
    sample = torch.zeros((1, 3) + tuple(int(v) for v in input_size), dtype=torch.float32)
    kwargs = dict(input_names=["input"], output_names=["features"], opset_version=OPSET,
                  dynamic_axes={"input": {0: "batch"}, "features": {0: "batch"}})
    if "dynamo" in inspect.signature(torch.onnx.export).parameters:
        kwargs["dynamo"] = False   # the TorchScript exporter: no onnxscript needed, as on torch 2.4
    buffer = io.BytesIO()
    with torch.no_grad(), warnings.catch_warnings():
        # the tracer's notes on python-side shape checks, the exporter's deprecation
        warnings.simplefilter("ignore")
        torch.onnx.export(network, sample, buffer, **kwargs)
    return buffer.getvalue()
