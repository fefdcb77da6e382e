"""MediaPipe Hands + the shipped SVM on the real RGB-D frames, and the node's landmark parsing."""
import os

import numpy as np
import pytest

from followme.core.gestures.landmarks import HandLandmarker
from followme.core.gestures.recognition import Debouncer, GestureClassifier, GestureRecognizer

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODEL = os.path.join(REPO, "data", "gestures", "gesture_svm.onnx")


def test_no_command_from_real_frames_of_a_standing_person(rgbd_frames):
    classifier = GestureClassifier.load(MODEL)
    landmarker = HandLandmarker(max_hands=2, model_complexity=0)
    try:
        for frame in rgbd_frames:
            recognizer = GestureRecognizer(classifier, Debouncer(5), min_confidence=0.5)
            whole_image = (0, 0, frame.width, frame.height)   # every hand counts here
            for _ in range(8):                                # the same frame, over and over
                hands = [hand.landmarks for hand in landmarker.detect(frame.rgb)]
                assert all(h.shape == (21, 3) for h in hands)
                assert recognizer.update(hands, whole_image)[2] is None, frame.name
    finally:
        landmarker.close()
    with pytest.raises(ValueError, match="rgb"):
        HandLandmarker().detect(np.zeros((4, 4), dtype=np.uint8))


def test_node_parses_landmark_arrays():
    from followme.core.gestures.features import parse_landmarks

    one = parse_landmarks(np.arange(42), [])
    assert one.shape == (1, 21, 2) and one[0, 1, 1] == 3
    two = parse_landmarks(np.ones(126) * 0.5, [2, 21, 3], normalised=True, width=640, height=480)
    assert two.shape == (2, 21, 3) and tuple(two[1, 0]) == (320, 240, 320)
    assert parse_landmarks([], []).shape == (0, 21, 2)
    with pytest.raises(ValueError, match="dims"):
        parse_landmarks(np.ones(42), [1, 20, 2])
    with pytest.raises(ValueError, match="values"):
        parse_landmarks(np.ones(40), [])
