"""Python package set-up for catkin (``catkin_python_setup()`` in CMakeLists.txt).

Every subpackage of ``followme`` (core, ros, sim, tools and theirs) goes to the install space's
dist-packages; the generated ``followme.msg`` / ``followme.srv`` / ``followme.cfg`` join them there.
"""
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import find_packages, setup

setup(**generate_distutils_setup(
    packages=find_packages(include=["followme", "followme.*"]),
    package_dir={"": "."},
))
