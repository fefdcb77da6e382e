"""Which of a perception frame's messages the follower has before its per-frame step (ROS-free).

Perception publishes, for each camera frame stamped T, a ``target_pose`` (only while its filter is
valid: the status says ``tracking``), a ``target_status`` and the ``persons`` markers (only people
it localised; a frame with nobody gives an array with no stamped marker). They travel on separate
connections, so the status may arrive before the pose or the persons of its own frame. The
follower steps once per status; :class:`FrameInputs` says whether that frame's pose and persons
are in (the step then sees exactly that frame, however busy the machine is) or what is still
missing. A pose stamped after T counts (laser_node's ``fused_target_pose`` is stamped with scans).
Optionally (the simulator) the gesture node's answer to the frame too: a gesture shown in a frame
is then acted on in that frame's step, not in one or two frames' later as the machine's load has
it. The gesture node stamps its answer with its ROS time (T plus a step, a little less when its
clock lags), so an answer counts for T when it is stamped after the midpoint between the previous
frame and T.
"""
from typing import List, Optional

from followme.core.checks import check_number


class FrameInputs:
    """The newest ``target_pose`` and ``persons`` stamps (s) received, and what a
    frame still needs."""

    def __init__(self) -> None:
        self.pose_stamp: Optional[float] = None
        self.persons_stamp: Optional[float] = None
        self.gestures_stamp: Optional[float] = None

    def pose(self, stamp: float) -> None:
        """A target_pose stamped ``stamp`` was accepted."""
        stamp = check_number("stamp", stamp)
        self.pose_stamp = stamp if self.pose_stamp is None else max(self.pose_stamp, stamp)

    def persons(self, stamp: Optional[float]) -> None:
        """A persons array was received: ``stamp`` of its markers
        (None: no stamped marker in it)."""
        if stamp is None:
            return
        stamp = check_number("stamp", stamp)
        self.persons_stamp = stamp if self.persons_stamp is None else max(self.persons_stamp, stamp)

    def gestures(self, stamp: float) -> None:
        """The gesture node answered a frame, stamped ``stamp``."""
        stamp = check_number("stamp", stamp)
        self.gestures_stamp = (stamp if self.gestures_stamp is None
                               else max(self.gestures_stamp, stamp))

    def missing(self, stamp: float, tracking: bool, persons: int,
                previous: Optional[float] = None) -> List[str]:
        """What the frame stamped ``stamp`` still lacks: ``"target_pose"`` when its status says
        ``tracking`` and no pose of ``stamp`` or later came, ``"persons"`` when it counts people and
        no markers of ``stamp`` or later came (a frame with nobody needs none), ``"gestures"`` when
        ``previous`` (the previous frame's stamp; None: the gesture answers are not waited for) is
        given and no gesture answer came after the midpoint of ``previous`` and ``stamp``."""
        stamp = check_number("stamp", stamp)
        out = []
        if previous is not None and previous < stamp:
            if self.gestures_stamp is None or self.gestures_stamp <= (previous + stamp) / 2:
                out.append("gestures")
        if tracking and (self.pose_stamp is None or self.pose_stamp < stamp):
            out.append("target_pose")
        if persons > 0 and (self.persons_stamp is None or self.persons_stamp < stamp):
            out.append("persons")
        return out

    def reset(self) -> None:
        """Forget the stamps (the ROS clock jumped back)."""
        self.pose_stamp = self.persons_stamp = self.gestures_stamp = None
