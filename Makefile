# followme: two commands do all set-up on a fresh machine.
#   make demo   the main job (installs what it needs first)
#   make test   every test: pytest on test/unit + rostest (catkin_make run_tests) + the install space
# `make setup` is idempotent and is called by both; a second run with nothing changed takes seconds.

SHELL       := /bin/bash
.SHELLFLAGS := -eo pipefail -c
.DEFAULT_GOAL := help

REPO        := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
VENV        := $(REPO)/.venv
WS          := $(REPO)/.ws
# The OS python: the one Debian's / ROS Noetic's rospy, tf2_ros and cv_bridge are built for.
SYS_PYTHON  := /usr/bin/python3
ROS_DISTRO_SETUP := /opt/ros/noetic/setup.bash

# Debian 12's own ROS 1 packages (used when /opt/ros/noetic is absent); rviz + xvfb: the debugging console
# and the demo's rviz screenshots (rviz under Xvfb when there is no display).
DEBIAN_ROS_PACKAGES := \
  catkin ros-message-generation ros-message-runtime librostest-dev rosbash \
  python3-rospy python3-rostest python3-roslaunch python3-rosmaster python3-rosbag \
  python3-rostopic python3-rosnode python3-rosservice \
  python3-tf2-ros python3-tf2-geometry-msgs python3-actionlib python3-cv-bridge \
  python3-message-filters python3-dynamic-reconfigure libdynamic-reconfigure-config-init-mutex-dev \
  python3-diagnostic-updater \
  python3-std-msgs python3-std-srvs python3-geometry-msgs python3-sensor-msgs python3-nav-msgs \
  python3-visualization-msgs python3-diagnostic-msgs python3-actionlib-msgs python3-move-base-msgs \
  ros-std-msgs ros-std-srvs ros-geometry-msgs ros-sensor-msgs ros-nav-msgs ros-visualization-msgs \
  ros-diagnostic-msgs ros-actionlib-msgs ros-move-base-msgs \
  libstd-msgs-dev libgeometry-msgs-dev libsensor-msgs-dev \
  python3-venv python3-dev g++ cmake make \
  rviz xvfb

# The navigation stack's build dependencies (Debian 12 has no move_base / amcl package: make setup
# builds them from source in the underlay $(NAV_WS); docs/INSTALL.md says where the source comes from).
DEBIAN_NAV_PACKAGES := \
  pluginlib-dev libclass-loader-dev liblaser-geometry-dev libtf2-sensor-msgs-dev \
  libtf2-geometry-msgs-dev libangles-dev libmove-base-msgs-dev libmap-msgs-dev libnav-msgs-dev \
  libvisualization-msgs-dev libstd-srvs-dev libdiagnostic-updater-dev librosbag-dev \
  ros-cmake-modules libbullet-dev libsdl1.2-dev libsdl-image1.2-dev libyaml-cpp-dev \
  libeigen3-dev libboost-thread-dev libboost-system-dev libboost-filesystem-dev libroscpp-dev \
  libtf2-ros-dev libactionlib-dev libmessage-filters-dev libdynamic-reconfigure-config-init-mutex-dev

# The navigation underlay (move_base, amcl and their plugins) where ROS Noetic's apt packages are
# absent: the source is the data set ros-navigation of data/external_data.json (ros-planning/
# navigation noetic-devel at a pinned commit, checked by content checksum; from $$FOLLOWME_MIRROR,
# or GitHub's archive of the commit), or NAV_SRC=DIR (a checkout of your own).
NAV_WS       := $(REPO)/.nav_ws
NAV_SRC      ?=
NAV_PACKAGES := voxel_grid;costmap_2d;nav_core;navfn;base_local_planner;dwa_local_planner
NAV_PACKAGES := $(NAV_PACKAGES);clear_costmap_recovery;rotate_recovery;move_base;amcl;map_server

# Sources every recipe line that needs ROS + the venv + the workspace (which chains the underlay).
ROS_ENV = { [ -f $(ROS_DISTRO_SETUP) ] && source $(ROS_DISTRO_SETUP) || true; }
NAV_ENV = $(ROS_ENV) && { [ ! -f $(NAV_WS)/devel/setup.bash ] || source $(NAV_WS)/devel/setup.bash; }
WS_ENV  = $(ROS_ENV) && source $(WS)/devel/setup.bash && source $(VENV)/bin/activate

STAMP_ROS   := $(WS)/.ros-ok
STAMP_VENV  := $(VENV)/.installed
STAMP_WS    := $(WS)/.built
STAMP_NAV   := $(NAV_WS)/.built
WS_INPUTS   := CMakeLists.txt package.xml setup.py $(wildcard srv/*.srv msg/*.msg cfg/*.cfg scripts/*) \
               $(wildcard test/rostest/*.test) scripts test/rostest $(REPO)

.PHONY: help setup ros venv navigation workspace lint test unit-test test-py38 rostest install-check demo repeatability data clean

help:
	@echo "make demo   run the main job (sets everything up first)"
	@echo "make repeatability  follow_l twice in lock-step; fails when the runs differ beyond the tolerances"
	@echo "make test   run every test (unit + rostest + install-check + Python 3.8 unit run); ends with 'N passed, M failed'"
	@echo "make install-check  catkin_make install of a copy, source deleted, nodes run from install/"
	@echo "make test-py38  the unit tests without ROS / torch under Python 3.8 (the robot's) in .venv38"
	@echo "make lint   ruff (pinned in requirements.txt, config in ruff.toml); make test runs it first"
	@echo "make setup  install ROS (Debian 12) / use /opt/ros/noetic, the venv and the catkin workspace"
	@echo "make data   fetch the external data sets of the offline tools (FOLLOWME_MIRROR=DIR: from a local"
	@echo "            mirror; FOLLOWME_DATA=DIR: where they go, default ~/.cache/followme/data)"
	@echo "make clean  remove .venv, .ws and .nav_ws"

setup: ros venv navigation workspace

# 1. ROS -----------------------------------------------------------------------------------------
ros: $(STAMP_ROS)
$(STAMP_ROS): Makefile
	@if [ -f $(ROS_DISTRO_SETUP) ]; then \
	  echo "[setup] ROS: using $(ROS_DISTRO_SETUP)"; \
	  if [ ! -d /opt/ros/noetic/share/move_base ] || [ ! -d /opt/ros/noetic/share/amcl ]; then \
	    echo "[setup] ROS: installing ros-noetic-navigation (move_base, amcl)"; \
	    SUDO=$$([ "$$(id -u)" = 0 ] || echo sudo); \
	    DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq ros-noetic-navigation; \
	  fi; \
	elif grep -qs '^ID=debian' /etc/os-release && grep -qs '^VERSION_ID="12"' /etc/os-release; then \
	  missing=""; for p in $(DEBIAN_ROS_PACKAGES) $(DEBIAN_NAV_PACKAGES); do \
	    dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'ok installed' || missing="$$missing $$p"; \
	  done; \
	  if [ -n "$$missing" ]; then \
	    echo "[setup] ROS: installing Debian's ROS 1 packages:" $$missing; \
	    SUDO=$$([ "$$(id -u)" = 0 ] || echo sudo); \
	    export DEBIAN_FRONTEND=noninteractive; \
	    $$SUDO apt-get install -y -qq --no-install-recommends $$missing >/dev/null 2>&1 || \
	      { $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq --no-install-recommends $$missing; }; \
	  else echo "[setup] ROS: Debian's ROS 1 packages already installed"; fi; \
	else \
	  echo "[setup] unsupported platform: followme needs Ubuntu 20.04 with ROS Noetic in /opt/ros/noetic" >&2; \
	  echo "        (see http://wiki.ros.org/noetic/Installation/Ubuntu) or Debian 12 (Debian's ROS 1 packages)." >&2; \
	  exit 1; \
	fi
	@mkdir -p $(WS) && touch $@

# 2. Python venv ---------------------------------------------------------------------------------
venv: $(STAMP_VENV)
$(STAMP_VENV): requirements.txt requirements-nodeps.txt | $(STAMP_ROS)
	@echo "[setup] venv: $(VENV) (--system-site-packages, from $(SYS_PYTHON)); pip log: $(VENV)/pip.log"
	@[ -x $(VENV)/bin/python ] || $(SYS_PYTHON) -m venv --system-site-packages $(VENV)
	@$(VENV)/bin/python -m pip install --disable-pip-version-check -r requirements.txt > $(VENV)/pip.log 2>&1 \
	  && $(VENV)/bin/python -m pip install --disable-pip-version-check --no-deps -r requirements-nodeps.txt >> $(VENV)/pip.log 2>&1 \
	  || { grep -v 'is ignored: it is neither' $(VENV)/pip.log | tail -30; echo "[setup] pip install failed" >&2; exit 1; }
	@cd $(REPO) && $(VENV)/bin/python -m followme.tools.dependencies
	@touch $@

# 3. the navigation underlay ---------------------------------------------------------------------
# With /opt/ros/noetic: its ros-noetic-navigation (step 1), nothing to build. Otherwise one build
# (about 4 min on 2 cores) of the pinned source; again only when the source or this file changes.
navigation: $(STAMP_NAV)
$(STAMP_NAV): Makefile | $(STAMP_VENV)
	@if [ -f $(ROS_DISTRO_SETUP) ]; then mkdir -p $(NAV_WS) && touch $@; exit 0; fi; \
	src="$(NAV_SRC)"; \
	if [ -z "$$src" ]; then \
	  cd $(REPO) && $(VENV)/bin/python -m followme.tools.fetch_data ros-navigation \
	    --dest $(NAV_WS)/source; \
	  src=$(NAV_WS)/source/ros-navigation; \
	fi; \
	[ -d "$$src/move_base" ] || { echo "[setup] NAV_SRC=$$src has no move_base/" >&2; exit 1; }; \
	mkdir -p $(NAV_WS)/src && ln -sfn "$$(cd "$$src" && pwd)" $(NAV_WS)/src/navigation; \
	echo "[setup] navigation underlay: $(NAV_WS) from $$src (log: $(NAV_WS)/catkin_make.log)"; \
	start=$$(date +%s); \
	$(ROS_ENV) && cd $(NAV_WS) && PATH=/usr/bin:$$PATH catkin_make -DPYTHON_EXECUTABLE=$(SYS_PYTHON) \
	    -DCATKIN_ENABLE_TESTING=OFF -DCMAKE_BUILD_TYPE=Release \
	    -DCATKIN_WHITELIST_PACKAGES="$(NAV_PACKAGES)" -j2 > $(NAV_WS)/catkin_make.log 2>&1 \
	  || { tail -40 $(NAV_WS)/catkin_make.log; \
	       echo "[setup] navigation build failed, full log: $(NAV_WS)/catkin_make.log" >&2; exit 1; }; \
	echo "[setup] navigation underlay built in $$(( $$(date +%s) - start )) s"
	@touch $@

# 4. catkin workspace ----------------------------------------------------------------------------
workspace: $(STAMP_WS)
$(STAMP_WS): $(WS_INPUTS) $(STAMP_NAV) | $(STAMP_VENV)
	@# .ws/src/followme is a folder of links to the repository's top-level entries, not one link to
	@# the repository: a link to it would put .ws inside the package, and rosrun's search would
	@# find each executable twice more through it.
	@[ ! -L $(WS)/src/followme ] || rm $(WS)/src/followme
	@mkdir -p $(WS)/src/followme
	@for entry in $(REPO)/*; do ln -sfn "$$entry" $(WS)/src/followme/; done
	@find $(WS)/src/followme -maxdepth 1 -xtype l -delete
	@echo "[setup] catkin workspace: $(WS) (catkin_make, python $(VENV)/bin/python)"
	@$(NAV_ENV) && cd $(WS) && catkin_make -DPYTHON_EXECUTABLE=$(VENV)/bin/python \
	    -DCATKIN_ENABLE_TESTING=ON -DCMAKE_BUILD_TYPE=Release > $(WS)/catkin_make.log 2>&1 \
	  || { tail -40 $(WS)/catkin_make.log; echo "[setup] catkin_make failed, full log: $(WS)/catkin_make.log" >&2; exit 1; }
	@touch $@

# Tests ------------------------------------------------------------------------------------------
RESULTS := $(WS)/test_results

# ruff: findings are printed and each counts as a failure in make test's summary (lint.xml).
lint: venv
	@cd $(REPO) && $(VENV)/bin/ruff check .

test: setup
	@rm -rf $(RESULTS) $(WS)/build/test_results && mkdir -p $(RESULTS)
	@cd $(REPO) && $(VENV)/bin/ruff check . --output-format concise || true
	@cd $(REPO) && $(VENV)/bin/ruff check . --output-format junit --output-file $(RESULTS)/lint.xml || true
	@$(WS_ENV) && cd $(REPO) && python -m pytest test/unit -q -p no:cacheprovider \
	    --junitxml=$(RESULTS)/unit.xml || true
	@$(WS_ENV) && cd $(WS) && catkin_make run_tests -DPYTHON_EXECUTABLE=$(VENV)/bin/python \
	    > $(RESULTS)/rostest.log 2>&1 || { tail -40 $(RESULTS)/rostest.log; true; }
	@$(WS_ENV) && grep -E '^\[ROSTEST\]|^\[ROSUNIT\]|SUMMARY|\* RESULT|FAILURE|ERROR:' $(RESULTS)/rostest.log || true
	@$(WS_ENV) && catkin_test_results $(WS)/build/test_results --verbose > $(RESULTS)/catkin_test_results.txt 2>&1 || true
	@$(INSTALL_CHECK) --junit $(RESULTS)/install_check.xml || true
	@$(PY38) --if-present --junit $(RESULTS)/py38.xml || true
	@$(WS_ENV) && python test/summarize_results.py --unit $(RESULTS)/unit.xml \
	    --rostest-dir $(WS)/build/test_results/followme --rostest-files test/rostest/*.test \
	    --junit $(RESULTS)/lint.xml --junit $(RESULTS)/install_check.xml --junit $(RESULTS)/py38.xml \
	    --expected-skips test/expected_skips.txt

unit-test: setup
	@$(WS_ENV) && cd $(REPO) && python -m pytest test/unit -q -p no:cacheprovider

# The robot's Python 3.8 with requirements.txt's < "3.11" pins (torch left out): every unit test not
# marked ros or torch, in .venv38 (test/py38/run.sh). No Python 3.8 on the machine: make test-py38
# fails, make test reports it as one skipped case.
PY38 = $(REPO)/test/py38/run.sh

test-py38:
	@$(PY38)

# The install space without the source tree: a second catkin build of a copy of the package in a
# temporary workspace (catkin_make install), the copy deleted, then imports, launch files,
# setup_check_node and gesture_node from install/ alone. Only ROS itself is sourced, never .ws.
INSTALL_CHECK = $(ROS_ENV) && cd $(REPO) && $(VENV)/bin/python test/install_check.py --python $(VENV)/bin/python

install-check: setup
	@$(INSTALL_CHECK)

rostest: setup
	@$(WS_ENV) && cd $(WS) && catkin_make run_tests -DPYTHON_EXECUTABLE=$(VENV)/bin/python
	@$(WS_ENV) && catkin_test_results $(WS)/build/test_results --verbose

# The main job -----------------------------------------------------------------------------------
demo: setup
	@$(WS_ENV) && cd $(REPO) && python scripts/run_demo

# Two lock-step runs of one scenario agree (followme.sim.repeatability: same states, distances within 0.1 m).
repeatability: setup
	@$(WS_ENV) && cd $(REPO) && python scripts/run_demo --scenarios follow_l --repeat 2 --output $(REPO)/demo_output/repeatability

# The external data sets (data/external_data.json), checked by content checksum; DATA_SETS="a b" picks.
data: venv
	@cd $(REPO) && $(VENV)/bin/python -m followme.tools.fetch_data $(DATA_SETS)

clean:
	rm -rf $(VENV) $(WS) $(NAV_WS) $(REPO)/.venv38
