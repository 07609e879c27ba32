"""``smc-gym demo``: the SMC baselines on the paper's scenarios of both tasks, with metrics,
the README's targets and one plot per run. Exit code 1 if a scored run misses its target."""

from __future__ import annotations

import argparse
from typing import Any

from smc_gym.agents.cli._common import EXIT_FAILURE, StagedOutputs, format_table, output_dir

HELP = "SMC on the paper's scenarios of both tasks: metrics, targets, plots"

def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out-dir", default="demo", help="directory for the plots (created)")


def meets(metrics: dict[str, Any], targets: dict[str, tuple[float, str]]) -> bool:
    """Every target metric that applies (is not None) is at or below its bound."""
    return all(metrics[k] is None or metrics[k] <= bound for k, (bound, _) in targets.items())


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from smc_gym.agents.core.plots import write_plot
    from smc_gym.agents.core.rollout import run_episode
    from smc_gym.tasks import TASK_SPECS

    out_dir = output_dir(args.out_dir, "--out-dir")
    rows: dict[str, list[dict[str, Any]]] = {task: [] for task in TASK_SPECS}
    runs = [(task, *run) for task, spec in TASK_SPECS.items() for run in spec.demo_runs]
    ok = True
    with StagedOutputs() as staged:
        for task, scenario, ctrl_kw, label, scored in tqdm(runs, desc="demo", leave=False,
                                                           disable=None):
            traj = run_episode(task, "smc", scenario, 0, controller_overrides=ctrl_kw)
            m = traj.metrics()
            passed = meets(m, TASK_SPECS[task].targets) and not m["failed"]
            ok &= passed or not scored
            path = out_dir / (f"{task}_{scenario}" + ("_alpha" if ctrl_kw else "") + ".png")
            staged.write(path, "plot", lambda tmp, traj=traj: write_plot(traj, tmp, "png"))
            rows[task].append({"scenario": scenario, "controller": label, **m,
                               "target": ("met" if passed else "MISSED") if scored else "-",
                               "plot": str(path)})
    for task, task_rows in rows.items():
        spec = TASK_SPECS[task]
        print(spec.demo_title)
        print(format_table(task_rows, ["scenario", "controller", *spec.demo_columns, "target",
                                       "plot"]))
        print("targets: " + ", ".join(f"{k} <= {bound:g} {unit}".rstrip()
                                      for k, (bound, unit) in spec.targets.items()))
        print()
    return 0 if ok else EXIT_FAILURE
