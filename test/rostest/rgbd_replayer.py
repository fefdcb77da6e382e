#!/usr/bin/env python3
"""Test helper: replays the real RGB-D bags (test/data/rgbd) as a live camera, restamped now.

Publishes camera/color/image_raw, camera/aligned_depth_to_color/image_raw and
camera/color/camera_info at ~rate Hz, cycling through the five recorded frames, with the frame_id
of the bags. ~mode (std_msgs/String topic) switches to bad input for the robustness tests:
normal | bad_encoding (colour as yuv422) | size_mismatch (depth at half size) | nan_depth
(all-NaN depth) | silent (publish nothing).
~depth_encoding: 32FC1 (metres, as recorded) or 16UC1 (millimetres, as a RealSense).
~noise: std of Gaussian noise added to the colour image (grey levels, 2.0), so that a frame
replayed twice is not bit-identical, as no live camera's frames are.
"""
import os
import sys

import numpy as np
import rospy
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import rgbd_bags  # noqa: E402  (test/rgbd_bags.py)

MODES = ("normal", "bad_encoding", "size_mismatch", "nan_depth", "silent")


def image_msg(array, encoding, frame_id, stamp):
    msg = Image(height=array.shape[0], width=array.shape[1], encoding=encoding, is_bigendian=0)
    msg.header.frame_id, msg.header.stamp = frame_id, stamp
    msg.step = int(array.strides[0])
    msg.data = np.ascontiguousarray(array).tobytes()
    return msg


class Replayer:
    def __init__(self):
        self.frames = rgbd_bags.load_frames()
        self.mode = "normal"
        self.depth_encoding = rospy.get_param("~depth_encoding", "32FC1")
        if self.depth_encoding not in ("32FC1", "16UC1"):
            raise ValueError("~depth_encoding must be 32FC1 or 16UC1")
        self.pub_rgb = rospy.Publisher("camera/color/image_raw", Image, queue_size=2)
        self.pub_depth = rospy.Publisher("camera/aligned_depth_to_color/image_raw", Image,
                                         queue_size=2)
        self.pub_info = rospy.Publisher("camera/color/camera_info", CameraInfo, queue_size=2)
        rospy.Subscriber("~mode", String, self.on_mode)
        self.noise = float(rospy.get_param("~noise", 2.0))
        self.rng = np.random.default_rng(0)
        self.index = 0

    def on_mode(self, msg):
        if msg.data not in MODES:
            rospy.logerr("rgbd_replayer: unknown mode %r", msg.data)
            return
        rospy.loginfo("rgbd_replayer: mode %s", msg.data)
        self.mode = msg.data

    def publish(self, _event):
        if self.mode == "silent":
            return
        frame = self.frames[self.index % len(self.frames)]
        self.index += 1
        stamp = rospy.Time.now()
        depth = frame.depth
        rgb = frame.rgb
        if self.noise > 0:
            rgb = np.clip(rgb + self.rng.normal(0.0, self.noise, rgb.shape),
                          0, 255).astype(np.uint8)
        if self.mode == "nan_depth":
            depth = np.full_like(depth, np.nan)
        elif self.mode == "size_mismatch":
            depth = np.ascontiguousarray(depth[::2, ::2])
        if self.depth_encoding == "16UC1":
            depth_msg = image_msg(np.nan_to_num(depth * 1000.0, nan=0.0).astype(np.uint16), "16UC1",
                                  frame.frame_id, stamp)
        else:
            depth_msg = image_msg(depth.astype(np.float32), "32FC1", frame.frame_id, stamp)
        if self.mode == "bad_encoding":
            rgb_msg = image_msg(rgb[:, :, :2].copy(), "yuv422", frame.frame_id, stamp)
        else:
            rgb_msg = image_msg(rgb, "rgb8", frame.frame_id, stamp)
        info = CameraInfo(width=frame.width, height=frame.height, distortion_model="plumb_bob")
        info.header = rgb_msg.header
        info.K = frame.K.reshape(-1).tolist()
        info.D = [0.0] * 5
        info.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
        info.P = [frame.K[0, 0], 0, frame.K[0, 2], 0,
                  0, frame.K[1, 1], frame.K[1, 2], 0,
                  0, 0, 1, 0]
        self.pub_info.publish(info)
        self.pub_rgb.publish(rgb_msg)
        self.pub_depth.publish(depth_msg)


if __name__ == "__main__":
    rospy.init_node("rgbd_replayer")
    replayer = Replayer()
    rospy.Timer(rospy.Duration(1.0 / float(rospy.get_param("~rate", 5.0))), replayer.publish)
    rospy.spin()
