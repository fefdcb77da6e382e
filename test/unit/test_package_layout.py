"""The catkin package: manifest, scripts and the Python package agree with each other."""
import ast
import os

import pytest
from catkin_pkg.package import parse_package

import followme

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_manifest_is_format_3_and_matches_the_python_package():
    package = parse_package(os.path.join(REPO, "package.xml"))
    assert package.package_format == 3
    assert package.name == "followme"
    assert package.version == followme.__version__
    run_deps = {d.name for d in package.exec_depends}
    for needed in ("rospy", "tf2_ros", "actionlib", "cv_bridge", "message_filters", "move_base_msgs"):
        assert needed in run_deps


SCRIPTS = sorted(os.listdir(os.path.join(REPO, "scripts")))


@pytest.mark.parametrize("name", SCRIPTS)
def test_script_is_executable_python_that_imports_an_existing_module(name):
    path = os.path.join(REPO, "scripts", name)
    assert os.access(path, os.X_OK), f"{name} is not executable"
    with open(path) as f:
        source = f.read()
    assert source.startswith("#!/usr/bin/env python3"), f"{name}: catkin_install_python needs python"
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("followme"):
            rel = node.module.replace(".", os.sep)
            assert os.path.exists(os.path.join(REPO, rel + ".py")) or \
                os.path.isdir(os.path.join(REPO, rel)), f"{name} imports missing {node.module}"


def test_every_core_module_is_ros_free():
    core = os.path.join(REPO, "followme", "core")
    banned = ("rospy", "tf2_ros", "tf2_geometry_msgs", "cv_bridge", "actionlib", "message_filters")
    for name in os.listdir(core):
        if not name.endswith(".py"):
            continue
        tree = ast.parse(open(os.path.join(core, name)).read())
        for node in ast.walk(tree):
            modules = []
            if isinstance(node, ast.Import):
                modules = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                modules = [node.module]
            for module in modules:
                top = module.split(".")[0]
                assert top not in banned and not top.endswith("_msgs") and not top.endswith("_srvs"), \
                    f"followme/core/{name} imports {module}"
