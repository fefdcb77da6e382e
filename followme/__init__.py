"""followme: follow one chosen person with a mobile robot and an RGB-D camera.

Subpackages:
    followme.core  ROS-free algorithms (segmentation, Re-ID, tracking, gestures, FSM, navigation)
    followme.ros   thin rospy nodes around followme.core
    followme.sim   simulated RGB-D world and move_base stand-in for tests and the demo

The catkin-generated service modules (``followme.srv``) live in the workspace's devel space;
catkin's generated ``followme/__init__.py`` there extends this package's ``__path__`` so that
``followme.srv`` and ``followme.core`` import side by side once ``.ws/devel/setup.bash`` is
sourced.
"""

__version__ = "0.1.0"
