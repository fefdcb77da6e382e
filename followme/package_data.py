"""Where the package's shipped files are: config/, data/, launch/, test/scenarios.

Found through ROS the way roslaunch finds them (rospkg: the package's share directory in an
install space, or the source folder in a devel space), with the source tree next to this module
as the fallback when ROS is not set up (unit tests, tools run from a clone). So a robot built with
``catkin_make install`` (or a .deb) finds its gesture model and configs without the source tree.
"""
import functools
import os

PACKAGE = "followme"
_SOURCE_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@functools.lru_cache(maxsize=1)
def package_root() -> str:
    """The folder that holds the package's package.xml, config/ and data/."""
    try:
        import rospkg

        path = rospkg.RosPack().get_path(PACKAGE)
        if os.path.isfile(os.path.join(path, "package.xml")):
            return path
    except Exception:  # rospkg missing, ROS_PACKAGE_PATH unset, package not found
        pass
    return _SOURCE_ROOT


def share_path(*parts: str) -> str:
    """``<package root>/<parts...>``,
    e.g. ``share_path("data", "gestures", "gesture_svm.onnx")``."""
    return os.path.join(package_root(), *parts)
