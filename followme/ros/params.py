"""Reading a node's private parameters: one ``~name`` at a time, type-checked and range-checked.

Every node reads each ``~param`` once at start through :func:`private_param`; a wrong type or an
out-of-range value is a ValueError naming the parameter, which :func:`followme.ros.node_start.start_node`
turns into one FATAL line and exit status 2.
"""
import math

import rospy

_KIND_NAMES = {float: "a number", int: "an integer", bool: "a boolean (true / false)", str: "a string",
               dict: "a dict", list: "a list"}


def _coerce(name, value, kind):
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if isinstance(value, bool) and kind is not bool or not isinstance(value, kind):
        raise ValueError(f"~{name} must be {_KIND_NAMES.get(kind, kind.__name__)}, got {value!r}")
    if kind is float and not math.isfinite(value):
        raise ValueError(f"~{name} must be finite, got {value!r}")
    return value


def private_param(name, default, kind=float, low=None, high=None, positive=False, choices=None):
    """``~name`` (``default`` when unset) as ``kind``, within [low, high], > 0 with ``positive``,
    one of ``choices``; a non-empty string for ``kind=str``. ValueError names ``~name``."""
    value = _coerce(name, rospy.get_param("~" + name, default), kind)
    if kind is str and not value:
        raise ValueError(f"~{name} must not be empty")
    if choices is not None and value not in choices:
        raise ValueError("~{} must be one of {}, got {!r}".format(name, ", ".join(map(repr, choices)), value))
    if positive and not value > 0:
        raise ValueError(f"~{name} must be > 0, got {value!r}")
    if low is not None and value < low or high is not None and value > high:
        raise ValueError("~{} must be in [{}, {}], got {!r}".format(name, "-inf" if low is None else low,
                                                             "inf" if high is None else high, value))
    return value
