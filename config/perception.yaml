# perception_node: overrides of its parameters, loaded into its private namespace by
# launch/perception.launch (and followme.launch, scenario.launch, the perception rostests).
#
# The defaults, types, limits and meaning of every ~parameter are declared once, in
# followme/ros/perception/node.py (PARAMETERS); this file holds only what a deployment changes.
# The robot runs on those defaults, so there is nothing here. Examples:
#   segmenter: yolo_onnx
#   segmenter_params: {model_path: /path/yolov8n-seg.onnx}
#   extractor: onnx
#   extractor_params: {weights: /path/osnet.onnx, input_size: [256, 128]}
#   adapt: true
#   adapt_params: {damping: 0.05}
