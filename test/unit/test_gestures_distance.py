"""The hand at distance: HandFinder's crops and tracking, the scene judge's person box, the
synthetic-distance frames, and a real small hand found in its person crop."""
import json
import os

import numpy as np
import pytest

from followme.core.gestures.dataset import load_photo_csv
from followme.core.gestures.hand_finder import HandFinder, grow_box, hand_box, person_crops
from followme.core.gestures.landmarks import Hand, HandLandmarker
from followme.core.gestures.recognition import GestureClassifier
from followme.tools.gestures import cli as gesture_cli
from followme.tools.gestures.distance import hand_boxes, person_box, place, write_found
from followme.tools.gestures.photos import labelled_photos
from followme.tools.gestures.scenes import best_person

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(REPO, "data", "gestures")
SAMPLE = os.path.join(DATA, "subhih_sample")   # six real webcam photos (Apache-2.0)
HAND_M = {"follow": 0.11, "wait": 0.19}


class BrightPatchLandmarker:
    """Stands in for MediaPipe: a "hand" wherever the crop holds pixels of value 255; records
    the crops it was given."""

    def __init__(self):
        self.crops = []

    def detect_photo(self, rgb, framings):
        self.crops.append(rgb.shape[:2])
        ys, xs = np.nonzero(rgb[:, :, 0] == 255)
        if len(xs) == 0:
            return [], None
        points = np.zeros((21, 3))
        points[:, 0] = np.linspace(xs.min(), xs.max(), 21)
        points[:, 1] = np.linspace(ys.max(), ys.min(), 21)   # wrist at the bottom
        return [Hand(points, 0.9)], 0


def frame_with_patch(x, y, size=10):
    rgb = np.full((480, 640, 3), 100, np.uint8)
    rgb[y:y + size, x:x + size] = 255
    return rgb


def test_grow_box_clips_to_the_image_and_hand_box_is_square():
    assert grow_box((10, 20, 100, 50), 0.1, 640, 480) == (0, 15, 120, 75)
    assert grow_box((600, 400, 100, 100), 0.0, 640, 480) == (600, 400, 640, 480)
    assert grow_box((700, 10, 50, 50), 0.0, 640, 480) is None
    with pytest.raises(ValueError, match="positive"):
        grow_box((0, 0, 0, 10), 0.1, 640, 480)
    # a wide box is searched whole; a standing person's top 0.7 in overlapping squares
    assert person_crops((100, 100, 200, 200), 0.0, 640, 480) == [(100, 100, 300, 300)]
    tiles = person_crops((300, 100, 80, 240), 0.1, 640, 480)
    assert tiles == [(292, 76, 388, 172), (292, 129, 388, 225), (292, 182, 388, 278)]
    assert person_crops((300, 100, 80, 240), 0.1, 640, 480, tiles=False) == [(292, 76, 388, 278)]
    assert person_crops((700, 100, 80, 240), 0.1, 640, 480) == []
    x, y, w, h = hand_box(np.array([[10.0, 10.0, 0.0], [30.0, 50.0, 0.0]]))
    assert (w, h) == (40.0, 40.0) and (x + w / 2, y + h / 2) == (20.0, 30.0)


def test_the_hand_is_found_in_the_person_crop_then_tracked_and_lost_with_the_target():
    landmarker = BrightPatchLandmarker()
    finder = HandFinder(landmarker, margin=0.1)
    person = (300, 100, 80, 240)
    hands = finder.find(frame_with_patch(330, 150), person)
    assert len(hands) == 1 and finder.search.region == "person"
    assert hands[0].landmarks[:, 0].min() == 330 and hands[0].landmarks[:, 1].max() == 159
    assert finder.search.crop == (292, 76, 388, 172)          # the top tile of the grown box
    # next frame: the tracked hand's region is searched first, in full-image pixels again
    hands = finder.find(frame_with_patch(332, 152), person)
    assert finder.search.region == "hand" and hands[0].landmarks[:, 0].min() == 332
    assert landmarker.crops[-1][0] < 100                      # a small crop, not the person
    # the hand moved out of its region but not out of the person: found in a person tile
    hands = finder.find(frame_with_patch(350, 200), person)
    assert finder.search.region == "person" and hands[0].landmarks[:, 1].max() == 209
    assert finder.search.crop == (292, 129, 388, 225)
    # no target: nothing is searched and the track is forgotten
    calls = len(landmarker.crops)
    assert finder.find(frame_with_patch(350, 200), None) == [] and len(landmarker.crops) == calls
    assert finder.last_hand is None
    # a hand outside the person's box (or below its top part) is never found
    assert finder.find(frame_with_patch(10, 10), person) == [] and finder.search.region is None
    assert finder.find(frame_with_patch(330, 300), person) == []            # below 0.7


def test_without_tracking_every_frame_searches_the_person():
    finder = HandFinder(BrightPatchLandmarker(), track=False)
    for _ in range(2):
        finder.find(frame_with_patch(330, 150), (300, 100, 80, 240))
        assert finder.search.region == "person" and finder.last_hand is None
    with pytest.raises(ValueError, match="margin"):
        HandFinder(BrightPatchLandmarker(), margin=-1)


def test_best_person_and_synthetic_distance_frames():
    assert best_person([]) is None
    assert best_person([((0, 0, 10, 20), 0.4), ((5, 5, 25, 45), 0.9)]) == (5, 5, 20, 40)
    photo = np.zeros((600, 800, 3), np.uint8)
    photo[100:300, 200:400] = 255                             # the "hand box"
    frame, pasted = place(photo, (200, 100, 400, 300), 50)   # 200 px -> 50 px
    assert frame.shape == (480, 640, 3)
    ys, xs = np.nonzero(frame[:, :, 0] == 255)
    assert xs.max() - xs.min() + 1 == pytest.approx(50, abs=1)
    assert (xs.mean(), ys.mean()) == pytest.approx((320, 200), abs=1)
    assert pasted == (245, 150, 200, 150)


def test_real_hands_3_m_away_are_found_in_the_person_crop_not_in_the_whole_frame():
    import cv2

    model = GestureClassifier.load(os.path.join(DATA, "gesture_svm.onnx"))
    landmarker = HandLandmarker(max_hands=1, static_image_mode=True)
    finder = HandFinder(landmarker, track=False)
    boxes = hand_boxes(os.path.join(SAMPLE, "train_labels.csv"))   # the data set's hand boxes
    try:
        for name, true in (("follow/2_pic00486.jpg", "follow"), ("wait/2_pic00022.jpg", "wait")):
            photo = cv2.cvtColor(cv2.imread(os.path.join(SAMPLE, name)), cv2.COLOR_BGR2RGB)
            frame, _ = place(photo, boxes[os.path.basename(name)], 537.0 * HAND_M[true] / 3.0)
            assert landmarker.detect(frame) == [], name      # too small in the whole frame
            hands = finder.find(frame, person_box(3.0))
            assert hands, f"{name}: no hand in the person crop"
            wrist = hands[0].landmarks[0]
            assert abs(wrist[0] - 320) < 40 and abs(wrist[1] - 200) < 40, name
            assert model.classify(hands[0].landmarks, 0.5)[0] == true, name
    finally:
        landmarker.close()


def test_the_crop_paths_hands_are_written_as_a_photo_landmark_csv(tmp_path):
    photos = labelled_photos(SAMPLE)
    hand = np.arange(63, dtype=float).reshape(21, 3)
    path = str(tmp_path / "far.csv")
    write_found(path, SAMPLE, photos, [(photos[0][0], 3.0, hand)])
    rows = load_photo_csv(path)
    assert list(rows.files) == [os.path.relpath(photos[0][0], SAMPLE) + "@3m"]
    assert list(rows.classes) == [photos[0][1]] and rows.found.all()
    assert np.allclose(rows.hands[0], hand)


def test_evaluate_images_judges_webcam_photos_through_the_person_box(capsys):
    assert gesture_cli.main(["--images", SAMPLE, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["n"] == 6 and report["person_detection_rate"] == 1.0   # YOLOX found each one
    assert report["found_by_whole_photo_fallback"] == 0 and report["not_found"] == []
    assert all(report["confusion"][c][c] == 2 for c in ("wait", "follow", "other"))
    assert gesture_cli.main(["--images", SAMPLE, "--json", "--whole-photo"]) == 0
    assert json.loads(capsys.readouterr().out)["person_detection_rate"] is None
