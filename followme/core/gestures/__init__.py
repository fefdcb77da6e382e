"""Hand-gesture commands: landmarks -> invariant features -> SVM -> debounced follow / wait.

vocabulary (the command classes, one source), features, landmarks (MediaPipe Hands), recognition
(classifier, debouncer, recogniser), dataset (keypoint CSV I/O). Imports numpy / sklearn /
mediapipe, followme.core.checks and followme.core.model_file (the checked ONNX model files,
onnxruntime) only.
"""
