"""followme.ros.params.private_param against a stand-in parameter server (rospy.get_param)."""
import pytest
import rospy

from followme.ros.params import private_param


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
