#!/usr/bin/env python3
"""``make install-check``: followme from a catkin install space alone, without its source tree.

Copies the package (``git ls-files``: tracked and untracked files, not the ignored .venv / .ws) to
a temporary catkin workspace, runs ``catkin_make install`` there and deletes the copied source,
build and devel folders. Then, with only ``install/setup.bash`` sourced (every path into this
repository removed from the environment, a private rosmaster on a free port):

1. ``imports``: followme and catkin's generated followme.msg / .srv / .cfg load from install/,
   every node module imports, none from this repository, and the package root is the install
   space's share/followme;
2. ``launch_files``: every ``$(find followme)/...`` file the installed launch files name exists,
   and ``roslaunch followme followme.launch --dump-params`` resolves (includes, YAML loads);
3. ``setup_check_node``: ``rosrun followme setup_check_node _once:=true`` exits 0;
4. ``gesture_node``: ``rosrun followme gesture_node`` starts with its default model from
   install/share/followme/data.

Prints one line per step and the build time; ``--junit FILE`` writes the steps as JUnit test
cases (``make test`` adds them to its summary). Exit status 1 when a step fails.
"""
import argparse
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
import xmlrpc.client

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PATH_LISTS = ("PATH", "ROS_PACKAGE_PATH", "CMAKE_PREFIX_PATH", "PYTHONPATH", "LD_LIBRARY_PATH",
              "PKG_CONFIG_PATH", "ROSLISP_PACKAGE_DIRECTORIES")
NODE_MODULES = ("followme.ros.perception.node", "followme.ros.follower.node",
                "followme.ros.gestures.node", "followme.ros.gestures.recorder",
                "followme.ros.setup_check_node")
FIND = re.compile(r"\$\(find followme\)/([^\"'<>\s]+)")
TAIL = 3000


class Step:
    """One check: a name, its outcome and what it printed."""

    def __init__(self, name):
        self.name, self.ok, self.message, self.output, self.seconds = name, None, "", "", 0.0


def clean_environment(python):
    """os.environ without any path into this repository (no devel space, no source on sys.path)."""
    env = dict(os.environ)
    repo = os.path.realpath(REPO)
    for name in PATH_LISTS:
        kept = [p for p in env.get(name, "").split(os.pathsep)
                if p and not (os.path.realpath(p) + os.sep).startswith(repo + os.sep)]
        env[name] = os.pathsep.join(kept)
    # the installed scripts start with `#!/usr/bin/env python3` (catkin_install_python):
    # the environment's Python runs them, here the one the package was built for (a venv
    # holds no source)
    env["PATH"] = os.pathsep.join([os.path.dirname(python), env["PATH"], "/usr/bin", "/bin"])
    for name in ("ROS_MASTER_URI", "PYTHONHOME"):
        env.pop(name, None)
    env["INSTALL_CHECK_PYTHON"] = python
    return env


def copy_package(destination):
    """The package's files (git's view: tracked + untracked, not ignored) under ``destination``."""
    listing = subprocess.run(["git", "ls-files", "-z", "--cached", "--others",
                              "--exclude-standard"],
                             cwd=REPO, check=True, stdout=subprocess.PIPE).stdout.decode()
    for rel in filter(None, listing.split("\0")):
        source = os.path.join(REPO, rel)
        if not os.path.lexists(source) or os.path.isdir(source):   # deleted, or a submodule
            continue
        target = os.path.join(destination, rel)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copy2(source, target, follow_symlinks=False)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def in_install(setup, command, env, timeout):
    """``command`` in bash with ``setup`` sourced; (returncode, output)."""
    try:
        done = subprocess.run(["bash", "-c", f"source {setup} && {command}"], env=env,
                              timeout=timeout, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              cwd=os.path.dirname(setup))
        return done.returncode, done.stdout.decode(errors="replace")
    except subprocess.TimeoutExpired as exc:
        return 124, ((exc.stdout or b"").decode(errors="replace")
                     + f"\n(timed out after {timeout} s)")


IMPORTS = """
import importlib, os, sys
install = sys.argv[1]
import followme
from followme.cfg import FollowerConfig, GesturesConfig, PerceptionConfig
from followme.msg import TargetStatus
from followme.srv import Calibrate, Profile
from followme.package_data import package_root
for name in sys.argv[2:]:
    importlib.import_module(name)
outside = sorted({m.__name__.split(".")[0] + ": " + m.__file__ for m in list(sys.modules.values())
                  if getattr(m, "__file__", None) and m.__name__.startswith("followme")
                  and not os.path.realpath(m.__file__).startswith(install + os.sep)})
assert not outside, "modules not from the install space: " + ", ".join(outside)
assert package_root() == os.path.join(install, "share", "followme"), (
    "package root " + package_root())
print("followme from", os.path.dirname(followme.__file__), "; package root", package_root())
"""


def check_imports(setup, install, env):
    script = os.path.join(os.path.dirname(install), "check_imports.py")
    with open(script, "w") as f:
        f.write(IMPORTS)
    rc, out = in_install(setup,
                         f'"$INSTALL_CHECK_PYTHON" {script} {install} {" ".join(NODE_MODULES)}',
                         env, 180)
    return rc == 0, out


def check_launch_files(setup, install, env):
    share = os.path.join(install, "share", "followme")
    missing, named = [], set()
    for name in sorted(os.listdir(os.path.join(share, "launch"))):
        with open(os.path.join(share, "launch", name)) as f:
            for rel in FIND.findall(f.read()):
                if "$(" not in rel:
                    named.add(rel)
                    if not os.path.exists(os.path.join(share, rel)):
                        missing.append(f"launch/{name}: $(find followme)/{rel}")
    rc, out = in_install(setup, "roslaunch followme followme.launch --dump-params", env, 120)
    out = f"{len(named)} files named by the launch files: {', '.join(sorted(named))}\n" + out
    if missing:
        out = "missing: " + "; ".join(missing) + "\n" + out
    return rc == 0 and not missing, out


def check_setup_check(setup, install, env):
    rc, out = in_install(setup, "rosrun followme setup_check_node _once:=true", env, 180)
    root = os.path.join(install, "share", "followme")
    return rc == 0 and f"package files: {root}" in out, out


def check_gesture_node(setup, install, env, timeout=90):
    """gesture_node logs its model path once the classifier loaded and its interfaces are up."""
    model = os.path.join(install, "share", "followme", "data", "gestures", "gesture_svm.onnx")
    proc = subprocess.Popen(["bash", "-c", f"source {setup} && exec rosrun followme gesture_node"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=install,
                            start_new_session=True)
    lines, ok, deadline = [], False, time.time() + timeout
    try:
        os.set_blocking(proc.stdout.fileno(), False)
        buffer = b""
        while time.time() < deadline and proc.poll() is None and not ok:
            chunk = proc.stdout.read() or b""
            buffer += chunk
            ok = f"gesture_node: model {model}".encode() in buffer
            if not chunk:
                time.sleep(0.2)
        lines.append(buffer.decode(errors="replace"))
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    if not ok:
        lines.append(f"(no 'gesture_node: model {model}' line within {timeout} s; "
                     f"exit status {proc.returncode})")
    return ok, "".join(lines)


def wait_for_master(uri, timeout=30):
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            xmlrpc.client.ServerProxy(uri).getPid("/install_check")
            return True
        except OSError:
            time.sleep(0.2)
    return False


def write_junit(path, steps, seconds):
    suite = ET.Element("testsuite", name="install_check", tests=str(len(steps)),
                       time=f"{seconds:.1f}", failures=str(sum(not s.ok for s in steps)),
                       errors="0")
    for step in steps:
        case = ET.SubElement(suite, "testcase", classname="install_check", name=step.name,
                             time=f"{step.seconds:.1f}")
        if not step.ok:
            ET.SubElement(case, "failure",
                          message=step.message or "failed").text = step.output[-TAIL:]
        ET.SubElement(case, "system-out").text = step.output[-TAIL:]
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    ET.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--python", default=sys.executable, help="the Python the nodes run with "
                        "(catkin's PYTHON_EXECUTABLE; default: this one)")
    parser.add_argument("--junit", help="write the steps as JUnit XML test cases here")
    parser.add_argument("--keep", action="store_true",
                        help="keep the temporary workspace (its path is printed)")
    args = parser.parse_args(argv)

    start = time.time()
    args.python = os.path.abspath(args.python)
    env = clean_environment(args.python)
    root = tempfile.mkdtemp(prefix="followme_install_check_")
    ws, install = os.path.join(root, "ws"), os.path.join(root, "ws", "install")
    setup = os.path.join(install, "setup.bash")
    steps = [Step(n) for n in ("build_install", "imports", "launch_files", "setup_check_node",
                               "gesture_node")]
    master = None
    try:
        build = steps[0]
        t0 = time.time()
        copy_package(os.path.join(ws, "src", "followme"))
        log = os.path.join(root, "catkin_make.log")
        with open(log, "w") as f:
            rc = subprocess.call(["catkin_make", "-C", ws, "install",
                                  f"-DPYTHON_EXECUTABLE={args.python}",
                                  "-DCATKIN_ENABLE_TESTING=OFF", "-DCMAKE_BUILD_TYPE=Release"],
                                 cwd=ws, env=dict(env, PWD=ws), stdout=f, stderr=subprocess.STDOUT)
        build.seconds = time.time() - t0
        build.output = open(log).read()
        build.ok = rc == 0 and os.path.isfile(setup)
        build.message = f"catkin_make install: exit status {rc}" if not build.ok else ""
        print(f"install-check: catkin_make install {'ok' if build.ok else 'FAILED'} "
              f"in {build.seconds:.1f} s")
        for name in ("src", "build", "devel"):
            shutil.rmtree(os.path.join(ws, name), ignore_errors=True)

        port = free_port()
        env.update(ROS_MASTER_URI=f"http://127.0.0.1:{port}",
                   ROS_HOME=os.path.join(root, "ros_home"))
        if build.ok:
            master = subprocess.Popen(["rosmaster", "--core", "-p", str(port)], env=env, cwd=root,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True)
            if not wait_for_master(env["ROS_MASTER_URI"]):
                build.ok, build.message = False, "rosmaster did not come up"
        checks = (check_imports, check_launch_files, check_setup_check, check_gesture_node)
        for step, check in zip(steps[1:], checks):
            if not build.ok:
                step.ok, step.message, step.output = (
                    False, "not run: the install space was not built", "")
                continue
            t0 = time.time()
            try:
                step.ok, step.output = check(setup, install, env)
            except Exception as exc:   # a broken check is a failed step, reported like the others
                step.ok, step.output = False, f"{type(exc).__name__}: {exc}"
            step.seconds = time.time() - t0
            if not step.ok:
                step.message = f"{step.name} failed from the install space"
    finally:
        if master is not None:
            os.killpg(master.pid, signal.SIGTERM)
            master.wait()
        if args.keep:
            print(f"install-check: workspace kept in {root}")
        else:
            shutil.rmtree(root, ignore_errors=True)

    total = time.time() - start
    for step in steps:
        print(f"install-check: {step.name:18s} {'ok' if step.ok else 'FAILED'} "
              f"({step.seconds:.1f} s)")
        if not step.ok:
            print("\n".join("    " + line for line in step.output[-TAIL:].splitlines()))
    failed = sum(not s.ok for s in steps)
    print(f"install-check: {len(steps) - failed} passed, {failed} failed in {total:.1f} s "
          f"(catkin_make install {steps[0].seconds:.1f} s)")
    if args.junit:
        write_junit(args.junit, steps, total)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
