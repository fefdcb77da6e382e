"""Photos judged as gesture_node judges camera frames: person box -> person crop -> hand -> class.

:class:`SceneJudge` takes the person box from the person detector perception_node uses
(:data:`followme.core.perception.defaults.SEGMENTER`, YOLOX-nano: its boxes only, no masks),
the most confident person as the target (a labelled photo shows one gesturing person), and finds
the hand with :class:`followme.core.gestures.hand_finder.HandFinder` in that box. A photo where
no person is found (a hand-only close-up), or no hand in the person's crops, is searched whole,
with the photo framings (:data:`followme.core.gestures.landmarks.PHOTO_FRAMINGS`; with a person,
only a hand with its wrist in the grown box counts): close-ups where the detector's "person" is
the raised hand itself. That is more than the node searches; :attr:`SceneJudge.fallbacks` counts
the photos whose hand only this found.
"""
import numpy as np

from followme.core.gestures.hand_finder import HandFinder
from followme.core.gestures.landmarks import PHOTO_FRAMINGS
from followme.core.gestures.recognition import hands_in_box
from followme.core.gestures.vocabulary import OTHER


def person_detector():
    """The perception node's person detector (its shipped model)."""
    from followme.core.perception import defaults
    from followme.core.perception.segmentation import make_segmenter

    return make_segmenter(defaults.SEGMENTER)


def best_person(detections):
    """(x, y, w, h) of the most confident person of ``[((x0, y0, x1, y1), score)]``, or None."""
    if not detections:
        return None
    (x0, y0, x1, y1), _ = max(detections, key=lambda d: d[1])
    return x0, y0, x1 - x0, y1 - y0


class SceneJudge:
    """(class, confidence, hand found, person found) of photos, through the node's path."""

    def __init__(self, landmarker, model, detector=None, margin=0.1):
        self.model = model
        self.detector = detector if detector is not None else person_detector()
        self.finder = HandFinder(landmarker, margin=margin, track=False)
        self.margin = margin
        self.fallbacks = 0

    def person_box(self, rgb):
        """The target's (x, y, w, h) in ``rgb``, or None."""
        return best_person(self.detector.detect(rgb))

    def hands(self, rgb, box, fallback=True):
        """Hand landmarks (pixels) of the target ``box`` (None: the whole photo, framed); with
        ``fallback``, the whole photo too when the box's crops hold none."""
        found = []
        if box is not None:
            found = hands_in_box([hand.landmarks for hand in self.finder.find(rgb, box)], box,
                                 self.margin)
        if found or not (fallback or box is None):
            return found
        whole = [hand.landmarks for hand in self.finder.landmarker.detect_photo(
            rgb, PHOTO_FRAMINGS)[0]]
        found = whole if box is None else hands_in_box(whole, box, self.margin)
        self.fallbacks += bool(found)
        return found

    def judge(self, rgb):
        """(class, confidence, hand found, person found) of one RGB photo (None: unreadable)."""
        if rgb is None:
            return OTHER, -np.inf, False, False
        box = self.person_box(rgb)
        hands = self.hands(rgb, box)
        if not hands:
            return OTHER, -np.inf, False, box is not None
        names, confidence = self.model.predict(hands[:1])
        return str(names[0]), float(confidence[0]), True, box is not None

    def close(self):
        self.detector.close()
