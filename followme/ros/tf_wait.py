"""wait_for_transform: a tf2 wait at a message's stamp that a lagging simulated
clock does not cut short.

Every node that localises a stamped message (perception's image, the follower's robot pose at a
frame, the laser node's scan) waits for the transform at that stamp through this function: it polls
the buffer in wall time until the transform is there, the node's ROS clock has passed
:func:`followme.core.time_sanity.transform_deadline` (``timeout`` past the later of now and the
stamp), or ``WALL_CAP_S`` wall seconds went by (a paused clock: a bag paused, a simulator holding
its time for an answer that this very wait delays). Polling in wall time, not ``rospy.sleep``, keeps
a held simulated clock from stalling the poll. On wall time it ends as tf2's own wait would.
"""
import time

import rospy

from followme.core.time_sanity import transform_deadline

#: wall s a wait may last whatever the ROS clock does (below the simulator's 5 s lock-step timeout)
WALL_CAP_S = 2.0
POLL_S = 0.002


def wait_for_transform(buffer, target_frame, source_frame, stamp, timeout, wall_cap=WALL_CAP_S):
    """Whether ``buffer`` can transform ``source_frame`` -> ``target_frame`` at ``stamp``
    (rospy.Time) within ``timeout`` s of ROS time past the later of now and ``stamp`` (see the
    module docstring)."""
    deadline = transform_deadline(stamp.to_sec(), rospy.get_time(), timeout)
    give_up = time.monotonic() + wall_cap
    while not buffer.can_transform(target_frame, source_frame, stamp):
        if rospy.get_time() >= deadline or time.monotonic() >= give_up or rospy.is_shutdown():
            return False
        time.sleep(POLL_S)
    return True
