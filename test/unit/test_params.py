"""followme.ros.params (Param, read_params, private_param) against a stand-in rospy.get_param."""
import math

import pytest
import rospy

from followme.ros.params import Param, param_table_doc, private_param, read_params

pytestmark = pytest.mark.ros   # imports ROS packages


@pytest.fixture
def server(monkeypatch):
    values = {}
    monkeypatch.setattr(rospy, "get_param", lambda name, default=None: values.get(name, default))
    return values


def test_defaults_and_coercion(server):
    assert private_param("rate", 10.0) == 10.0
    server["~rate"] = 5                              # an int where a float is wanted is fine
    assert private_param("rate", 10.0) == 5.0 and isinstance(private_param("rate", 10.0), float)
    server["~xi"] = 7
    assert private_param("xi", 5, int, low=1) == 7


@pytest.mark.parametrize("name, value, kwargs, message", [
    ("rate", "fast", {}, "~rate must be a number"),
    ("rate", True, {}, "~rate must be a number"),
    ("rate", float("nan"), {}, "~rate must be finite"),
    ("rate", -1.0, {"positive": True}, "~rate must be > 0"),
    ("xi", 2.5, {"kind": int}, "~xi must be an integer"),
    ("xi", 0, {"kind": int, "low": 1}, r"~xi must be in \[1, inf\]"),
    ("frame", "", {"kind": str}, "~frame must not be empty"),
    ("mode", "x", {"kind": str, "choices": ("a", "b")}, "~mode must be one of 'a', 'b'"),
    ("flag", 1, {"kind": bool}, "~flag must be a boolean"),
])
def test_bad_values_name_the_parameter(server, name, value, kwargs, message):
    server["~" + name] = value
    kind = kwargs.pop("kind", float)
    with pytest.raises(ValueError, match=message):
        private_param(name, None, kind, **kwargs)


# Param tables and read_params ---------------------------------------------------------------------

TABLE = (
    Param("rate", 10.0, doc="Hz", low=1.0, high=100.0),
    Param("frame", "map", str, "fixed frame"),
    Param("topic", "", str, "optional topic", allow_empty=True),
    Param("xi", 5, int, "frames", low=1),
    Param("mode", "a", str, "mode", choices=("a", "b")),
    Param("flag", False, bool, "a switch"),
    Param("extra", {}, dict, "backend arguments"),
    Param("label", None, str, "required"),
)


def test_read_params_gives_every_declared_default(server):
    server["~label"] = "follow"
    assert read_params(TABLE) == {"rate": 10.0, "frame": "map", "topic": "", "xi": 5, "mode": "a",
                                  "flag": False, "extra": {}, "label": "follow"}


def test_read_params_takes_the_server_values_checked(server):
    server.update({"~rate": 20, "~mode": "b", "~flag": True, "~extra": {"k": 1}, "~label": "wait"})
    params = read_params(TABLE)
    assert params["rate"] == 20.0 and type(params["rate"]) is float
    assert (params["mode"], params["flag"], params["extra"]) == ("b", True, {"k": 1})
    # not in the table: not read (test_params_tables finds such keys)
    server["~undeclared"] = 1
    assert "undeclared" not in read_params(TABLE)


@pytest.mark.parametrize("name, value, message", [
    ("rate", 0.5, r"~rate must be in \[1.0, 100.0\], got 0.5"),
    ("rate", 101.0, r"~rate must be in \[1.0, 100.0\]"),
    ("xi", 0, r"~xi must be in \[1, inf\]"),
    ("mode", "c", "~mode must be one of 'a', 'b', got 'c'"),
    ("frame", "", "~frame must not be empty"),
    ("extra", [1], "~extra must be a dict"),
    ("flag", "yes", "~flag must be a boolean"),
])
def test_read_params_names_the_first_bad_value(server, name, value, message):
    server.update({"~label": "x", "~" + name: value})
    with pytest.raises(ValueError, match=message):
        read_params(TABLE)


def test_a_parameter_without_default_is_required(server):
    with pytest.raises(ValueError, match="~label must be a string, got None"):
        read_params(TABLE)


def test_limits_and_positive_together():
    p = Param("period", 2.0, low=0.0, high=30.0, positive=True)
    assert p.check(30) == 30.0
    with pytest.raises(ValueError, match="~period must be > 0"):
        p.check(0.0)
    with pytest.raises(ValueError, match=r"~period must be in \[0.0, 30.0\]"):
        p.check(31.0)


def test_params_are_frozen_and_documented():
    with pytest.raises(AttributeError):
        TABLE[0].default = 1.0
    doc = param_table_doc(TABLE[:2])
    assert "| `~rate` | float | `10.0` | [1.0, 100.0] | Hz |" in doc
    assert "| `~frame` | str | `'map'` |  | fixed frame |" in doc


# issue 18 #8: rate 1e-9 or server_wait 1e12 were accepted and the node then never acted. Every
# number a product node reads has both limits, so an absurd value is a FATAL at start, not a hang.
NODES = ("followme.ros.perception.node", "followme.ros.follower.node", "followme.ros.gestures.node")


@pytest.mark.parametrize("module_name", NODES)
def test_every_number_of_the_nodes_is_bounded_on_both_sides(module_name):
    import importlib

    for p in importlib.import_module(module_name).PARAMETERS:
        if p.kind not in (int, float) or p.choices is not None:
            continue
        assert p.high is not None and math.isfinite(p.high), (
            f"{module_name} ~{p.name} has no upper limit")
        assert p.low is not None or p.positive, f"{module_name} ~{p.name} has no lower limit"


@pytest.mark.parametrize("module_name, name, value", [
    ("followme.ros.follower.node", "rate", 1e-9),
    ("followme.ros.follower.node", "server_wait", 1e12),
    ("followme.ros.follower.node", "v_max", 3.0),   # issue 18 #4: was clamped to the .cfg's 2.0
    ("followme.ros.follower.node", "target_timeout", 1e9),
    ("followme.ros.perception.node", "calibration_timeout", 1e30),
    ("followme.ros.perception.node", "sync_queue_size", 10 ** 9),
    ("followme.ros.gestures.node", "max_rate", 1e12),
    ("followme.ros.gestures.node", "roi_timeout", math.inf),
])
def test_absurd_values_are_rejected_naming_the_parameter(server, module_name, name, value):
    import importlib

    server["~" + name] = value
    with pytest.raises(ValueError, match=f"~{name} must be"):
        read_params(importlib.import_module(module_name).PARAMETERS)
