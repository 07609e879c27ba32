# Two commands for a newcomer: `make demo` and `make test` (each sets up .venv first).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python

.PHONY: setup demo paper test test-slow test-all lint clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# CPU build of torch first: a bare `torch` requirement would pull a multi-GB CUDA build.
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e ".[dev]"
	touch $@

setup: $(VENV)/.installed

# the benchmark's quick suite: baselines and the shipped agents against the SMC (results/quick/)
demo: setup
	$(VENV)/bin/smc-gym benchmark configs/benchmark/quick.yaml --jobs 2

# the paper's figures and claims (results/paper/)
paper: setup
	$(VENV)/bin/smc-gym benchmark configs/benchmark/paper.yaml --jobs 2

# on every core (pytest-xdist); `pytest -q` alone runs the same tests in one process
test: setup
	$(PY) -m pytest -q -n auto

test-slow: setup
	$(PY) -m pytest -q -n auto -m slow --durations=5

test-all: setup
	$(PY) -m pytest -q -n auto -m "slow or not slow"

lint: setup
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) demo results .pytest_cache

# build the sdist and the wheel, check the wheel holds the source tree, install it into fresh
# venvs outside the checkout and run it there (scripts/wheel_smoke.sh; CI runs it too)
.PHONY: wheel-check
wheel-check:
	PYTHON=$(PYTHON) bash scripts/wheel_smoke.sh
