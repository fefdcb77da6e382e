"""MediaPipe Hands (legacy ``mediapipe.solutions.hands``; the models ship in the wheel) -> landmarks.

:class:`HandLandmarker` turns an RGB uint8 image into :class:`Hand` objects whose 21 x 3
landmarks are in pixels (x, y; z in the same units as x, relative to the wrist), ready for
:func:`followme.core.gestures.recognition.hands_in_box` and the classifier.
"""
from dataclasses import dataclass

import numpy as np


@dataclass
class Hand:
    """One detected hand: landmarks (21, 3) in pixels and MediaPipe's handedness score."""

    landmarks: np.ndarray
    score: float


class HandLandmarker:
    """A MediaPipe Hands instance; ``static_image_mode`` for unrelated photos, else tracking."""

    def __init__(self, max_hands=2, min_detection_confidence=0.5, static_image_mode=False,
                 model_complexity=1):
        if int(max_hands) < 1:
            raise ValueError(f"max_hands must be >= 1, got {max_hands!r}")
        if not 0.0 <= min_detection_confidence <= 1.0:
            raise ValueError(f"min_detection_confidence must be in [0, 1], got {min_detection_confidence}")
        if model_complexity not in (0, 1):
            raise ValueError(f"model_complexity must be 0 or 1, got {model_complexity!r}")
        import mediapipe as mp  # heavy import, only where landmarks are needed

        self._hands = mp.solutions.hands.Hands(
            static_image_mode=bool(static_image_mode), max_num_hands=int(max_hands),
            model_complexity=int(model_complexity),
            min_detection_confidence=float(min_detection_confidence),
            min_tracking_confidence=0.5)

    def detect(self, rgb):
        """The hands in an RGB uint8 (H, W, 3) image, most confident first."""
        image = np.asarray(rgb)
        if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
            raise ValueError(f"rgb must be an (H, W, 3) uint8 image, got {image.dtype} {image.shape}")
        height, width = image.shape[:2]
        result = self._hands.process(np.ascontiguousarray(image))
        hands = []
        for marks, handedness in zip(result.multi_hand_landmarks or [],
                                     result.multi_handedness or []):
            points = np.array([[p.x * width, p.y * height, p.z * width] for p in marks.landmark])
            hands.append(Hand(points, float(handedness.classification[0].score)))
        return sorted(hands, key=lambda hand: -hand.score)

    def close(self):
        """Release MediaPipe's graph."""
        self._hands.close()
