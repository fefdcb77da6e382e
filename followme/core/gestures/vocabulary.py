"""The gesture vocabulary: class names, the commands among them and every data set's label ids.

The one source of these names for core/gestures, tools/gestures and the ROS nodes (the
simulator's followme.sim.scenario keeps its own tuple of scripted gesture names).

* :data:`CLASSES`: what the classifier outputs per frame; :data:`COMMANDS`: the classes that
  are commands (``follow`` starts following, ``wait`` stops); ``other`` is any other hand shape.
* :data:`LABEL_CLASSES`: label id of a keypoint CSV row -> class (the kinivi ids 0 Open,
  1 Close, 2 Pointer, 3 OK); :data:`CLASS_LABELS`: the id record_gestures writes for a class.
* :data:`SIGN_DIGIT_CLASSES`: digit of the Sign Language Digits photos -> class (5 is an open
  palm; every other digit, 0 an O shape and 1-4 / 6-9 finger counts, is ``other``).
* :data:`GOLDEN_CLASSES`: MediaPipe reference photo name -> class (every other name: ``other``).
"""
WAIT, FOLLOW, OTHER = "wait", "follow", "other"
CLASSES = (WAIT, FOLLOW, OTHER)
COMMANDS = (WAIT, FOLLOW)
LABEL_CLASSES = {0: WAIT, 1: FOLLOW, 2: OTHER, 3: OTHER}
CLASS_LABELS = {WAIT: 0, FOLLOW: 1, OTHER: 2}
SIGN_DIGIT_CLASSES = {digit: (WAIT if digit == 5 else OTHER) for digit in range(10)}
GOLDEN_CLASSES = {"fist": FOLLOW}


def check_class(name, what="class"):
    """``name`` if it is one of :data:`CLASSES`, else a ValueError that lists them."""
    if name not in CLASSES:
        raise ValueError(f"{what} must be one of {list(CLASSES)}, got {name!r}")
    return name
