"""Find the target's hand at 1-4 m: crop the person (or the last hand) from the full image.

A hand 3-4 m away is 15-25 px in a 640x480 frame; MediaPipe's palm detector sees the whole image
at 192 px, where that hand is a few pixels. :class:`HandFinder` crops a region of the
full-resolution image instead, frames it (upscale + pad, :class:`~followme.core.gestures.
landmarks.PhotoFraming`) and maps the landmarks back to the image's pixels:

1. the region around the hand found in the last frame (``hand_grow`` x its size on every side),
   while that hand keeps being found (tracking between frames);
2. else the target's box (``target_roi``, grown by ``margin``), its top ``upper`` part only when
   the box is tall (a standing person: the hands that give commands are between the hips and
   above the head), in square tiles as wide as the box (the smaller the crop, the larger the
   hand in the palm detector's 192 px input), top first;
3. with no box, nothing is searched (no target: no command).

Each region is tried with each framing of its list until one finds a hand (a near person's
single crop with two, :data:`NEAR_FRAMINGS`; the tiles and the hand's crop with one). The
landmarker runs in static-image mode: its own tracking assumes one image frame, and the crops
move.
"""
from dataclasses import dataclass

import numpy as np

from followme.core.gestures.landmarks import PhotoFraming

#: a standing person's crops (tiles): as they are (MediaPipe scales them to its 192 px), upscaled
#: when smaller; chosen by the distance sweep (docs/GESTURES.md)
PERSON_FRAMINGS = (PhotoFraming(pad=0.0, min_side=192),)
#: a near person's box (not tall: one crop): padded by half its side (replicated edge) first, as a
#: hand cut by the box's border is found then, else as it is (the photo framings' order)
NEAR_FRAMINGS = (PhotoFraming(pad=0.5), PhotoFraming(pad=0.0, min_side=192))
#: the tracked hand's crop
HAND_FRAMINGS = (PhotoFraming(pad=0.25, min_side=256),)
#: a box taller than this x its width is a standing person: only its top UPPER part is searched
TALL = 1.5
UPPER = 0.7


def grow_box(box, grow, width, height):
    """(x0, y0, x1, y1) integer crop of box (x, y, w, h) grown by ``grow`` x its size on every
    side and clipped to a ``width`` x ``height`` image; None when nothing of it is inside."""
    x, y, w, h = (float(v) for v in box)
    if w <= 0 or h <= 0:
        raise ValueError(f"box must have a positive width and height, got {box}")
    eps = 1e-6      # 10 + 1.1 * 100 is 120.00000000000001 in floating point
    x0, y0 = max(0, int(np.floor(x - grow * w + eps))), max(0, int(np.floor(y - grow * h + eps)))
    x1 = min(int(width), int(np.ceil(x + (1 + grow) * w - eps)))
    y1 = min(int(height), int(np.ceil(y + (1 + grow) * h - eps)))
    if x1 - x0 < 2 or y1 - y0 < 2:
        return None
    return x0, y0, x1, y1


def person_crops(box, margin, width, height, upper=UPPER, tiles=True):
    """The crops searched for a target box (x, y, w, h), in order: the box grown by ``margin``;
    when the box is taller than :data:`TALL` x its width, only its top ``upper`` part, and with
    ``tiles`` that part as squares as wide as the crop, overlapping by at least a third, top
    first. [] when the box is outside the image."""
    crop = grow_box(box, margin, width, height)
    if crop is None or float(box[3]) <= TALL * float(box[2]):
        return [] if crop is None else [crop]
    x0, y0, x1, y1 = crop
    bottom = max(y0 + 2, int(round(y0 + upper * (y1 - y0))))
    side = x1 - x0
    if not tiles or bottom - y0 <= side:
        return [(x0, y0, x1, bottom)]
    count = int(np.ceil((bottom - y0 - side) / (side * 2.0 / 3.0))) + 1
    tops = np.linspace(y0, bottom - side, count).round().astype(int)
    return [(x0, int(top), x1, int(top) + side) for top in tops]


def hand_box(landmarks):
    """(x, y, w, h) square box around a hand's landmarks (pixels), centred on them."""
    xy = np.asarray(landmarks, dtype=np.float64)[:, :2]
    low, high = xy.min(axis=0), xy.max(axis=0)
    side = max(float(np.max(high - low)), 1.0)
    cx, cy = (low + high) / 2.0
    return cx - side / 2.0, cy - side / 2.0, side, side


@dataclass
class Search:
    """What the last :meth:`HandFinder.find` did: the region that found the hand ("hand",
    "person" or None) and the crop it used (x0, y0, x1, y1), for the debug image."""

    region: object = None
    crop: object = None


class HandFinder:
    """The hands of one target in full-resolution RGB frames (see the module docstring).

    ``landmarker``: a :class:`~followme.core.gestures.landmarks.HandLandmarker` (static image
    mode). ``track``: False forgets the hand after every frame (unrelated photos).
    """

    def __init__(self, landmarker, margin=0.1, hand_grow=1.0, person_framings=PERSON_FRAMINGS,
                 hand_framings=HAND_FRAMINGS, track=True, upper=UPPER, tiles=True,
                 near_framings=NEAR_FRAMINGS):
        if margin < 0 or hand_grow < 0:
            raise ValueError(f"margin and hand_grow must be >= 0, got {margin}, {hand_grow}")
        if not 0.0 < upper <= 1.0:
            raise ValueError(f"upper must be in (0, 1], got {upper}")
        self.upper, self.tiles = float(upper), bool(tiles)
        if not person_framings or not hand_framings or not near_framings:
            raise ValueError("person_framings, hand_framings and near_framings must not be empty")
        self.landmarker = landmarker
        self.margin, self.hand_grow = float(margin), float(hand_grow)
        self.person_framings, self.hand_framings = tuple(person_framings), tuple(hand_framings)
        self.near_framings = tuple(near_framings)
        self.track = bool(track)
        self.last_hand = None      # (x, y, w, h) of the hand found in the last frame
        self.search = Search()

    def reset(self):
        """Forget the tracked hand (a new target, a clock jump)."""
        self.last_hand = None

    def _in_crop(self, rgb, crop, framings):
        x0, y0, x1, y1 = crop
        hands, _ = self.landmarker.detect_photo(np.ascontiguousarray(rgb[y0:y1, x0:x1]), framings)
        for hand in hands:
            hand.landmarks = hand.landmarks + [x0, y0, 0.0]
        return hands

    def find(self, rgb, box):
        """The hands (:class:`~followme.core.gestures.landmarks.Hand`, image pixels, most
        confident first) in the target's region of ``rgb``; box: the target's (x, y, w, h)
        or None (no search, the track is forgotten)."""
        image = np.asarray(rgb)
        height, width = image.shape[:2]
        self.search = Search()
        regions = []
        if box is not None:
            if self.last_hand is not None:
                regions.append(("hand", grow_box(self.last_hand, self.hand_grow, width, height),
                                self.hand_framings))
            tall = float(box[3]) > TALL * float(box[2])
            regions += [("person", crop, self.person_framings if tall else self.near_framings)
                        for crop in person_crops(box, self.margin, width, height, self.upper,
                                                 self.tiles)]
        for name, crop, framings in regions:
            if crop is None:
                continue
            hands = self._in_crop(image, crop, framings)
            if hands:
                self.search = Search(name, crop)
                self.last_hand = hand_box(hands[0].landmarks) if self.track else None
                return hands
        self.last_hand = None
        return []
