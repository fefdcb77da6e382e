"""Shared pytest set-up: the repository on sys.path, the markers ``ros`` and ``torch``, the real
RGB-D frames.

Markers (``-m "not ros and not torch"`` is ``make test-py38``'s run under the robot's Python 3.8,
which has neither; ``make test`` runs every test):

* ``ros``: needs ROS's Python packages (rospy, rosbag, tf2_ros, cv_bridge, the message packages,
  catkin_pkg), directly or through followme.ros;
* ``torch``: needs torch (optional on Python 3.8).

A test says so with the marker; a module that needs one throughout at its top level
(``pytestmark = pytest.mark.ros``); a test that uses the ``rgbd_frames`` fixture is marked ``ros``
here (:data:`FIXTURE_MARKERS`).
Such a module's imports fail where the marker's package is missing, so it is not even imported
when the ``-m`` expression deselects its markers: :func:`pytest_ignore_collect` reads them from
its source, and the run's summary lists the modules left out that way.
"""

import ast
import os
import sys

import pytest

TEST_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REPO = os.path.dirname(TEST_DIR)
for path in (REPO, TEST_DIR):
    if path not in sys.path:
        sys.path.insert(0, path)

MARKERS = {
    "ros": "needs ROS's Python packages (rospy, rosbag, tf2_ros, cv_bridge, messages, catkin_pkg)",
    "torch": "needs torch (optional on the robot's Python 3.8)",
}
#: fixtures that need a marker's packages: a test that uses one (directly or through another
#: fixture) gets the marker
FIXTURE_MARKERS = {"rgbd_frames": "ros"}
LEFT_OUT = []  # (module path, its markers) of the modules the -m expression kept from importing


def pytest_configure(config):
    for name, text in MARKERS.items():
        config.addinivalue_line("markers", f"{name}: {text}")


def module_markers(path) -> set:
    """The names of ``pytest.mark.X`` in a module's top-level ``pytestmark = ...`` (one or a
    list)."""
    with open(path) as handle:
        tree = ast.parse(handle.read(), str(path))
    names = set()
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            getattr(t, "id", None) == "pytestmark" for t in node.targets
        ):
            values = (
                node.value.elts if isinstance(node.value, (ast.List, ast.Tuple)) else [node.value]
            )
            for value in values:
                while isinstance(value, ast.Call):  # pytest.mark.x(...) -> pytest.mark.x
                    value = value.func
                if isinstance(value, ast.Attribute):
                    names.add(value.attr)
    return names


def selected(expression: str, markers: set) -> bool:
    """Whether a ``-m`` expression selects a test with ``markers``."""
    from _pytest.mark.expression import Expression  # pytest's own -m parser (8.3 and 9)

    return Expression.compile(expression).evaluate(lambda name, **_: name in markers)


def pytest_ignore_collect(collection_path, config):
    expression = config.getoption("markexpr")
    if (
        not expression
        or collection_path.suffix != ".py"
        or not collection_path.name.startswith("test_")
    ):
        return None
    markers = module_markers(collection_path) & set(MARKERS)
    if markers and not selected(expression, markers):
        LEFT_OUT.append((os.path.relpath(str(collection_path), REPO), sorted(markers)))
        return True
    return None


@pytest.hookimpl(tryfirst=True)  # before -m deselects
def pytest_collection_modifyitems(items):
    for item in items:
        for fixture, marker in FIXTURE_MARKERS.items():
            if fixture in getattr(item, "fixturenames", ()):
                item.add_marker(marker)


def pytest_terminal_summary(terminalreporter):
    if LEFT_OUT:
        terminalreporter.write_line(
            f"{len(LEFT_OUT)} test modules not collected (-m deselects their "
            "markers): " + ", ".join(f"{p} [{','.join(m)}]" for p, m in LEFT_OUT)
        )


@pytest.fixture(scope="session")
def rgbd_frames():
    """The five real RGB-D frames of test/data/rgbd as :class:`followme.ros.rgbd_bag.RgbdFrame`
    (read with rosbag and cv_bridge: a test that uses them is marked ``ros``)."""
    import rgbd_bags  # test/rgbd_bags.py

    return rgbd_bags.load_frames()


@pytest.fixture(scope="session")
def person_crop():
    """``person_crop(frame, x0=200, x1=470)``: the masked crop of the person standing in a real
    frame: depth 1.3-2.3 m inside columns x0..x1, masked like the paper."""
    import numpy as np

    from followme.core.perception.reid.base import masked_crop

    def crop(frame, x0=200, x1=470):
        mask = (frame.depth > 1.3) & (frame.depth < 2.3)
        mask[:, :x0] = False
        mask[:, x1:] = False
        ys, xs = np.nonzero(mask)
        return masked_crop(frame.rgb, mask, (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1))

    return crop
