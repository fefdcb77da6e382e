"""The common start of every followme node: a master that answers, init, logging, a fatal bad start.

Each node's ``main()`` is ``node = start_node("name", NodeClass)`` followed by what that node
does (usually ``rospy.spin()``). Before ``rospy.init_node`` it asks the ROS master for its pid
(:mod:`followme.ros.master_probe`, bounded in time): with no master at ``ROS_MASTER_URI`` (or a
malformed URI, or a host that does not resolve or answer) the process prints one FATAL line
naming the URI and what to do and exits with status 2, no traceback. ``rospy.init_node`` itself
is bounded by :data:`INIT_TIMEOUT` and fails the same way (something answered that registers
nothing, the master went away). A constructor that raises (a bad ``~param``, a missing model or
weights file, a corrupt gesture model) ends the process the same way, the line on rosout naming
the problem, so roslaunch shows why the node died. Backends built from a ``*_params`` dict go
through :func:`configured`, so that line names the parameter. Configuration errors are
ValueError / OSError (the backends check their arguments and raise those); anything else is a
bug and keeps its traceback.
"""
import logging
import os
import sys
import threading
import time
import xmlrpc.client

import rosgraph
import rospy
import rospy.client

from followme.core.time_sanity import ClockCatchUp
from followme.ros.command_line import command_line_values
from followme.ros.master_probe import master_problem, master_uri
from followme.ros.rosout_logging import route_core_logging

#: what a node constructor raises for bad configuration (not for bugs: those keep their traceback)
CONFIGURATION_ERRORS = (ValueError, FileNotFoundError, OSError)

#: s, the longest ``rospy.init_node`` may take once the master answered (it registers there)
INIT_TIMEOUT = 30.0


def start_node(name, factory, *args, **kwargs):
    """Check the master, ``rospy.init_node(name)``, route core logging to rosout, then
    ``factory(*args, **kwargs)``; a start-up failure that is the environment's fault exits 2 with
    one FATAL line."""
    try:
        command_line_values()  # a ``_x:=`` that is not YAML, named before rospy says it its way
    except ValueError as exc:
        fatal_start(name, exc)
    problem = master_problem()
    if problem:
        fatal_start(name, problem)
    _init_node(name)
    route_core_logging(logging.INFO)
    try:
        return factory(*args, **kwargs)
    except CONFIGURATION_ERRORS as exc:
        rospy.logfatal("%s: %s", rospy.get_name(), exc)
        sys.exit(2)


def _init_node(name):
    """``rospy.init_node(name)`` once the master answered; one FATAL line and exit 2 when it fails
    (the master went away, a ``_x:=`` rospy cannot set) or does not return within
    :data:`INIT_TIMEOUT` s (what answered registers nothing). ``os._exit``: rospy's threads,
    half started, would hold a normal exit."""
    def failed(problem):
        _print_fatal(name, f"the ROS master at {master_uri()[0]} answered, but {problem}")
        os._exit(2)

    watchdog = threading.Timer(INIT_TIMEOUT, failed, (
        f"rospy.init_node did not return within {INIT_TIMEOUT:g} s; check that it is a ROS master "
        f"(roscore) and that it reaches this machine (ROS_IP / ROS_HOSTNAME)",))
    watchdog.daemon = True
    watchdog.start()
    try:
        rospy.init_node(name)
    except (rospy.exceptions.ROSInitException, OSError, xmlrpc.client.Error) as exc:
        failed(f"rospy.init_node failed: {exc}")
    finally:
        watchdog.cancel()


def fatal_start(name, problem):
    """Print ``[FATAL] [time]: name: problem`` (rospy's console format, one line) on stderr and
    exit 2: for failures before ``rospy.init_node``, whose logging is not up yet."""
    _print_fatal(name, problem)
    sys.exit(2)


def _print_fatal(name, problem):
    problem = " ".join(str(problem).split())  # one line, whatever the exception's text
    sys.stdout.flush()
    print(f"[FATAL] [{time.time():.6f}]: {_node_name(name)}: {problem}", file=sys.stderr,
          flush=True)


def _node_name(name):
    """The node's name as ``init_node`` resolves it (``__name:=``, ``__ns:=`` / ROS_NAMESPACE)."""
    try:
        name = rosgraph.names.load_mappings(sys.argv).get("__name", name)
        return rosgraph.names.ns_join(rosgraph.names.get_ros_namespace(), name)
    except Exception:  # a malformed remapping: the plain name still says which node
        return name


def configured(param, factory, *args, **kwargs):
    """``factory(*args, **kwargs)`` for the backend that ``~param`` configures: a configuration
    error (ValueError, OSError) is re-raised as a ValueError naming ``~param``, so the FATAL line
    says which parameter to fix (``~segmenter_params: model_path: no ONNX model at None ...``)."""
    try:
        return factory(*args, **kwargs)
    except CONFIGURATION_ERRORS as exc:
        raise ValueError(f"~{param}: {exc}") from exc


def clock_catch_up(tolerance):
    """A :class:`~followme.core.time_sanity.ClockCatchUp` on this node's ROS clock: under
    /use_sim_time it waits (wall-bounded) for the node's own /clock subscription to reach a
    stamp."""
    def said(ahead, waited, caught_up):
        rospy.loginfo_throttle(
            10.0, f"{rospy.get_name()}: a stamp {ahead:.3f} s ahead of this node's /clock: "
            + (f"the clock caught up in {waited:.3f} s" if caught_up else
               f"not caught up within {waited:.3f} s (judged as it is)"))
    sim_time = bool(rospy.get_param("/use_sim_time", False))
    return ClockCatchUp(rospy.get_time, sim_time, tolerance, on_wait=said)
