"""``smc-gym demo``: the SMC baselines on the paper's scenarios of both tasks, with metrics,
the README's targets and one plot per run. Exit code 1 if a scored run misses its target."""

from __future__ import annotations

import argparse
from typing import Any

from agents.cli._common import EXIT_FAILURE, StagedOutputs, format_table, output_dir

HELP = "SMC on the paper's scenarios of both tasks: metrics, targets, plots"

#: (task, scenario, controller overrides, label, scored against the targets) of the demo.
DEMO_RUNS = (
    ("contact", "paper", {}, "smc", True),
    ("contact", "paper", {"alpha": 0.25}, "smc alpha=0.25", False),
    ("contact", "paper-limit40", {}, "smc", True),
    ("contact", "paper-limit12", {}, "smc", True),
    ("bilateral", "sponge", {}, "smc", True),
    ("bilateral", "steel", {}, "smc", True),
)
#: The README's targets: metric -> (upper bound, unit), per task.
DEMO_TARGETS = {
    "contact": {"track_rmse": (2e-3, "m"), "force_exceed_rms": (2.0, "N")},
    "bilateral": {"pos_nrmse": (0.05, ""), "force_nrmse": (0.05, "")},
}
DEMO_COLUMNS = {
    "contact": ["scenario", "controller", "track_rmse", "track_max", "force_exceed_rms",
                "impact_peak", "u_tv", "sat_frac", "target", "plot"],
    "bilateral": ["scenario", "controller", "pos_nrmse", "force_nrmse", "passivity_min",
                  "u_tv_m", "u_tv_s", "target", "plot"],
}
DEMO_TITLES = {
    "contact": "Discrete-time SMC on the paper's contact scenarios (Sec. 3.2; seed 0, 2 s, "
               "T = 1e-4 s)",
    "bilateral": "Bilateral SMC of eqs. 16-18 (Sec. 3.4; seed 0, control_dt = 1 ms)",
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out-dir", default="demo", help="directory for the plots (created)")


def meets(metrics: dict[str, Any], targets: dict[str, tuple[float, str]]) -> bool:
    """Every target metric that applies (is not None) is at or below its bound."""
    return all(metrics[k] is None or metrics[k] <= bound for k, (bound, _) in targets.items())


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from agents.plots import write_plot
    from agents.rollout import run_episode

    out_dir = output_dir(args.out_dir, "--out-dir")
    rows: dict[str, list[dict[str, Any]]] = {task: [] for task in DEMO_TARGETS}
    ok = True
    with StagedOutputs() as staged:
        for task, scenario, ctrl_kw, label, scored in tqdm(DEMO_RUNS, desc="demo", leave=False,
                                                           disable=None):
            traj = run_episode(task, "smc", scenario, 0, controller_overrides=ctrl_kw)
            m = traj.metrics()
            passed = meets(m, DEMO_TARGETS[task]) and not m["failed"]
            ok &= passed or not scored
            path = out_dir / (f"{task}_{scenario}" + ("_alpha" if ctrl_kw else "") + ".png")
            staged.write(path, "plot", lambda tmp, traj=traj: write_plot(traj, tmp, "png"))
            rows[task].append({"scenario": scenario, "controller": label, **m,
                               "target": ("met" if passed else "MISSED") if scored else "-",
                               "plot": str(path)})
    for task, task_rows in rows.items():
        print(DEMO_TITLES[task])
        print(format_table(task_rows, DEMO_COLUMNS[task]))
        print("targets: " + ", ".join(f"{k} <= {bound:g} {unit}".rstrip()
                                      for k, (bound, unit) in DEMO_TARGETS[task].items()))
        print()
    return 0 if ok else EXIT_FAILURE
