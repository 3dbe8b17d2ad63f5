# rover_kinoplan — the two commands of the README, plus helpers.
#   make demo   run the main job on the built-in default scenario
#   make test   run the whole test suite
# Both create (or reuse) .venv and install every pinned dependency from requirements.txt.

PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export MPLBACKEND := Agg

.PHONY: demo test venv params clean

venv: $(STAMP)

$(STAMP): requirements.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements.txt
	touch $(STAMP)

# The demo installs the package like a user would (into out/prefix) and drives the
# installed node: <prefix>/lib/rover_kinoplan/planner_node, what `ros2 run` executes.
# Reinstalled only when a source file changed, so the numba cache of the installed copy stays
# valid between runs (the first run after a change compiles the kernels, ~30 s).
SOURCES := $(shell find rover_kinoplan scripts params msg_config -type f -not -name '*.pyc') \
           setup.py setup.cfg package.xml
PREFIX_STAMP := out/prefix/.installed

$(PREFIX_STAMP): $(STAMP) $(SOURCES)
	rm -rf out/prefix
	$(PY) -m pip install --quiet --no-deps --no-build-isolation --prefix out/prefix .
	touch $@

demo: $(PREFIX_STAMP)
	$(PY) -m rover_kinoplan.demo --out out/demo --prefix out/prefix

test: $(STAMP)
	$(PY) -m pytest -v -ra test

params: $(STAMP)
	$(PY) -m rover_kinoplan.config > params/rover_kinoplan.yaml

clean:
	rm -rf out build install log .numba_cache .pytest_cache
