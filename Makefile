# The two commands a fresh machine needs: `make demo` and `make test` (only python3 required).
# Both create .venv, install the pinned requirements, colcon-build src/, then do their job;
# a second run skips what is already done.

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
INSTALLED := $(VENV)/.installed
BUILT := install/.built
SOURCES := $(shell find src -type f \( -name '*.py' -o -name '*.xml' -o -name '*.cfg' -o -name '*.yaml' -o -name '*.csv' \) -not -path '*/__pycache__/*' 2>/dev/null) $(wildcard src/*/resource/*)
ENV := source $(VENV)/bin/activate && source install/setup.bash &&
PYTEST_ARGS ?=

.PHONY: all venv build demo test bench soak report lint clean distclean

all: build

venv: $(INSTALLED)

$(INSTALLED): requirements.txt constraints.txt
	@echo "==> creating $(VENV) and installing pinned requirements (first run only)"
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --quiet --disable-pip-version-check --upgrade pip==25.3
	$(VPY) -m pip install --quiet --disable-pip-version-check -r requirements.txt -c constraints.txt
	@touch $@

build: $(BUILT)

$(BUILT): $(INSTALLED) $(SOURCES)
	@echo "==> colcon build"
	source $(VENV)/bin/activate && colcon build --base-paths src
	@touch $@

demo: $(BUILT)
	$(ENV) python tools/demo.py

# Two passes (exit status 5, nothing selected, e.g. by PYTEST_ARGS=-k, fails neither):
# 1. every test not marked `timing`, on both cores (pytest-xdist): the numerics, bags,
#    campaigns, the nodes' callbacks fuzzed in one process, the wire codec, and the lock-step
#    graphs and node executables, whose results do not depend on timing (each worker has its
#    own ROS domains, test/conftest.py); the tests that share a fixture's expensive state
#    (the Dask cluster, one recorded run) share a worker (--dist loadgroup);
# 2. the tests marked `timing` (real-time graphs, replay rates, signals mid-run, two hosts,
#    the bridge's live links), one at a time, as their timing needs.
# In every pass a test still running after 240 s (the slowest takes about 80 s, with a cold
# kernel cache) has every thread's stack printed (pytest's faulthandler_timeout); after 300 s
# its process is ended (pytest-timeout) and the test fails: pass 1 goes on in a new worker,
# pass 2 ends there. A pass still running after 20 minutes is ended (exit status 124).
# Each pass lists its ten slowest tests.
CHECKS := -o faulthandler_timeout=240 --timeout 300 --timeout-method thread --durations 10
PASS := timeout -k 30 1200 python -m pytest
TESTS := test/core test/bag test/node test/system test/multihost test/bridge

test: $(BUILT)
	$(ENV) { $(PASS) $(TESTS) -m 'not timing' -n 2 --dist loadgroup $(CHECKS) $(PYTEST_ARGS); s=$$?; \
	  [ $$s -eq 0 ] || [ $$s -eq 5 ] || exit $$s; \
	  $(PASS) $(TESTS) -m timing $(CHECKS) $(PYTEST_ARGS); s=$$?; \
	  [ $$s -eq 0 ] || [ $$s -eq 5 ] || exit $$s; }

bench: $(BUILT)
	$(ENV) python bench/bench.py

# A long real-time run, recorded and served live, checked for loss and growth (not part of
# make test): MINUTES=30 by default; the report goes to runs/soak/, and with SOAK_ARGS=--doc
# into docs/reliability.md too.
MINUTES ?= 30
SOAK_ARGS ?=
soak: $(BUILT)
	$(ENV) python bench/soak.py --minutes $(MINUTES) $(SOAK_ARGS)

# The tracked reliability report, from the records the last make test stored in
# runs/reliability/ (a test run itself changes no tracked file).
report: $(BUILT)
	$(ENV) python test/reliability_report.py --out docs/reliability.md

lint: $(BUILT)
	$(ENV) python -m ruff check src test bench tools

clean:
	rm -rf build install log runs

distclean: clean
	rm -rf $(VENV)
