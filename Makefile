# rover_kinoplan — the two commands of the README, plus helpers.
#   make demo   run the main job on the built-in default scenario
#   make test   run the whole test suite
# Both create (or reuse) .venv, install every pinned dependency from requirements.txt and the
# package itself in editable mode, so .venv/bin/rover-kinoplan runs this checkout's code.

PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export MPLBACKEND := Agg

.PHONY: demo test venv params clean

venv: $(STAMP)

# --use-pep517: an editable wheel, whose console script pip writes to .venv/bin (the legacy
# `setup.py develop` would follow setup.cfg's [develop] script_dir, meant for colcon, and put it
# under .venv/lib/rover_kinoplan instead). Reinstalled only when these three files change.
$(STAMP): requirements.txt setup.py setup.cfg
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation --use-pep517 -e .
	touch $(STAMP)

# The demo installs the package like a user would (into out/prefix) and drives the
# installed node: <prefix>/lib/rover_kinoplan/planner_node, what `ros2 run` executes.
# Reinstalled only when a source file changed, so the numba cache of the installed copy stays
# valid between runs (the first run after a change compiles the kernels, ~30 s).
# --ignore-installed: without it pip uninstalls the editable install from .venv first.
SOURCES := $(shell find rover_kinoplan scripts params msg_config -type f -not -name '*.pyc') \
           setup.py setup.cfg package.xml
PREFIX_STAMP := out/prefix/.installed

$(PREFIX_STAMP): $(STAMP) $(SOURCES)
	rm -rf out/prefix
	$(PY) -m pip install --quiet --no-deps --no-build-isolation --ignore-installed \
	    --prefix out/prefix .
	touch $@

demo: $(PREFIX_STAMP)
	$(PY) -m rover_kinoplan.demo --out out/demo --prefix out/prefix

test: $(STAMP)
	$(PY) -m pytest -v -ra test

params: $(STAMP)
	$(PY) -m rover_kinoplan.config > params/rover_kinoplan.yaml

clean:
	rm -rf out build install log .numba_cache .pytest_cache
