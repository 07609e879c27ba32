# Two commands for a newcomer: `make demo` and `make test` (each sets up .venv first).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
# worker processes of the benchmarks (every core)
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
# torch from PyTorch's CPU wheel index: a bare `torch` requirement pulls a CUDA build of several
# GB. For a CUDA build of your own, install it into .venv first, or set TORCH_INDEX.
TORCH ?= torch==2.13.0
TORCH_INDEX ?= https://download.pytorch.org/whl/cpu

.PHONY: setup setup-demo demo sweeps paper test test-slow test-all lint clean

# what the demo needs and no more: the envs, the baselines and the shipped agents (the rl
# extra); the CPU build of torch first, since a bare `torch` requirement would pull a
# multi-GB CUDA build
$(VENV)/.installed-demo: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "$(TORCH)" --index-url $(TORCH_INDEX)
	$(PY) -m pip install -q -e ".[rl]"
	@# numba compiles the physics and the SMCs once here (its cache), not in every benchmark worker
	$(PY) -c "from smc_gym.tasks import compile_kernels as c; from smc_gym.baselines import compile_kernels as b; print(f'kernels compiled in {c() + b():.0f} s')"
	touch $@

# everything the tests use (every extra and the dev tools) on top
$(VENV)/.installed: $(VENV)/.installed-demo pyproject.toml
	$(PY) -m pip install -q -e ".[dev]"
	touch $@

setup-demo: $(VENV)/.installed-demo
setup: $(VENV)/.installed

# the headline: baselines and the shipped agents against the SMC on every suite of the three
# tasks, 100 evaluation seeds each (results/quick/); it prints its own time
demo: setup-demo
	$(VENV)/bin/smc-gym benchmark configs/benchmark/quick.yaml --jobs $(JOBS)

# the same entries under one parameter at a time: degradation curves (results/sweeps/)
sweeps: setup-demo
	$(VENV)/bin/smc-gym benchmark configs/benchmark/sweeps.yaml --jobs $(JOBS)

# the paper's figures and claims (results/paper/)
paper: setup-demo
	$(VENV)/bin/smc-gym benchmark configs/benchmark/paper.yaml --jobs $(JOBS)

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
