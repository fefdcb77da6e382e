"""ROS-free core of followme: numpy / torch / scikit-learn / mediapipe / filterpy only.

Nothing here imports rospy, *_msgs or tf2; collaborators (segmenters, feature extractors,
clocks) are injected, bad arguments raise ValueError naming them, and logging goes through the
standard ``logging`` module (the ROS layer routes it to rosout).
"""
