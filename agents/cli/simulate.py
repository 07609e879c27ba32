"""``smc-gym simulate``: one episode of a controller; prints its metrics (a table or strict
JSON) and optionally writes the trajectory (``.npz``) and a plot."""

from __future__ import annotations

import argparse

from smc_gym.agents.cli._common import (
    StagedOutputs,
    check_env_keys,
    failure_text,
    format_table,
    metric_unit,
    output_path,
    overrides,
    seed_arg,
)

HELP = "run one episode of a controller and print its metrics"
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from smc_gym.tasks import TASK_SPECS

    p.add_argument("--task", choices=[*TASK_SPECS], default="contact")
    p.add_argument("--controller", default="smc", help="see `smc-gym list`")
    p.add_argument("--scenario", help="see `smc-gym list` (default: the task's, nominal for "
                   "contact, sponge for bilateral)")
    p.add_argument("--seed", type=seed_arg, default=0, help="episode seed, an integer >= 0")
    p.add_argument("--out", help="write the trajectory to this .npz")
    p.add_argument("--plot", help=f"write a plot to this {'/'.join(PLOT_SUFFIXES)}")
    p.add_argument("--json", action="store_true",
                   help="print the metrics as strict JSON (a non-finite number is null)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override env.<field> (see `smc-gym list --fields`) or "
                        "controller.<field> (repeatable)")


def run(args: argparse.Namespace) -> None:
    from smc_gym.agents.core.io import strict_json
    from smc_gym.agents.core.rollout import run_episode, write_npz
    from smc_gym.tasks import TASK_SPECS

    out = output_path(args.out, (".npz",), "--out")
    plot = output_path(args.plot, PLOT_SUFFIXES, "--plot")
    sections = overrides(args.set)
    env_kw, ctrl_kw = sections["env"], sections["controller"]
    check_env_keys(args.task, env_kw)
    spec = TASK_SPECS[args.task]
    scenario_name = spec.default_scenario if args.scenario is None else args.scenario
    # run_episode checks the scenario, every env field (only parameter fields, never other
    # gym.make arguments) and the controller before it steps
    traj = run_episode(args.task, args.controller, scenario_name, args.seed, env_kw, ctrl_kw)
    traj.meta["command"] = args.command
    m = traj.metrics()
    with StagedOutputs() as staged:
        if out:
            staged.write(out, "--out", lambda tmp: write_npz(traj, tmp))
        if plot:
            from smc_gym.agents.core.plots import write_plot

            fmt = plot.suffix.lower().lstrip(".")
            staged.write(plot, "--plot", lambda tmp: write_plot(traj, tmp, fmt))
    if args.json:
        print(strict_json({"metrics": m, "failure": traj.meta["failure"], "task": args.task,
                           "scenario": scenario_name, "controller": args.controller,
                           "seed": args.seed}))
    else:
        failed = failure_text(traj.meta["failure"], _end_time(traj))
        print(f"{args.task} / {scenario_name} / {args.controller} / seed {args.seed}"
              + (f"  {failed}" if failed else ""))
        print(format_table([{"metric": k, "value": v, "unit": metric_unit(args.task, k)}
                            for k, v in m.items()], ["metric", "value", "unit"]))
        if failed:
            print("the metrics cover the samples before the failure; the cost includes the "
                  "failure's penalty")
        for what, p in (("trajectory", out), ("plot", plot)):
            if p:
                print(f"wrote {what} {p}")



def _end_time(traj) -> float | None:
    """The time of an episode's last recorded sample [s] (where a failed one ended)."""
    t = traj.signals.get("t")
    return float(t[-1]) if t is not None and len(t) else None
