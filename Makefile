# mm_control: `make demo`, `make test`, `make paper`, `make bench`.
# Each target bootstraps .venv (pinned requirements) and builds the colcon workspace when needed.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
BUILD_STAMP := ros2_ws/install/.built
SRC := $(shell find src -name '*.py' -o -name 'package.xml' -o -name 'setup.cfg' 2>/dev/null)
ENV := . scripts/env.sh &&
# DDS stays on this machine unless the caller chose a range.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
PYTEST_ARGS ?=
# make test: the `serial` tests (wall-clock timing, realtime loops) alone, then the rest on this
# many pytest-xdist workers (each with its own ROS_DOMAIN_ID, tests/conftest.py).
TEST_WORKERS ?= 2

.PHONY: all venv build demo test test-slow test-unit paper bench clean

all: build

$(STAMP): requirements.txt requirements.lock
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --disable-pip-version-check -q -r requirements.txt -c requirements.lock
	touch $(STAMP)

venv: $(STAMP)

$(BUILD_STAMP): $(STAMP) $(SRC)
	$(ENV) cd ros2_ws && colcon --log-base log build --symlink-install --event-handlers console_direct- >/dev/null
	touch $(BUILD_STAMP)

build: $(BUILD_STAMP)

# The cart push of Ch. 6 (see README "Demo"): MCAP, metrics, plots and rendered frames of the
# push (the bridge's renderer, one frame per sim second) in runs/demo/.
DEMO_SCENARIO ?= cart_straight
demo: build
	$(ENV) mm-scenario run $(DEMO_SCENARIO) --out runs/demo \
	  --set sim_bridge.render_dir=$(CURDIR)/runs/demo/frames --set sim_bridge.render_rate_hz=1.0

# The CI suite: everything but the `slow` variations (make test-slow; make paper runs them too).
# Fails when either part fails (or collects no test: pytest's exit code 5).
test: build
	$(ENV) rc=0; \
	python -m pytest tests -m "serial and not slow" $(PYTEST_ARGS) || rc=$$?; \
	python -m pytest tests -m "not serial and not slow" -n $(TEST_WORKERS) --dist worksteal \
	  $(PYTEST_ARGS) || rc=$$?; \
	exit $$rc

test-slow: build
	$(ENV) python -m pytest tests -m slow $(PYTEST_ARGS)

test-unit: build
	$(ENV) python -m pytest tests -m "not integration" $(PYTEST_ARGS)

# Every scenario for its full duration, then the arm family checks (hybrid against dls over 20
# variations of the arm paths, scripts/arm_variation_sweep.py); fails if either fails.
paper: build
	$(ENV) rc=0; mm-scenario paper --out runs/paper || rc=1; \
	python scripts/arm_variation_sweep.py --out runs/paper/arm_variation_sweep.json || rc=1; \
	python -m pytest tests -m slow -p no:cacheprovider || rc=1; \
	exit $$rc

bench: build
	$(ENV) python bench/run.py

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log
