#!/usr/bin/env python3
"""Test helper: latches static transforms from ~transforms (Debian: no static_transform_publisher).

~transforms: list of [parent, child, x, y, z, roll, pitch, yaw] (metres, radians).
"""
import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped
from scipy.spatial.transform import Rotation


def transform(parent, child, x, y, z, roll, pitch, yaw):
    msg = TransformStamped()
    msg.header.stamp = rospy.Time.now()
    msg.header.frame_id, msg.child_frame_id = parent, child
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = x, y, z
    qx, qy, qz, qw = Rotation.from_euler("xyz", [roll, pitch, yaw]).as_quat()
    msg.transform.rotation.x, msg.transform.rotation.y = qx, qy
    msg.transform.rotation.z, msg.transform.rotation.w = qz, qw
    return msg


if __name__ == "__main__":
    rospy.init_node("static_tf")
    broadcaster = tf2_ros.StaticTransformBroadcaster()
    broadcaster.sendTransform([transform(*t) for t in rospy.get_param("~transforms")])
    rospy.spin()
