#!/usr/bin/env bash
# `make test-py38`: the unit tests that need neither ROS nor torch, under the robot's Python 3.8
# (Ubuntu 20.04 / ROS Noetic) with requirements.txt's python_version < "3.11" pins.
#
#   test/py38/run.sh [--if-present] [--junit FILE]
#
# 1. Finds a Python 3.8: $PYTHON38, then python3.8 on PATH, then pyenv's versions
#    ($PYENV_ROOT or ~/.pyenv), then /usr/bin/python3.8; each candidate is run to check it is 3.8.
#    None found: exit 1 (make test-py38 was asked for and cannot be done), or with --if-present
#    (make test) exit 0 after saying so; --junit then writes one skipped test case, so make test's
#    summary shows the run as skipped, never as passed.
# 2. Makes the venv .venv38 (no system site packages: ROS is not on 3.8 here) and installs
#    requirements.txt without torch (optional: the tests that need it are marked `torch`), the
#    PyYAML that ROS brings on the robot (ROS_PROVIDED) and requirements-nodeps.txt with --no-deps.
#    Idempotent: .venv38/.installed holds the sha256 of both requirement files and this script; an
#    unchanged one skips pip. A failed install exits 1 (and --junit writes one failed test case).
# 3. Runs pytest on test/unit with -m "not ros and not torch" (markers: test/unit/conftest.py).
set -uo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
VENV="$REPO/.venv38"
IF_PRESENT=0
JUNIT=""
while [ $# -gt 0 ]; do
  case "$1" in
    --if-present) IF_PRESENT=1 ;;
    --junit) JUNIT="$2"; shift ;;
    *) echo "usage: $0 [--if-present] [--junit FILE]" >&2; exit 2 ;;
  esac
  shift
done

# One test case in a JUnit file, for a run that never reached pytest: $1 skipped|failure, $2 text.
write_junit() {
  [ -n "$JUNIT" ] || return 0
  mkdir -p "$(dirname "$JUNIT")"
  local text="${2//&/&amp;}"
  text="${text//</&lt;}"
  cat > "$JUNIT" <<EOF
<?xml version="1.0" encoding="utf-8"?>
<testsuites><testsuite name="py38" tests="1"><testcase classname="py38" name="unit_tests_on_python_3.8"><$1 message="$text"/></testcase></testsuite></testsuites>
EOF
}

find_python38() {
  local candidates=() root="${PYENV_ROOT:-$HOME/.pyenv}"
  [ -n "${PYTHON38:-}" ] && candidates+=("$PYTHON38")
  command -v python3.8 >/dev/null 2>&1 && candidates+=("$(command -v python3.8)")
  candidates+=("$root"/versions/3.8*/bin/python3.8 /usr/bin/python3.8)
  local python
  for python in "${candidates[@]}"; do
    [ -x "$python" ] || continue
    # a pyenv shim exists even where 3.8 is not selected: run it to be sure
    if "$python" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 8))' >/dev/null 2>&1; then
      echo "$python"
      return 0
    fi
  done
  return 1
}

if ! PYTHON=$(find_python38); then
  message="no Python 3.8 found (\$PYTHON38, python3.8 on PATH, pyenv versions, /usr/bin): the Python 3.8 unit run did not run"
  echo "[py38] $message"
  if [ "$IF_PRESENT" = 1 ]; then
    write_junit skipped "$message"
    exit 0
  fi
  exit 1
fi
echo "[py38] $PYTHON ($("$PYTHON" -c 'import platform; print(platform.python_version())'))"

# What ROS Noetic brings on the robot (apt, not requirements.txt) that ROS-free code imports:
# Ubuntu 20.04's python3-yaml is PyYAML 5.3.1 (followme.sim reads the scenario YAML with it), ROS's
# python3-catkin-pkg 0.5.2 (package.xml: the layout and licence tests).
ROS_PROVIDED=("PyYAML==5.3.1" "catkin_pkg==0.5.2")

KEY=$(cat "$REPO/requirements.txt" "$REPO/requirements-nodeps.txt" "${BASH_SOURCE[0]}" | sha256sum | cut -d' ' -f1)
STAMP="$VENV/.installed"
if [ "$(cat "$STAMP" 2>/dev/null)" != "$KEY" ]; then
  echo "[py38] venv: $VENV (pip log: $VENV/pip.log)"
  [ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV" || { write_junit failure "python3.8 -m venv failed"; exit 1; }
  # torch is optional on 3.8 (the tests that need it are marked `torch`): the pins without it
  grep -v -E '^torch[=<> ;]' "$REPO/requirements.txt" > "$VENV/requirements-no-torch.txt"
  if ! { "$VENV/bin/python" -m pip install --disable-pip-version-check -r "$VENV/requirements-no-torch.txt" \
           "${ROS_PROVIDED[@]}" \
         && "$VENV/bin/python" -m pip install --disable-pip-version-check --no-deps \
              -r "$REPO/requirements-nodeps.txt"; } > "$VENV/pip.log" 2>&1; then
    grep -v 'is ignored: it is neither' "$VENV/pip.log" | tail -30
    echo "[py38] pip install failed (log: $VENV/pip.log)" >&2
    write_junit failure "pip install of the Python 3.8 pins failed, see $VENV/pip.log"
    exit 1
  fi
  echo "$KEY" > "$STAMP"
fi

cd "$REPO" || exit 1
args=(-m pytest test/unit -m "not ros and not torch" -q -rfEs -p no:cacheprovider)
[ -n "$JUNIT" ] && args+=("--junitxml=$JUNIT" -o junit_suite_name=py38)
# PYTHONNOUSERSITE: nothing from ~/.local; OMP: the 2-core machine is shared
PYTHONNOUSERSITE=1 "$VENV/bin/python" "${args[@]}"
