"""Is a ROS master there? One bounded ``getPid`` call, before ``rospy.init_node``.

:func:`master_problem` asks the master at ``ROS_MASTER_URI`` (or ``__master:=``) for its pid,
bounded to :data:`MASTER_TIMEOUT` seconds (a slow name lookup too), and says in one sentence what
is wrong and what to do: a malformed URI, a host that does not resolve, nothing listening, no
answer, or something that is not a ROS master.
"""
import http.client
import os
import socket
import sys
import threading
import xml.parsers.expat
import xmlrpc.client
from urllib.parse import urlsplit

import rosgraph

#: s the master has to answer (connect and reply); a refused connection fails at once
MASTER_TIMEOUT = 3.0
#: what to do when there is none
START_A_MASTER = "start roscore, or use roslaunch, which starts one"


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
