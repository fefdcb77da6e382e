"""The simulator's lock-step handshake on follower_node's side: ``~processed``, one per frame step.

After a frame's control step the node publishes ``~processed`` (std_msgs/Header: the frame's
stamp, the map frame) once the step's move_base goals and cancels are sent. Its ``seq`` counts
the goal and cancel messages the node has published so far (rospy's own count per publisher,
read through rospy's topic manager, an internal API): the simulator takes the answer only once
its move_base stand-in has them too, since they travel on other connections. This is test
plumbing kept out of the product's logic; on a robot ``~processed`` is extra output nobody reads.
"""
import rospy
from rospy.impl.registration import get_topic_manager
from std_msgs.msg import Header


class FrameAnswer:
    """Publishes ``~processed`` for a stepped frame, with the count of goal messages sent so far."""

    def __init__(self, move_base_action, map_frame):
        action = rospy.resolve_name(move_base_action)
        self.goal_topics = (action + "/goal", action + "/cancel")
        self.map_frame = map_frame
        self.pub = rospy.Publisher("~processed", Header, queue_size=10)

    def goal_messages(self):
        """How many goal and cancel messages this node has published to move_base."""
        manager = get_topic_manager()
        return sum(getattr(manager.get_publisher_impl(topic), "seq", 0)
                   for topic in self.goal_topics)

    def publish(self, stamp):
        """Answer the frame ``stamp`` (s)."""
        header = Header(frame_id=self.map_frame, seq=self.goal_messages())
        header.stamp = rospy.Time.from_sec(stamp)
        self.pub.publish(header)
