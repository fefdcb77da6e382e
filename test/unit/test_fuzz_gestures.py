"""Fuzzing the gesture path: landmark arrays as hand_landmarks carries them, target boxes, images.

Property: parse_landmarks -> GestureRecognizer.update (the shipped SVM, the real debouncer) and
HandLandmarker.detect (MediaPipe) give a valid result (a known class or none, a command only from
the vocabulary) or a ValueError; never another exception (an empty image made MediaPipe raise a
RuntimeError before issue 18).
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from followme.core.gestures.features import parse_landmarks
from followme.core.gestures.recognition import Debouncer, GestureClassifier, GestureRecognizer
from followme.package_data import share_path


def fuzz(examples):
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    )


ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, width=32)


@pytest.fixture(scope="module")
def classifier():
    return GestureClassifier.load(share_path("data", "gestures", "gesture_svm.onnx"))


def plausible_hands(data, n):
    """n hands of 21 (x, y) landmarks around the image centre, a few values replaced by NaN / inf /
    huge ones."""
    hands = data.draw(hnp.arrays(np.float32, (n, 21, 2), elements=st.floats(250, 390, width=32)))
    for _ in range(data.draw(st.sampled_from([0, 0, 1, 3]))):
        if n:
            index = (
                data.draw(st.integers(0, n - 1)),
                data.draw(st.integers(0, 20)),
                data.draw(st.integers(0, 1)),
            )
            hands[index] = data.draw(
                st.one_of(ANY_FLOAT, st.just(np.float32(1e38)), st.just(np.float32(-1e38)))
            )
    return hands


@fuzz(200)
@given(data=st.data())
def test_landmarks_to_commands(classifier, data):
    recognizer = GestureRecognizer(classifier, Debouncer(2), min_confidence=0.5, margin=0.1)
    for _ in range(data.draw(st.integers(1, 4))):
        if data.draw(st.integers(0, 3)):
            n = data.draw(st.integers(1, 3))
            values = plausible_hands(data, n).ravel().tolist()
            dims, normalised = [n, 21, 2] if n > 1 or data.draw(st.booleans()) else [], False
        else:
            values = data.draw(st.lists(ANY_FLOAT, max_size=130))
            dims = data.draw(st.lists(st.integers(-3, 70), max_size=4))
            normalised = data.draw(st.booleans())
        box = data.draw(
            st.one_of(
                st.just((200, 200, 250, 250)),  # around the plausible hands
                st.none(),
                st.tuples(*[st.one_of(st.integers(-10, 700), ANY_FLOAT)] * 4),
            )
        )
        try:
            hands = parse_landmarks(values, dims, normalised, 640, 480)
            name, confidence, command = recognizer.update(list(hands), box)
        except ValueError:
            continue
        event(f"classified: {name is not None}")
        assert name in (None, "other") or name in classifier.classes
        assert command in (None, "follow", "wait")
        assert not math.isnan(confidence)


@pytest.fixture(scope="module")
def landmarker():
    from followme.core.gestures.landmarks import HandLandmarker

    return HandLandmarker(2, 0.5, model_complexity=0)


@fuzz(30)
@given(
    image=st.one_of(
        st.tuples(st.integers(0, 64), st.integers(0, 64)).map(
            lambda hw: np.zeros((*hw, 3), np.uint8)
        ),
        hnp.arrays(
            st.sampled_from([np.uint8, np.float32]),
            hnp.array_shapes(min_dims=0, max_dims=4, max_side=6),
        ),
    )
)
def test_mediapipe_hands_on_any_image(landmarker, image):
    try:
        hands = landmarker.detect(image)
    except ValueError:
        return
    assert all(hand.landmarks.shape == (21, 3) for hand in hands)
