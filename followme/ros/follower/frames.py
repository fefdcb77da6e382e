"""follower_node's per-frame control step: one step per perception frame, answered on
``~processed``.

Each accepted ``target_status`` (one per camera frame perception processed) runs the control step
for that frame: :class:`FrameSync` first waits, at most ``~frame_wait`` wall seconds, for the
frame's ``target_pose`` (when the status says ``tracking``) and ``persons`` markers (when it counts
people), which travel on other connections (:class:`followme.core.follower.frames.FrameInputs`),
and with ``~gesture_answers`` (the simulator: the gesture node's ``~processed``) for the gesture
node's answer to the frame, so a gesture is acted on in its own frame's step;
the node then steps at the frame's stamp and answers on ``~processed``
(:mod:`followme.ros.follower.lockstep_answer`). The simulator's lock-step waits for that answer
(the clock does not run on while the follower is still deciding), so a loaded machine makes the
same decisions at the same simulated times as an idle one.

The node's timer is the watchdog: it runs the control step itself only while no frame stepped for
``~frame_timeout`` (perception silent, camera outage, no target_status at all), so an expiring
target still ends Follow. :data:`PARAMETERS` is this part of follower_node's table.
"""
import threading
import time

import rospy
from std_msgs.msg import Header

from followme.core.follower.frames import FrameInputs
from followme.ros.follower.lockstep_answer import FrameAnswer
from followme.ros.params import Param

#: the per-frame step's ~params (follower_node appends them to its table)
PARAMETERS = (
    Param("frame_timeout", 0.5, doc="s without a target_status frame after which the timer runs "
          "the control step (the watchdog; perception silent or absent)", positive=True, high=10.0),
    Param("frame_wait", 0.5, doc="wall s a frame's step waits for that frame's target_pose and "
          "persons (then steps with what it has)", low=0.0, high=5.0),
    Param("gesture_answers", "", str, "std_msgs/Header topic of the gesture node's answer to each "
          "frame (its ~processed): each frame's step waits for it too; '' = not waited for (a "
          "robot: the gesture node skips frames); scenario.launch sets it", allow_empty=True),
)


class FrameSync:
    """The frame bookkeeping of follower_node (thread-safe): what came in, the wait, the answer."""

    def __init__(self, params, map_frame):
        self.map_frame = map_frame
        self.frame_timeout = params["frame_timeout"]
        self.frame_wait = params["frame_wait"]
        self.inputs = FrameInputs()
        self.cond = threading.Condition()
        self.last_step = None        # ROS time (s) of the last frame step
        self.last_stamp = None       # its frame stamp
        self.frames = 0              # frames stepped
        # of them, stepped without their pose / persons after ~frame_wait
        self.incomplete = 0
        # of them, with the latest robot pose (tf had not the frame's in ~tf_timeout)
        self.latest_poses = 0
        self.answer = FrameAnswer(params["move_base_action"], map_frame)
        self.gesture_answers = bool(params["gesture_answers"])
        if self.gesture_answers:
            rospy.Subscriber(params["gesture_answers"], Header, self._on_gestures, queue_size=10)

    def _on_gestures(self, msg):
        with self.cond:
            self.inputs.gestures(msg.stamp.to_sec())
            self.cond.notify_all()

    def pose(self, stamp):
        with self.cond:
            self.inputs.pose(stamp)
            self.cond.notify_all()

    def persons(self, stamp):
        with self.cond:
            self.inputs.persons(stamp)
            self.cond.notify_all()

    def wait_for(self, stamp, tracking, persons):
        """Block until the frame's pose and persons came (at most ~frame_wait wall s); returns
        what is still missing (a list of topic names, empty when complete)."""
        deadline = time.monotonic() + self.frame_wait
        with self.cond:
            previous = self.last_stamp if self.gesture_answers else None
            missing = self.inputs.missing(stamp, tracking, persons, previous)
            while missing and not rospy.is_shutdown():
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self.cond.wait(min(left, 0.05))
                missing = self.inputs.missing(stamp, tracking, persons, previous)
        return missing

    def stepped(self, stamp, ros_now, missing):
        """Record the step of the frame ``stamp`` (at ROS time ``ros_now``) and answer it."""
        with self.cond:
            self.last_step, self.last_stamp = ros_now, stamp
            self.frames += 1
            self.incomplete += bool(missing)
        self.answer.publish(stamp)

    def watchdog_due(self, ros_now):
        """Whether the timer runs the control step: no frame step for ``~frame_timeout``."""
        with self.cond:
            # a step newer than ros_now (the timer read its time before a frame step took
            # the lock) is recent
            return self.last_step is None or ros_now - self.last_step >= self.frame_timeout

    def reset(self):
        """The clock jumped back or the machine restarted: frames start over."""
        with self.cond:
            self.inputs.reset()
            self.last_step = self.last_stamp = None

    def report(self, stat):
        with self.cond:
            stat.add("control steps", f"per frame ({self.frames} frames, {self.incomplete} without "
                     f"their pose / persons, {self.latest_poses} with the latest robot pose, "
                     "not the frame's)"
                     if self.last_step is not None else "timer (no target_status frame)")
