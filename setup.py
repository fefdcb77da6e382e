"""Python package set-up for catkin (``catkin_python_setup()`` in CMakeLists.txt)."""
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(
    packages=["followme", "followme.core", "followme.ros", "followme.sim"],
    package_dir={"": "."},
))
