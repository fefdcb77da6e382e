"""The common start of every followme node: a master that answers, init, logging, a fatal bad start.

Each node's ``main()`` is ``node = start_node("name", NodeClass)`` followed by what that node
does (usually ``rospy.spin()``). Before ``rospy.init_node`` it asks the ROS master for its pid,
bounded to :data:`MASTER_TIMEOUT` seconds: with no master at ``ROS_MASTER_URI`` (or a malformed
URI, or a host that does not resolve or answer) the process prints one FATAL line naming the URI
and what to do and exits with status 2, no traceback. ``rospy.init_node`` itself is bounded by
:data:`INIT_TIMEOUT` and fails the same way (something answered that registers nothing, the
master went away). :func:`command_line_params` reads a node's ``_name:=value`` arguments with no
master at all (setup_check_node's ``_once:=true``). A constructor that
raises (a bad ``~param``, a missing model or weights file, a corrupt gesture model) ends the
process the same way, the line on rosout naming the problem, so roslaunch shows why the node
died. Backends built from a ``*_params`` dict go through :func:`configured`, so that line names the
parameter. Configuration errors are ValueError / OSError (the backends check their arguments and
raise those); anything else is a bug and keeps its traceback.
"""
import http.client
import logging
import os
import socket
import sys
import threading
import time
import xml.parsers.expat
import xmlrpc.client
from urllib.parse import urlsplit

import rosgraph
import rospy
import rospy.client
import yaml

from followme.core.time_sanity import ClockCatchUp
from followme.ros.rosout_logging import route_core_logging

#: what a node constructor raises for bad configuration (not for bugs: those keep their traceback)
CONFIGURATION_ERRORS = (ValueError, FileNotFoundError, OSError)

#: s, the longest the master check before ``rospy.init_node`` waits for an answer
MASTER_TIMEOUT = 3.0

#: s, the longest ``rospy.init_node`` may take once the master answered (it registers there)
INIT_TIMEOUT = 30.0

#: what to do when no master answers
START_A_MASTER = "start roscore, or use roslaunch, which starts one"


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


def master_uri():
    """``(uri, where it comes from)``: a ``__master:=`` argument, ROS_MASTER_URI or the default."""
    uri = rosgraph.get_master_uri()  # ValueError for an empty __master:=
    if any(arg.startswith("__master:=") for arg in sys.argv):
        return uri, "__master:="
    given = rosgraph.ROS_MASTER_URI in os.environ
    return uri, "ROS_MASTER_URI" if given else "ROS_MASTER_URI unset"


def master_problem(uri=None, source="ROS_MASTER_URI", timeout=MASTER_TIMEOUT):
    """'' when a ROS master at ``uri`` (default: :func:`master_uri`) answers ``getPid`` within
    ``timeout`` s, else one sentence naming the URI, what is wrong and what to do."""
    try:
        if uri is None:
            uri, source = master_uri()
        parts = urlsplit(uri)
        parts.port  # noqa: B018 (ValueError for a port that is not a number)
    except ValueError as exc:
        return f"the ROS master URI is malformed ({exc}): set ROS_MASTER_URI=http://HOST:PORT"
    if parts.scheme != "http" or not parts.hostname:
        return (f"{source} {uri!r} is not an http://HOST:PORT address: set it like "
                f"ROS_MASTER_URI=http://localhost:11311")
    where = f"no ROS master at {uri} ({source})"
    answer = []

    def ask():
        answer.append(_ask_master(uri, parts.hostname, timeout))

    asking = threading.Thread(target=ask, daemon=True)  # joined with a timeout: a slow DNS too
    asking.start()
    asking.join(timeout + 0.5)
    problem = answer[0] if answer else f"no answer within {timeout:g} s"
    return f"{where}: {problem}; {START_A_MASTER}" if problem else ""


def _ask_master(uri, host, timeout):
    """'' when the master at ``uri`` answers getPid, else what went wrong (a few words)."""
    try:
        master = xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout))
        code, message, _pid = master.getPid("/followme_master_check")
    except socket.gaierror as exc:
        return f"cannot resolve host {host!r} ({exc.strerror})"
    except socket.timeout:
        return f"no answer within {timeout:g} s"
    except ConnectionRefusedError:
        return "connection refused (nothing listens on that port)"
    except OSError as exc:
        return f"cannot connect ({exc.strerror or exc})"
    except (xmlrpc.client.Error, http.client.HTTPException, xml.parsers.expat.ExpatError,
            ValueError) as exc:
        return f"what answers there is not a ROS master ({type(exc).__name__}: {exc})"
    return "" if code == 1 else f"getPid failed ({message})"


class _TimeoutTransport(xmlrpc.client.Transport):
    """An XML-RPC transport whose connections time out (connect, each read) after ``timeout`` s."""

    def __init__(self, timeout):
        super().__init__()
        self.timeout = timeout

    def make_connection(self, host):
        connection = super().make_connection(host)
        connection.timeout = self.timeout
        return connection


def command_line_values(argv=None):
    """``{name: value}`` of the ``_name:=value`` arguments, YAML-typed as rospy reads them; no
    master is contacted. ValueError for a value that is not YAML."""
    argv = sys.argv if argv is None else argv
    try:
        return rospy.client.load_command_line_node_params(argv)
    except rospy.exceptions.ROSInitException as exc:
        for arg in argv:  # name the argument (rospy's message is YAML's, several lines)
            name, _, value = arg.partition(":=")
            try:
                yaml.safe_load(value)
            except yaml.YAMLError as error:
                raise ValueError(f"{name}:={value} is not a YAML value "
                                 f"({getattr(error, 'problem', None) or error})") from exc
        raise ValueError(str(exc)) from exc


def command_line_params(table, argv=None):
    """Every parameter of ``table`` from the ``_name:=value`` arguments
    (:func:`command_line_values`), its default when absent. ValueError naming a bad value or an
    unknown name."""
    given = command_line_values(argv)
    unknown = sorted(set(given) - {p.name for p in table})
    if unknown:
        raise ValueError("unknown parameter " + ", ".join(f"_{name}" for name in unknown)
                         + "; this node takes " + ", ".join(f"_{p.name}" for p in table))
    return {p.name: p.check(given.get(p.name, p.default)) for p in table}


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
