"""Hand-gesture commands: landmarks -> invariant features -> SVM -> debounced follow / wait.

vocabulary (the command classes, one source), features, landmarks (MediaPipe Hands), recognition
(classifier, debouncer, recogniser), dataset (keypoint CSV I/O). Imports numpy / sklearn /
mediapipe and followme.core.checks only.
"""
