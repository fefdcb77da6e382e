"""The common start of every followme node: init, core logging to rosout, a fatal bad start.

Each node's ``main()`` is ``node = start_node("name", NodeClass)`` followed by what that node
does (usually ``rospy.spin()``). A constructor that raises (a bad ``~param``, a missing model or
weights file, a corrupt gesture model) ends the process with one FATAL line on rosout naming the
problem and exit status 2, so roslaunch shows why the node died. Backends built from a ``*_params``
dict go through :func:`configured`, so that line names the parameter. Configuration errors are
ValueError / OSError (the backends check their arguments and raise those); anything else is a bug
and keeps its traceback.
"""
import logging
import sys

import rospy

from followme.core.time_sanity import ClockCatchUp
from followme.ros.rosout_logging import route_core_logging

#: what a node constructor raises for bad configuration (not for bugs: those keep their traceback)
CONFIGURATION_ERRORS = (ValueError, FileNotFoundError, OSError)


def start_node(name, factory, *args, **kwargs):
    """``rospy.init_node(name)``, core logging routed to rosout, then ``factory(*args, **kwargs)``."""
    rospy.init_node(name)
    route_core_logging(logging.INFO)
    try:
        return factory(*args, **kwargs)
    except CONFIGURATION_ERRORS as exc:
        rospy.logfatal("%s: %s", rospy.get_name(), exc)
        sys.exit(2)


def configured(param, factory, *args, **kwargs):
    """``factory(*args, **kwargs)`` for the backend that ``~param`` configures: a configuration error
    (ValueError, OSError) is re-raised as a ValueError naming ``~param``, so the FATAL line says which
    parameter to fix (``~segmenter_params: model_path: no ONNX model at None ...``)."""
    try:
        return factory(*args, **kwargs)
    except CONFIGURATION_ERRORS as exc:
        raise ValueError(f"~{param}: {exc}") from exc


def clock_catch_up(tolerance):
    """A :class:`~followme.core.time_sanity.ClockCatchUp` on this node's ROS clock: under
    /use_sim_time it waits (wall-bounded) for the node's own /clock subscription to reach a stamp."""
    def said(ahead, waited, caught_up):
        rospy.loginfo_throttle(10.0, f"{rospy.get_name()}: a stamp {ahead:.3f} s ahead of this node's /clock: "
                               + (f"the clock caught up in {waited:.3f} s" if caught_up else
                                  f"not caught up within {waited:.3f} s (judged as it is)"))
    return ClockCatchUp(rospy.get_time, bool(rospy.get_param("/use_sim_time", False)), tolerance, on_wait=said)
