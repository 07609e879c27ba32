#!/usr/bin/env bash
# The wheel is what users get (design.md, "Layout"): build the sdist and the wheel (the wheel
# from the sdist, as pip does), check that the wheel holds every file of the source tree under
# its installed name, install it into fresh venvs outside the checkout and run it there, from a
# folder where the checkout is not importable:
#   1. smc-gym[rl,marl]: the CLI verbs, every registered env (Gymnasium's env checker), the
#      PettingZoo env (its parallel API test), a shipped agent, a small benchmark;
#   2. smc-gym[rl] alone: the same without PettingZoo, and `import smc_gym.pz` must fail.
#
#   bash scripts/wheel_smoke.sh        # or: make wheel-check (CI runs it from .ci/run)
#
# Environment: PYTHON (the interpreter of the venvs, default python3), TORCH (installed first,
# default torch==2.13.0, the CPU build: a bare torch would pull a CUDA build of several GB),
# KEEP=1 keeps the temporary folder. pip's cache is used (each download happens once).
# Building the sdist writes smc_gym.egg-info/ into the checkout (ignored by git), as any build.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
PYTHON=${PYTHON:-python3}
TORCH=${TORCH:-torch==2.13.0}
TORCH_INDEX=${TORCH_INDEX:-https://download.pytorch.org/whl/cpu}
WORK=$(mktemp -d "${TMPDIR:-/tmp}/smc-gym-wheel.XXXXXX")
case "$WORK/" in
  "$ROOT"/*) echo "wheel smoke: the temporary folder $WORK is inside the checkout" >&2; exit 1 ;;
esac
if [ -n "${KEEP:-}" ]; then
  trap 'echo "wheel smoke: kept $WORK"' EXIT
else
  trap 'rm -rf "$WORK"' EXIT
fi
# nothing of the checkout on the path, no user site-packages
unset PYTHONPATH PYTHONHOME
export PYTHONNOUSERSITE=1 PIP_DISABLE_PIP_VERSION_CHECK=1 MPLBACKEND=Agg

T0=$(date +%s)
TIMINGS=()
stage() {  # stage NAME COMMAND...: run it, print and record its wall-clock time
  local name=$1 t
  shift
  t=$(date +%s)
  echo "== wheel smoke: $name"
  "$@"
  t=$(( $(date +%s) - t ))
  TIMINGS+=("$(printf '  %-44s %4d s' "$name" "$t")")
  echo "   ($name: $t s)"
}

# --- build and check the distributions ---------------------------------------------------------

build() {
  "$PYTHON" -m venv "$WORK/build-venv"
  # sdist first, then the wheel from the unpacked sdist: a file missing from the sdist fails too
  { "$WORK/build-venv/bin/python" -m pip install build \
      && "$WORK/build-venv/bin/python" -m build --outdir "$WORK/dist" "$ROOT"; } \
    > "$WORK/build.log" 2>&1 || { tail -40 "$WORK/build.log"; return 1; }
  WHEEL=$(ls "$WORK"/dist/smc_gym-*.whl)
  SDIST=$(ls "$WORK"/dist/smc_gym-*.tar.gz)
  # a setuptools warning about data or packages left out is a packaging error here
  if grep -n "would be ignored\|is absent from the .packages. configuration" "$WORK/build.log"; then
    echo "wheel smoke: setuptools warned about files left out (log above)" >&2
    return 1
  fi
  ls -l "$WHEEL" "$SDIST"
}

contents() {
  # the same walk of the source tree as the unit test (standard library only)
  "$PYTHON" "$ROOT/tests/test_packaging.py" "$WHEEL" "$SDIST"
}

# --- a fresh venv with the wheel ----------------------------------------------------------------

install() {  # install VENV EXTRAS
  local venv=$1 extras=$2 log
  log=$WORK/pip-$(basename "$venv").log
  "$PYTHON" -m venv "$venv"
  # --no-compile: byte-compiling all of torch took longer than installing it (71 s against 27 s
  # for both steps); what runs is compiled on import
  { "$venv/bin/python" -m pip install --no-compile "$TORCH" --index-url "$TORCH_INDEX" \
      && "$venv/bin/python" -m pip install --no-compile "$WHEEL[$extras]"; } > "$log" 2>&1 \
    || { tail -40 "$log"; return 1; }
  "$venv/bin/python" -m pip check
  echo "   $("$venv/bin/python" -m pip list --format=freeze 2>/dev/null \
    | grep -iE '^(smc-gym|torch|gymnasium|stable.baselines3|pettingzoo|numba|numpy)==' \
    | tr '\n' ' ')"
}

# every registered env through Gymnasium's checker and its native vector env; the PettingZoo
# env through its parallel API test (with MARL=1); the packaged data the code finds
ENV_CHECK=$(cat <<'EOF'
import os, sys, warnings
from pathlib import Path

import gymnasium as gym
from gymnasium.utils.env_checker import check_env

import smc_gym
import smc_gym.tasks
from smc_gym.agents.benchmark.config import load_config, shipped_agents, shipped_benchmarks

site = Path(smc_gym.__file__).resolve().parent
assert not str(site).startswith(os.environ["ROOT"] + "/"), f"imported from the checkout: {site}"
print(f"smc_gym {smc_gym.__version__} from {site}")
ids = sorted(i for i in gym.registry if i.startswith("smc_gym/"))
assert len(ids) == 3 * len(smc_gym.TASKS), ids
for env_id in ids:
    env = gym.make(env_id, disable_env_checker=True)
    cls = gym.spec(env_id).entry_point.split(":")[1]
    with warnings.catch_warnings():
        if type(env.unwrapped).__name__ == cls:
            check_env(env.unwrapped)  # every render mode too
        else:  # a hybrid wraps its task's env
            warnings.filterwarnings("ignore", ".*different from the unwrapped version")
            check_env(env.env, skip_render_check=True)
    env.close()
    venv = gym.make_vec(env_id, num_envs=2)
    venv.reset(seed=0)
    venv.step(venv.action_space.sample())
    venv.close()
    print(f"  {env_id}: check_env and make_vec ok")
if os.environ["MARL"] == "1":
    from pettingzoo.test import parallel_api_test

    from smc_gym.pz import bilateral_v0

    parallel_api_test(bilateral_v0.parallel_env(), num_cycles=200)
    print("  smc_gym.pz.bilateral_v0: parallel_api_test ok")
agents, benchmarks = shipped_agents(), shipped_benchmarks()
assert agents and {"quick", "paper", "two_agent"} <= set(benchmarks), (agents, benchmarks)
for name in ("quick", "paper", "two_agent"):  # full needs the clone's configs/train/
    cfg = load_config(name, runs_dir=os.environ["RUN"] + "/runs")
    print(f"  benchmark {name}: {len(cfg['entries'])} entries, {len(cfg['suites'])} suites")
print(f"  shipped agents: {', '.join(agents)}")
EOF
)

# files the runs wrote into the installed package (a read-only site-packages would break them);
# caches (__pycache__: bytecode, numba) aside
UNRECORDED=$(cat <<'EOF'
import csv, sys
from importlib.metadata import distribution
from pathlib import Path

import smc_gym

dist = distribution("smc-gym")
base = Path(dist.locate_file(""))
recorded = {Path(row[0]).as_posix() for row in csv.reader(dist.read_text("RECORD").splitlines())}
pkg = Path(smc_gym.__file__).parent
extra = sorted(p.relative_to(base).as_posix() for p in pkg.rglob("*")
               if p.is_file() and "__pycache__" not in p.parts
               and p.relative_to(base).as_posix() not in recorded)
if extra:
    sys.exit(f"files written into the installed package: {extra[:10]}")
print("  nothing written into the installed package")
EOF
)

BENCHMARK_YAML=$(cat <<'EOF'
name: smoke
description: the wheel smoke test (scripts/wheel_smoke.sh)
reference: smc
episodes: 10
entries:
  - baseline: pd
  - agent: contact_ppo
    seeds: [1]
suites:
  - {task: contact, scenario: randomized}
timeseries: true
EOF
)

run_checks() {  # run_checks VENV MARL(0/1): everything, from a folder outside the checkout
  local venv=$1 marl=$2 run
  run=$(mktemp -d "$WORK/run.XXXX")
  (
    cd "$run"
    export PATH="$venv/bin:$PATH" ROOT MARL=$marl RUN=$run
    py=$venv/bin/python
    cli=$venv/bin/smc-gym
    version=$("$cli" --version)
    echo "-- smc-gym --version: $version"
    "$cli" list > list.txt
    echo "-- smc-gym list: $(wc -l < list.txt) lines"
    echo "-- envs"
    "$py" -c "$ENV_CHECK"
    tasks=$("$py" -c "import smc_gym; print(' '.join(smc_gym.TASKS))")
    for task in $tasks; do
      echo "-- $task: simulate, evaluate smc"
      "$cli" simulate --task "$task" --controller smc --seed 0 --out "$task.npz" \
        --plot "$task.png" > "simulate-$task.txt"
      test -s "$task.npz" && test -s "$task.png"
      "$cli" evaluate smc --task "$task" --episodes 2 --quiet > "evaluate-$task.txt"
      head -1 "evaluate-$task.txt"
    done
    shipped=$("$py" -c "from smc_gym.agents.benchmark.config import shipped_runs
print(shipped_runs('contact_ppo')[0])")
    echo "-- evaluate the shipped agent $shipped"
    "$cli" evaluate "$shipped" --episodes 3 --quiet > evaluate-shipped.txt
    head -1 evaluate-shipped.txt && tail -2 evaluate-shipped.txt
    # in this process: two spawned workers cost 30 s more (each imports torch) on 2 cores
    echo "-- benchmark: 10 episodes, pd and contact_ppo (seed 1), one suite"
    printf '%s\n' "$BENCHMARK_YAML" > smoke.yaml
    "$cli" benchmark smoke.yaml --jobs 1 --quiet --out-dir results --runs-dir runs
    test -s results/smoke/results.json && test -s results/smoke/results.md
    if [ "$marl" = 0 ]; then
      echo "-- without the marl extra, import smc_gym.pz must fail"
      if "$py" -c "import smc_gym.pz" > pz.log 2>&1; then
        echo "wheel smoke: import smc_gym.pz worked without pettingzoo" >&2
        exit 1
      fi
      if grep -q "No module named 'smc_gym.pz'" pz.log; then
        echo "wheel smoke: smc_gym.pz is not in the wheel" >&2
        exit 1
      fi
      echo "   failed as it should: $(tail -1 pz.log)"
    fi
    "$py" -c "$UNRECORDED"
  )
}

echo "wheel smoke: $ROOT -> $WORK ($("$PYTHON" --version), $TORCH)"
stage "build sdist + wheel" build
stage "wheel and sdist contents" contents
stage "venv [rl,marl]: install" install "$WORK/venv-full" rl,marl
stage "venv [rl,marl]: run" run_checks "$WORK/venv-full" 1
stage "venv [rl]: install" install "$WORK/venv-rl" rl
stage "venv [rl]: run (no PettingZoo)" run_checks "$WORK/venv-rl" 0

echo "wheel smoke: stage timings"
printf '%s\n' "${TIMINGS[@]}"
echo "wheel smoke: OK ($(( $(date +%s) - T0 )) s)"
