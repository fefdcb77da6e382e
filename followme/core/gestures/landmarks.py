"""MediaPipe Hands (legacy ``mediapipe.solutions.hands``, models in the wheel) -> landmarks.

:class:`HandLandmarker` turns an RGB uint8 image into :class:`Hand` objects whose 21 x 3
landmarks are in pixels (x, y; z in the same units as x, relative to the wrist), ready for
:func:`followme.core.gestures.recognition.hands_in_box` and the classifier.

Photos cropped tight around the hand (the wrist or fingertips at the border, small images)
defeat MediaPipe's palm detector; :class:`PhotoFraming` upscales and pads them first, and
:meth:`HandLandmarker.detect_photo` tries a list of framings until one finds a hand, with the
landmarks mapped back to the original image's pixels.
"""
from dataclasses import dataclass

import numpy as np

BORDERS = ("replicate", "constant")


@dataclass(frozen=True)
class PhotoFraming:
    """Upscale so the longer side is at least ``min_side`` px, then pad ``pad`` x that side.

    ``border``: "replicate" repeats the edge pixels (the background continues), "constant"
    pads with ``value`` (grey level).
    """

    pad: float = 0.0
    min_side: int = 0
    border: str = "replicate"
    value: int = 0

    def __post_init__(self):
        if not 0.0 <= self.pad <= 4.0:
            raise ValueError(f"pad must be in [0, 4] (a fraction of the image side), "
                             f"got {self.pad}")
        if int(self.min_side) != self.min_side or self.min_side < 0:
            raise ValueError(f"min_side must be an integer >= 0, got {self.min_side!r}")
        if self.border not in BORDERS:
            raise ValueError(f"border must be one of {BORDERS}, got {self.border!r}")

    def apply(self, rgb):
        """(framed image, scale, (x, y) offset):
        original pixel = (framed pixel - offset) / scale."""
        import cv2

        height, width = rgb.shape[:2]
        scale = max(1.0, float(self.min_side) / max(height, width))
        image = rgb
        if scale > 1.0:
            image = cv2.resize(rgb, (int(round(width * scale)), int(round(height * scale))),
                               interpolation=cv2.INTER_CUBIC)
        border = int(round(self.pad * max(image.shape[:2])))
        if border:
            mode = cv2.BORDER_REPLICATE if self.border == "replicate" else cv2.BORDER_CONSTANT
            image = cv2.copyMakeBorder(image, border, border, border, border, mode,
                                       value=(self.value,) * 3)
        return np.ascontiguousarray(image), scale, (float(border), float(border))

    def __str__(self):
        border = self.border if self.border == "replicate" else f"constant {self.value}"
        return f"pad {self.pad:g} ({border}), min side {self.min_side}"


# Chosen by the detection-rate sweep on the Sign Language Digits photos (data/gestures/README.md):
# the framing that found the most hands first, then the photo as it is, then a wider pad.
PHOTO_FRAMINGS = (PhotoFraming(pad=0.5), PhotoFraming(), PhotoFraming(pad=1.0, min_side=300))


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
            raise ValueError(f"min_detection_confidence must be in [0, 1], "
                             f"got {min_detection_confidence}")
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
        if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3 or 0 in image.shape:
            raise ValueError(f"rgb must be a non-empty (H, W, 3) uint8 image, "
                             f"got {image.dtype} {image.shape}")
        height, width = image.shape[:2]
        result = self._hands.process(np.ascontiguousarray(image))
        hands = []
        for marks, handedness in zip(result.multi_hand_landmarks or [],
                                     result.multi_handedness or []):
            points = np.array([[p.x * width, p.y * height, p.z * width] for p in marks.landmark])
            hands.append(Hand(points, float(handedness.classification[0].score)))
        return sorted(hands, key=lambda hand: -hand.score)

    def detect_photo(self, rgb, framings=PHOTO_FRAMINGS):
        """(hands in original pixels, index of the framing that found them or None).

        Tries each :class:`PhotoFraming` in turn and stops at the first that finds a hand.
        """
        image = np.asarray(rgb)
        for index, framing in enumerate(framings):
            framed, scale, (dx, dy) = framing.apply(image)
            hands = self.detect(framed)
            if hands:
                for hand in hands:
                    hand.landmarks = (hand.landmarks - [dx, dy, 0.0]) / scale
                return hands, index
        return [], None

    def close(self):
        """Release MediaPipe's graph."""
        self._hands.close()
