"""follower_node's rviz marker: the safety circle of radius d_safe around the robot."""
import math

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker

CIRCLE_POINTS = 48


def safety_circle(robot, d_safe, inside, frame_id, stamp):
    """A line strip of radius ``d_safe`` around ``robot`` (x, y, yaw), red when ``inside``,
    else green."""
    x, y = robot[0], robot[1]
    marker = Marker(type=Marker.LINE_STRIP, action=Marker.ADD, ns="safety_circle", id=0)
    marker.header.frame_id, marker.header.stamp = frame_id, stamp
    marker.pose.orientation.w = 1.0
    marker.scale.x = 0.03
    marker.color = ColorRGBA(1.0, 0.1, 0.1, 1.0) if inside else ColorRGBA(0.1, 0.8, 0.2, 1.0)
    marker.points = [Point(x + d_safe * math.cos(a), y + d_safe * math.sin(a), 0.02)
                     for a in (2 * math.pi * i / CIRCLE_POINTS for i in range(CIRCLE_POINTS + 1))]
    return marker
