"""Every node's PARAMETERS table against what sets them: config/*.yaml, launch files, .cfg.

The table (:class:`followme.ros.params.Param`) is the single source of defaults. These tests keep
the other places honest: a key in a config YAML or a ``<param>`` in a launch file that the table
does not declare would be silently ignored by the node; a dynamic_reconfigure .cfg whose default
differs from the table would overwrite the table's default at start (the reconfigure server starts
from the .cfg's default when the parameter is unset), and one whose limits differ would clamp a
start value silently. ``~t_exp`` has one default for perception and follower; ``~camera_fov`` and
``~camera_range`` are declared alike by every node that has them (followme.ros.camera_view).
"""
import glob
import importlib
import math
import os
import re
import sys
import types

import pytest
import yaml

from followme.core.target.filter import T_EXP_DEFAULT
from followme.ros.params import Param

pytestmark = pytest.mark.ros   # imports ROS packages

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

#: the product's nodes: each must declare a table
PRODUCT_NODES = ("followme.ros.perception.node", "followme.ros.follower.node",
                 "followme.ros.gestures.node", "followme.ros.gestures.recorder",
                 "followme.ros.setup_check_node", "followme.ros.status.node",
                 "followme.ros.laser.node")
#: the simulator's nodes: checked like the product's once they declare a table (being converted)
SIM_NODES = ("followme.ros.sim.sim_node", "followme.ros.sim.scenario_director",
             "followme.ros.sim.scenario_monitor")
#: config/<file> -> the node module whose private namespace the launch files load it into
CONFIG_FILES = {"perception.yaml": "followme.ros.perception.node",
                "follower.yaml": "followme.ros.follower.node",
                "gestures.yaml": "followme.ros.gestures.node",
                "sim.yaml": "followme.ros.sim.sim_node",
                "laser.yaml": "followme.ros.laser.node"}
#: live parameters whose reconfigure server starts from the backend's value, not the .cfg default
BACKEND_STARTED = {("followme.ros.perception.node", "detection_score")}
CFG_KINDS = {"double_t": float, "int_t": int, "bool_t": bool, "str_t": str}


def table(module_name):
    """The module's PARAMETERS, or None when it declares none."""
    return getattr(importlib.import_module(module_name), "PARAMETERS", None)


def tables():
    """module name -> {name: Param} for every product node and every simulator node."""
    found = {name: table(name) for name in PRODUCT_NODES + SIM_NODES}
    return {name: {p.name: p for p in params} for name, params in found.items()
            if params is not None}


def declared(module_name):
    params = tables().get(module_name)
    if params is None:
        pytest.fail(f"{module_name} declares no PARAMETERS table")
    return params


# The tables themselves --------------------------------------------------------------------------

@pytest.mark.parametrize("module_name", PRODUCT_NODES + SIM_NODES)
def test_every_node_declares_a_table(module_name):
    params = table(module_name)
    assert isinstance(params, tuple) and params, \
        f"{module_name}.PARAMETERS must be a non-empty tuple of Param"
    assert all(isinstance(p, Param) for p in params)
    names = [p.name for p in params]
    assert len(names) == len(set(names)), f"{module_name}: a parameter is declared twice"


def test_every_default_passes_its_own_check():
    for module_name, params in tables().items():
        for p in params.values():
            if p.default is None:      # no default: the parameter is required
                with pytest.raises(ValueError, match=f"~{p.name}"):
                    p.check(None)
                continue
            try:
                value = p.check(p.default)
            except ValueError as exc:
                pytest.fail(f"{module_name} ~{p.name}: the default fails its own check: {exc}")
            assert value == p.default and type(value) is p.kind, f"{module_name} ~{p.name}"
            assert p.doc, f"{module_name} ~{p.name} has no doc line"


def test_t_exp_has_one_default_for_perception_and_follower():
    for module_name in ("followme.ros.perception.node", "followme.ros.follower.node"):
        assert declared(module_name)["t_exp"].default == T_EXP_DEFAULT, module_name


#: the nodes that need the camera's view (the search, the laser's in-view test, the rviz wedge)
CAMERA_NODES = ("followme.ros.follower.node", "followme.ros.laser.node", "followme.ros.status.node")


def test_the_camera_parameters_are_declared_alike_by_every_node_that_has_them():
    from followme.ros.camera_view import CAMERA_PARAMETERS
    shared = {p.name: p for p in CAMERA_PARAMETERS}
    assert set(shared) == {"camera_fov", "camera_range"}
    having = {name for name, params in tables().items() if set(shared) & set(params)}
    assert having == set(CAMERA_NODES), "a camera node declares both, from camera_view"
    for module_name in CAMERA_NODES:
        params = declared(module_name)
        for name, p in shared.items():
            assert params[name] == p, f"{module_name} ~{name}: {params[name]!r}, not {p!r}"
    # 0 is "from camera_info", never a fixed fov; a pinhole camera sees less than half a turn
    assert shared["camera_fov"].default == 0.0 and shared["camera_fov"].check(0.0) == 0.0
    for bad in (-0.1, 3.2):
        with pytest.raises(ValueError, match="camera_fov"):
            shared["camera_fov"].check(bad)
    with pytest.raises(ValueError, match="camera_range"):
        shared["camera_range"].check(0.0)


# config/*.yaml ----------------------------------------------------------------------------------

def test_every_config_file_has_a_node():
    files = {os.path.basename(p) for p in glob.glob(os.path.join(REPO, "config", "*.yaml"))}
    assert files == set(CONFIG_FILES), "map every config/*.yaml to its node in CONFIG_FILES"


@pytest.mark.parametrize("config", sorted(CONFIG_FILES))
def test_every_config_key_is_declared_and_valid(config):
    params = declared(CONFIG_FILES[config])
    with open(os.path.join(REPO, "config", config)) as f:
        overrides = yaml.safe_load(f) or {}
    assert isinstance(overrides, dict), f"config/{config} must be a mapping"
    for key, value in overrides.items():
        assert key in params, \
            f"config/{config}: '{key}' is not a parameter of {CONFIG_FILES[config]}"
        params[key].check(value)
    # perception and follower take ~t_exp from one place: launch/followme.launch's t_exp arg
    assert "t_exp" not in overrides, f"config/{config} sets t_exp: use followme.launch's t_exp arg"


# launch files -----------------------------------------------------------------------------------

def script_modules():
    """scripts/<type> -> the followme module whose main() it runs."""
    modules = {}
    for path in glob.glob(os.path.join(REPO, "scripts", "*")):
        with open(path) as f:
            match = re.search(r"^from (followme\.[\w.]+) import main$", f.read(), re.M)
        if match:
            modules[os.path.basename(path)] = match.group(1)
    return modules


LAUNCH_FILES = sorted(os.path.relpath(p, REPO)
                      for p in glob.glob(os.path.join(REPO, "launch", "*.launch"))
                      + glob.glob(os.path.join(REPO, "test", "rostest", "*.test")))


@pytest.fixture(scope="module")
def roslaunch_config():
    config = pytest.importorskip("roslaunch.config")
    rospkg = pytest.importorskip("rospkg")
    try:
        rospkg.RosPack().get_path("followme")
    except rospkg.ResourceNotFound:
        pytest.skip("followme is not on ROS_PACKAGE_PATH (source .ws/devel/setup.bash)")
    # (file, argv): roslaunch's own loader, its args as on the command line (name:=value)
    return lambda path, args=(): config.load_config_default(
        [(os.path.join(REPO, path), ["roslaunch", *args])], None, verbose=False)


@pytest.mark.parametrize("path", LAUNCH_FILES)
def test_every_launch_parameter_of_a_node_is_declared(roslaunch_config, path):
    """Each ~param a launch file gives a followme node (YAML loads, <param>, <rosparam>) is in
    its table."""
    config, modules, all_tables = roslaunch_config(path), script_modules(), tables()
    for node in config.nodes:
        module_name = modules.get(node.type) if node.package == "followme" else None
        if module_name not in all_tables:
            continue
        prefix = (node.namespace.rstrip("/") + "/" + node.name + "/")
        for full, param in config.params.items():
            if not full.startswith(prefix):
                continue
            key = full[len(prefix):].split("/")[0]
            assert key in all_tables[module_name], \
                f"{path}: ~{key} of {prefix[:-1]} is not declared by {module_name}"
            if "/" not in full[len(prefix):]:
                all_tables[module_name][key].check(param.value)


def test_followme_launch_gives_perception_and_follower_one_t_exp(roslaunch_config):
    names = ("/followme/perception/t_exp", "/followme/follower/t_exp")
    config = roslaunch_config("launch/followme.launch", ["t_exp:=2.5"])
    assert [config.params[n].value for n in names] == [2.5, 2.5]
    # unset: neither node gets one, so both take T_EXP_DEFAULT from their tables
    assert not set(names) & set(roslaunch_config("launch/followme.launch").params)


def test_followme_launch_gives_the_camera_nodes_one_camera_view(roslaunch_config):
    nodes = ("/followme/follower/", "/followme/laser/", "/followme/status/")
    args = ["scan:=/scan", "camera_fov:=0.8", "camera_range:=5", "info_topic:=/cam/info"]
    config = roslaunch_config("launch/followme.launch", args)
    for name, value in (("camera_fov", 0.8), ("camera_range", 5.0)):
        assert [config.params[n + name].value for n in nodes] == [value] * 3, name
    # each one reads camera_info where perception does
    remaps = {node.namespace + node.name: dict(node.remap_args) for node in config.nodes}
    for node in ("/followme/perception",) + tuple(n.rstrip("/") for n in nodes):
        assert remaps[node].get("camera/color/camera_info") == "/cam/info", node
    # unset: no node gets one, so each takes the default of followme.ros.camera_view
    unset = roslaunch_config("launch/followme.launch", ["scan:=/scan"]).params
    assert not {n + name for n in nodes for name in ("camera_fov", "camera_range")} & set(unset)


# dynamic_reconfigure .cfg -----------------------------------------------------------------------

def run_cfg(path):
    """(node module, [{name, kind, default, min, max}]) of a .cfg, run with a stand-in generator."""
    added, generated = [], []

    class ParameterGenerator:
        def add(self, name, paramtype, level, description, default=None, min=None, max=None,
                edit_method=""):
            added.append(dict(name=name, kind=CFG_KINDS[paramtype], default=default, min=min,
                              max=max))

        def enum(self, constants, description):
            return constants

        def const(self, name, paramtype, value, description):
            return value

        def generate(self, package, node, name):
            generated.append((package, node, name))
            return 0

    stand_in = types.ModuleType("dynamic_reconfigure.parameter_generator_catkin")
    stand_in.ParameterGenerator = ParameterGenerator
    for kind in CFG_KINDS:
        setattr(stand_in, kind, kind)
    saved = sys.modules.get(stand_in.__name__)
    sys.modules[stand_in.__name__] = stand_in
    try:
        with open(path) as f:
            code = compile(f.read(), path, "exec")
        with pytest.raises(SystemExit) as exit_:
            exec(code, {"__name__": "__main__", "exit": sys.exit})
        assert exit_.value.code == 0
    finally:
        if saved is None:
            del sys.modules[stand_in.__name__]
        else:
            sys.modules[stand_in.__name__] = saved
    (package, node, _name), = generated
    assert package == "followme"
    return CFG_NODE_MODULES.get(node, f"followme.ros.{node}"), added


#: the node name a cfg generates for -> the module of that node
CFG_NODE_MODULES = {"perception_node": "followme.ros.perception.node",
                    "follower_node": "followme.ros.follower.node",
                    "gesture_node": "followme.ros.gestures.node",
                    "laser_node": "followme.ros.laser.node"}
CFG_FILES = sorted(os.path.basename(p) for p in glob.glob(os.path.join(REPO, "cfg", "*.cfg")))


@pytest.mark.parametrize("cfg", CFG_FILES)
def test_cfg_agrees_with_the_table(cfg):
    module_name, live = run_cfg(os.path.join(REPO, "cfg", cfg))
    assert module_name in PRODUCT_NODES + SIM_NODES, \
        f"cfg/{cfg} generates for an unknown node {module_name}"
    params = declared(module_name)
    assert live, f"cfg/{cfg} declares no parameter"
    for entry in live:
        name, where = entry["name"], f"cfg/{cfg} {entry['name']}"
        assert name in params, f"{where} is not declared by {module_name}.PARAMETERS"
        p = params[name]
        assert p.kind is entry["kind"], \
            f"{where}: {entry['kind'].__name__} in the cfg, {p.kind.__name__} in the table"
        if (module_name, name) in BACKEND_STARTED:
            if p.default is not None:
                assert entry["min"] <= p.default <= entry["max"], \
                    f"{where}: table default outside the cfg's limits"
        else:
            assert p.default == entry["default"], \
                f"{where}: default {entry['default']!r} in the cfg, {p.default!r} in the table"
        if p.kind in (int, float):
            # the table's range lies within the cfg's: a start value is rejected, not clamped
            assert p.high is not None and p.high == entry["max"], \
                f"{where}: max {entry['max']!r}, table {p.high!r}"
            assert p.low == entry["min"] or p.low is None and p.positive and entry["min"] <= 0, \
                f"{where}: min {entry['min']!r}, table {p.low!r}"
            assert math.isfinite(entry["min"]) and math.isfinite(entry["max"])
