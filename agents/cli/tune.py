"""``smc-gym tune``: hyperparameter search for an analytic controller or a train config.

    smc-gym tune configs/tune/contact_smc_delay.yaml                 # the SMC's gains
    smc-gym tune configs/tune/contact_residual_delay.yaml --jobs 2   # a learner's settings
    smc-gym tune CONFIG --set budget.cpu_seconds=1200                # more budget: resumes

Writes ``<--out-dir>/<name>/``: ``study.log`` (the Optuna journal; a rerun resumes it until the
budget is spent), ``config.yaml``, ``result.json`` (every trial, the budget and what was
spent) and ``best.yaml`` (a benchmark entry for a controller, a train config for a learner).
See ``smc_gym.agents.learning.tune``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from smc_gym.agents.cli._common import UsageError
from smc_gym.agents.cli.benchmark import _jobs

HELP = "tune an analytic controller's gains or a learner's settings (configs/tune/*.yaml)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", help="tune config (configs/tune/*.yaml)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a key of the config (budget.cpu_seconds=600, seed=1, ...)")
    p.add_argument("--jobs", type=_jobs, default=1,
                   help="workers sharing the study (default 1: trials one after another, "
                        "reproducible bit for bit)")
    p.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="local process pool (default) or a Ray cluster")
    p.add_argument("--address", default=None, help="Ray cluster address (with --executor ray)")
    p.add_argument("--out-dir", default="runs/tune", help="parent of the study folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    import optuna  # noqa: F401  (named in the error if the extra is missing)

    from smc_gym.agents.core.executors import make_executor
    from smc_gym.agents.learning import tune

    if args.address and args.executor != "ray":
        raise UsageError("--address applies to --executor ray only")
    cfg = tune.load(args.config, args.set)
    out = Path(args.out_dir) / cfg["name"]
    executor = make_executor(args.executor, args.jobs, args.address) if args.jobs > 1 else None
    result = tune.run(cfg, out, executor, args.jobs, progress=not args.quiet,
                      command=args.command)
    spent = result["spent"]
    best = result.get("best")
    print(f"{cfg['name']}: {spent['trials']} trials ({result['complete']} complete), "
          f"{spent['cpu_seconds']:.0f} of {cfg['budget']['cpu_seconds']:g} cpu-s")
    if best is None:
        print("smc-gym: no trial completed; see result.json")
        return 1
    print(f"best: trial {best['number']}, geometric-mean validation cost "
          f"{best['cost_geomean']:.4g}, {best['params']}")
    print(f"wrote {out}/result.json and {out}/best.yaml")
    return 0
