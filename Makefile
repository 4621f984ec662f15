# TMKit for ROS 2. `make demo` runs the main job, `make test` every test; both set up
# everything they need on a fresh machine first (`make setup`). See README.md.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV := .venv
STAMPS := $(VENV)/.tmkit-stamps
ENV := source scripts/env.sh &&
# Every ROS package of the workspace (interfaces and nodes), and the stand-ins for
# interface packages that ROS 2 from PyPI lacks.
ROS_PACKAGES := tmkit_interfaces tmkit_scene tmkit_planner tmkit_control tmkit_sim tmkit_bag \
	compat/tf2_msgs compat/control_msgs
ROS_PACKAGE_DIRS := $(wildcard $(ROS_PACKAGES))
ROS_PACKAGE_FILES := $(shell find $(ROS_PACKAGE_DIRS) -type f -not -path '*/__pycache__/*' \
	-not -name '*.pyc' 2>/dev/null)
PYTEST_ARGS ?=

.PHONY: help setup build test lint unit integration demo bench lock clean distclean

help:
	@echo "make demo    - set up (if needed) and run the main job (the default demo)"
	@echo "make test    - set up (if needed), lint, and run every test"
	@echo "make setup   - create .venv, install pinned dependencies, build the workspace"
	@echo "make lint    - ruff and mypy"
	@echo "make bench   - run every benchmark under bench/ and write bench/results/report.md,"
	@echo "               then the long variants of the tests (QUICK=1: short benchmarks only)"
	@echo "make clean   - remove the colcon build (keeps .venv)"

setup: $(STAMPS)/workspace

# 1. The virtual environment with every dependency at its pinned version, and the
#    wheels' CMake exports repaired for this interpreter.
$(STAMPS)/deps: requirements.lock scripts/fix_cmake_exports.py
	@test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	flock $(VENV)/.setup.lock $(VENV)/bin/python -m pip install --quiet --no-deps -r requirements.lock
	$(VENV)/bin/python -m pip check
	$(VENV)/bin/python scripts/fix_cmake_exports.py $(VENV)
	@mkdir -p $(STAMPS) && touch $@

# 2. The core library, installed in development mode (edits take effect at once).
$(STAMPS)/core: $(STAMPS)/deps pyproject.toml
	$(VENV)/bin/python -m pip install --quiet --no-deps --no-build-isolation -e .
	@touch $@

# 3. The colcon workspace: interface packages and nodes. Rebuilt when any of their
#    files changes (colcon itself then rebuilds only what changed).
$(STAMPS)/workspace: $(STAMPS)/core $(ROS_PACKAGE_FILES)
	$(ENV) flock $(VENV)/.setup.lock colcon --log-base log build --base-paths $(ROS_PACKAGE_DIRS) \
		--build-base build --install-base install \
		--event-handlers console_stderr- \
		--cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE=$$VIRTUAL_ENV/bin/python
	@touch $@

build: setup

lint: setup
	$(ENV) ruff check src test bench scripts $(filter-out compat/%,$(ROS_PACKAGE_DIRS)) launch examples
	$(ENV) ruff format --check src test bench scripts $(filter-out compat/%,$(ROS_PACKAGE_DIRS)) launch examples
	$(ENV) mypy

unit: setup
	$(ENV) pytest test/unit $(PYTEST_ARGS)

integration: setup
	$(ENV) pytest test/integration $(PYTEST_ARGS)

test: setup
	scripts/run_tests.sh $(PYTEST_ARGS)

demo: setup
	$(ENV) tmkit demo $(DEMO)

# The full run also runs the long (slow) variants of the tests: 100 plan goals, nodes
# killed mid-execution, the graph split over a veth link, 60 s recordings (the fuzzers'
# long runs are bench_fuzz's, above).
bench: setup
	$(ENV) python bench/run_all.py $(if $(QUICK),--quick)
	$(if $(QUICK),,$(ENV) pytest --run-slow -m slow test/unit test/integration $(PYTEST_ARGS))

lock:
	$(VENV)/bin/python scripts/lock.py requirements.lock

clean:
	rm -rf build install log $(STAMPS)/workspace

distclean: clean
	rm -rf $(VENV) out
