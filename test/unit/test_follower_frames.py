"""followme.core.follower.frames: what a frame's step still needs from its pose and persons."""
import pytest

from followme.core.follower.frames import FrameInputs


def test_a_frame_without_target_and_without_people_needs_nothing():
    assert FrameInputs().missing(1.0, tracking=False, persons=0) == []


def test_a_tracking_frame_needs_its_pose_and_a_frame_with_people_its_markers():
    inputs = FrameInputs()
    assert inputs.missing(1.0, tracking=True, persons=2) == ["target_pose", "persons"]
    inputs.pose(0.9)                                      # the previous frame's pose does not count
    inputs.persons(0.9)
    assert inputs.missing(1.0, tracking=True, persons=2) == ["target_pose", "persons"]
    inputs.pose(1.0)
    assert inputs.missing(1.0, tracking=True, persons=2) == ["persons"]
    # an array with no stamped marker (nobody localised)
    inputs.persons(None)
    assert inputs.missing(1.0, tracking=True, persons=2) == ["persons"]
    inputs.persons(1.0)
    assert inputs.missing(1.0, tracking=True, persons=2) == []


def test_a_later_pose_counts_and_stamps_never_go_back():
    inputs = FrameInputs()
    inputs.pose(1.04)   # laser_node's fused pose, stamped with a scan
    inputs.pose(0.5)    # an older one arriving late changes nothing
    assert inputs.pose_stamp == 1.04
    assert inputs.missing(1.0, tracking=True, persons=0) == []
    inputs.reset()
    assert inputs.missing(1.0, tracking=True, persons=0) == ["target_pose"]


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "1.0", None])
def test_bad_stamps_are_rejected(bad):
    with pytest.raises(ValueError):
        FrameInputs().pose(bad)


def test_with_the_previous_frame_given_the_gesture_answer_to_this_frame_is_needed_too():
    inputs = FrameInputs()
    # gesture answers not waited for
    assert inputs.missing(1.0, tracking=False, persons=0) == []
    assert inputs.missing(1.0, tracking=False, persons=0, previous=0.9) == ["gestures"]
    inputs.gestures(0.92)   # the previous frame's answer (0.9 + dt)
    assert inputs.missing(1.0, tracking=False, persons=0, previous=0.9) == ["gestures"]
    inputs.gestures(0.98)   # this frame's, from a lagging clock
    assert inputs.missing(1.0, tracking=False, persons=0, previous=0.9) == []
    # a repeated frame: no wait
    assert inputs.missing(1.0, tracking=False, persons=0, previous=1.0) == []
