"""followme.ros.node_start without a ROS master: every node says so in one FATAL line, exit 2.

Each node executable of scripts/ (a script whose module starts a node through ``start_node``) is
run with ROS_MASTER_URI at a free local port, as a user who forgot roscore would; the install
check ``setup_check_node _once:=true`` runs with no master at all (and contacts none). The master
probe itself is checked against a fake master, a port that never answers and malformed URIs.
"""
import ast
import os
import socket
import subprocess
import sys
import threading
import xmlrpc.server
from concurrent.futures import ThreadPoolExecutor

import pytest

from followme.ros import command_line, master_probe
from followme.ros.params import Param

pytestmark = pytest.mark.ros   # imports ROS packages

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPTS = os.path.join(REPO, "scripts")
#: s, for one node executable to import (torch, mediapipe, ...) and stop, on a busy 2-core machine
RUN_TIMEOUT = 300


def node_scripts():
    """The scripts whose ``main`` comes from a module that calls ``start_node``."""
    names = []
    for name in sorted(os.listdir(SCRIPTS)):
        with open(os.path.join(SCRIPTS, name)) as f:
            tree = ast.parse(f.read())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("followme."):
                base = os.path.join(REPO, *node.module.split("."))
                path = base + ".py"
                if not os.path.isfile(path):
                    path = os.path.join(base, "__init__.py")
                with open(path) as f:
                    if "start_node(" in f.read():
                        names.append(name)
                        break
    return names


NODES = node_scripts()


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_script(name, *args, uri, home):
    """``(exit status, stdout, stderr)`` of ``scripts/name args`` with ROS_MASTER_URI at ``uri``."""
    return run([os.path.join("scripts", name), *args], uri, home)


def run(args, uri, home):
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_HOME=str(home), PYTHONUNBUFFERED="1")
    proc = subprocess.run([sys.executable, *args], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=RUN_TIMEOUT)
    return proc.returncode, proc.stdout, proc.stderr


def fake_master(methods):
    """An XML-RPC server on a free local port answering only ``methods`` (name -> function)."""
    server = xmlrpc.server.SimpleXMLRPCServer(("127.0.0.1", 0), logRequests=False)
    for name, function in methods.items():
        server.register_function(function, name)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


@pytest.fixture(scope="module")
def no_master_runs(tmp_path_factory):
    """``{script: (exit status, stdout, stderr, uri)}`` of every node started with no master
    (four at a time: each imports its whole stack)."""
    home = tmp_path_factory.mktemp("ros_home")
    uris = {name: f"http://127.0.0.1:{free_port()}" for name in NODES}
    with ThreadPoolExecutor(max_workers=4) as pool:
        futures = {name: pool.submit(run_script, name, uri=uris[name], home=home) for name in NODES}
        return {name: (*future.result(), uris[name]) for name, future in futures.items()}


def test_the_nodes_are_found():
    assert {"perception_node", "follower_node", "gesture_node", "laser_node", "status_node",
            "sim_node", "scenario_director", "scenario_monitor", "setup_check_node",
            "record_gestures"} <= set(NODES)
    assert "train_gestures" not in NODES and "run_demo" not in NODES


@pytest.mark.parametrize("name", NODES)
def test_node_without_master_says_so_in_one_line(no_master_runs, name):
    status, out, err, uri = no_master_runs[name]
    fatal = [line for line in (out + err).splitlines() if "FATAL" in line]
    assert "Traceback" not in out + err, err
    assert len(fatal) == 1, out + err
    assert f"no ROS master at {uri} (ROS_MASTER_URI): connection refused" in fatal[0]
    assert fatal[0].endswith("start roscore, or use roslaunch, which starts one")
    assert status == 2, out + err


def test_setup_check_once_needs_no_master(tmp_path):
    # A listening socket as ROS_MASTER_URI: the check must not even connect to it.
    with socket.socket() as master:
        master.bind(("127.0.0.1", 0))
        master.listen(8)
        master.setblocking(False)
        uri = f"http://127.0.0.1:{master.getsockname()[1]}"
        status, out, err = run_script("setup_check_node", "_once:=true", uri=uri, home=tmp_path)
        missing = run_script("setup_check_node", "_once:=true",
                             "_model_files:={missing_example: /nonexistent/followme/weights.pt}",
                             uri=uri, home=tmp_path)
        with pytest.raises(BlockingIOError):
            master.accept()
    assert (status, err) == (0, ""), out + err
    assert out.startswith("followme setup check: OK\n  package files: ")
    assert "  numpy 1." in out and "PROBLEM" not in out
    status, out, err = missing
    assert status == 1, out + err
    assert out.startswith("followme setup check: PROBLEMS\n")
    assert "  PROBLEM: missing_example: no file at /nonexistent/followme/weights.pt" in out
    assert "Traceback" not in err


def test_setup_check_once_bad_parameter_is_one_line(tmp_path):
    status, out, err = run_script("setup_check_node", "_once:=true", "_model_file:={w: /x.pt}",
                                  uri=f"http://127.0.0.1:{free_port()}", home=tmp_path)
    assert status == 2 and out == "", out + err
    assert err.count("\n") == 1 and "[FATAL]" in err
    assert "/setup_check: unknown parameter _model_file; this node takes _once, _model_files" in err


def test_a_node_names_a_parameter_that_is_not_yaml(tmp_path):
    status, out, err = run_script("status_node", "_period:=[1,", uri="http://127.0.0.1:1",
                                  home=tmp_path)
    assert (status, out) == (2, ""), out + err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "/status: _period:=[1, is not a YAML value (expected the node content" in err


def test_a_master_that_answers_but_registers_nothing_is_one_line_too(tmp_path):
    # Something that answers getPid (so the probe passes) and nothing else: rospy.init_node would
    # retry forever; the start gives up after INIT_TIMEOUT (here 2 s) with one FATAL line.
    server, uri = fake_master({"getPid": lambda caller: (1, "", 4242)})
    start = ("import sys; from followme.ros import node_start; node_start.INIT_TIMEOUT = 2; "
             "sys.argv[0] = 'setup_check_node'; node_start.start_node('fake', dict)")
    try:
        status, out, err = run(["-c", start], uri, tmp_path)
    finally:
        server.shutdown()
        server.server_close()
    fatal = [line for line in err.splitlines() if "FATAL" in line]
    assert status == 2 and "Traceback" not in err, out + err
    assert fatal == [fatal[0]] and fatal[0].endswith(
        f"/fake: the ROS master at {uri} answered, but rospy.init_node did not return within 2 s; "
        "check that it is a ROS master (roscore) and that it reaches this machine "
        "(ROS_IP / ROS_HOSTNAME)"), err


def test_command_line_params_are_yaml_typed_like_rospy():
    table = (Param("once", False, bool), Param("model_files", {}, dict),
             Param("period", 5.0, positive=True))
    argv = ["setup_check_node", "_once:=true", "_model_files:={w: /a b.pt}", "__name:=x",
            "topic:=/t"]
    assert command_line.command_line_params(table, argv) == {
        "once": True, "model_files": {"w": "/a b.pt"}, "period": 5.0}
    assert command_line.command_line_params(table, ["n", "_period:=2"])["period"] == 2.0
    with pytest.raises(ValueError, match=r"~period must be > 0, got -1\.0"):
        command_line.command_line_params(table, ["n", "_period:=-1"])
    with pytest.raises(ValueError, match=r"_model_files:=\{w: is not a YAML value"):
        command_line.command_line_params(table, ["n", "_model_files:={w:"])
    with pytest.raises(ValueError, match="unknown parameter _perod; this node takes _once, "
                                         "_model_files, _period"):
        command_line.command_line_params(table, ["n", "_perod:=1"])


def test_master_probe_accepts_a_master_that_answers():
    callers = []
    server, uri = fake_master({"getPid": lambda caller: callers.append(caller) or (1, "", 4242)})
    try:
        assert master_probe.master_problem(uri) == ""
    finally:
        server.shutdown()
        server.server_close()
    assert callers == ["/followme_master_check"]


def test_master_probe_does_not_wait_for_a_port_that_never_answers():
    with socket.socket() as silent:  # accepts connections (the backlog), never replies
        silent.bind(("127.0.0.1", 0))
        silent.listen(8)
        uri = f"http://127.0.0.1:{silent.getsockname()[1]}"
        problem = master_probe.master_problem(uri, timeout=0.2)
    assert problem == (f"no ROS master at {uri} (ROS_MASTER_URI): no answer within 0.2 s; "
                       "start roscore, or use roslaunch, which starts one")


@pytest.mark.parametrize("uri, says", [
    ("localhost:11311", "ROS_MASTER_URI 'localhost:11311' is not an http://HOST:PORT address"),
    ("", "ROS_MASTER_URI '' is not an http://HOST:PORT address"),
    ("http://localhost:port", "the ROS master URI is malformed (Port could not be cast"),
])
def test_master_probe_names_a_bad_uri(uri, says):
    assert master_probe.master_problem(uri).startswith(says)


def test_master_probe_names_a_host_that_does_not_resolve():
    problem = master_probe.master_problem("http://no-such-host.invalid:11311", timeout=0.5)
    where = "no ROS master at http://no-such-host.invalid:11311 (ROS_MASTER_URI): "
    # the lookup fails, or (a resolver that does not answer) is cut off at the probe's timeout
    assert (problem.startswith(where + "cannot resolve host 'no-such-host.invalid' (")
            or problem.startswith(where + "no answer within 0.5 s")), problem
