"""The shipped perception backends and target metric: one source for perception_node's table and
the offline tools that judge it (evaluate_following, evaluate_reid, evaluate_detection,
benchmark_perception), so that a tool run with its defaults measures what a robot runs.

Chosen by measurement on real people (docs/MODELS.md): YOLOX-nano boxes with selfie masks, the
Open Model Zoo person-reidentification-retail-0287 embeddings and the cosine target metric. The
paper's metric throws most of a Re-ID network's cross-view knowledge away; MobileNetV2 ImageNet
features are not trained to tell people apart.
"""
SEGMENTER = "yolox"
EXTRACTOR = "openvino"
METRIC = "cosine"
