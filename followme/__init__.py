"""followme: follow one chosen person with a mobile robot and an RGB-D camera.

Subpackages:
    followme.core  ROS-free algorithms (segmentation, Re-ID, tracking, gestures, FSM, navigation)
    followme.ros   thin rospy nodes around followme.core
    followme.sim   simulated RGB-D world and move_base stand-in for tests and the demo

The catkin-generated modules (``followme.msg``, ``followme.srv``, ``followme.cfg``) live in the
workspace's devel space (``.ws/devel/lib/python3/dist-packages/followme``). Whichever of the two
``followme`` directories Python finds first (the devel one when ``.ws/devel/setup.bash`` is
sourced, this source one when running from the repository root), ``pkgutil.extend_path`` below and
catkin's generated ``__init__.py`` make the other's subpackages importable too.
"""
import pkgutil

__path__ = pkgutil.extend_path(__path__, __name__)

__version__ = "0.1.0"
