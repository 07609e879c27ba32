"""The ``smc-gym`` command line.

    smc-gym list
    smc-gym simulate --task contact --controller smc --scenario paper-limit12 --seed 0 \\
        --out run.npz --plot run.png [--json] [--set env.<field>=V] [--set controller.<field>=V]
    smc-gym demo [--out-dir demo]

Bad input is a one-line ``smc-gym: error: ...`` on stderr and exit code 2; nothing already
written is touched (files are written atomically, after the run succeeded).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from smc_gym.config import ConfigError, parse_assignments, split_sections

EXIT_USAGE = 2


class UsageError(Exception):
    """Bad user input; the message is one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line instead of usage + message
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


# --- helpers -------------------------------------------------------------------------------------

def _writable(path: str | None, suffixes: tuple[str, ...], what: str) -> Path | None:
    if path is None:
        return None
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise UsageError(f"{what} {path!r} must end with one of {', '.join(suffixes)}")
    if p.is_dir():
        raise UsageError(f"{what} {path!r} is a directory; give a file name")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise UsageError(f"{what} {path!r}: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise UsageError(f"{what} {path!r} is not writable")
    return p


def _seed(text: str) -> int:
    value = int(text) if text.lstrip("-").isdigit() else -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"invalid seed {text!r}: expected an integer >= 0")
    return value


def _fmt(v: Any) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def format_table(rows: list[dict[str, Any]], columns: list[str]) -> str:
    cells = [[_fmt(r.get(c)) for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    line = "  ".join(c.ljust(w) for c, w in zip(columns, widths))
    sep = "  ".join("-" * w for w in widths)
    body = ["  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join([line, sep, *body])


def _overrides(items: list[str]) -> tuple[dict, dict]:
    sections = split_sections(parse_assignments(items), ("env", "controller"))
    return sections["env"], sections["controller"]


# --- verbs ---------------------------------------------------------------------------------------

def cmd_list(args: argparse.Namespace) -> None:
    from baselines import CONTROLLERS
    from smc_gym.scenarios import range_table
    from smc_gym.tasks import TASK_SPECS

    for name, spec in TASK_SPECS.items():
        if args.task and name != args.task:
            continue
        print(f"task {name}  (env {spec.env_id})")
        print("  scenarios:")
        for sc in spec.scenarios:
            print(f"    {sc.name:18s} {sc.description}")
        print("  controllers:")
        for cname, c in CONTROLLERS[name].items():
            print(f"    {cname:18s} {c.description}")
        if args.ranges:
            sampled = [sc for sc in spec.scenarios if sc.ranges]
            print("  sampled ranges:")
            print("\n".join("    " + line for line in range_table(sampled).splitlines()))


def cmd_simulate(args: argparse.Namespace) -> None:
    from agents.rollout import run_episode, save_npz
    from smc_gym.tasks import TASK_SPECS

    out = _writable(args.out, (".npz",), "--out")
    plot = _writable(args.plot, (".png", ".pdf", ".svg"), "--plot")
    env_kw, ctrl_kw = _overrides(args.set)
    spec = TASK_SPECS[args.task]
    args.scenario = args.scenario or spec.default_scenario
    spec.scenarios.get(args.scenario)  # fail before any work
    traj = run_episode(args.task, args.controller, args.scenario, args.seed, env_kw, ctrl_kw)
    traj.meta["command"] = args.command
    m = traj.metrics()
    if out:
        save_npz(traj, out)
    if plot:
        from agents.plots import save_plot

        save_plot(traj, plot)
    if args.json:
        print(json.dumps({"metrics": m, "failure": traj.meta["failure"],
                          "task": args.task, "scenario": args.scenario,
                          "controller": args.controller, "seed": args.seed}))
    else:
        print(f"{args.task} / {args.scenario} / {args.controller} / seed {args.seed}"
              + (f"  FAILED: {traj.meta['failure']}" if traj.meta["failure"] else ""))
        print(format_table([{"metric": k, "value": v} for k, v in m.items()],
                           ["metric", "value"]))
        for what, p in (("trajectory", out), ("plot", plot)):
            if p:
                print(f"wrote {what} {p}")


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


def meets(metrics: dict[str, Any], targets: dict[str, tuple[float, str]]) -> bool:
    """Every target metric that applies (is not None) is at or below its bound."""
    return all(metrics[k] is None or metrics[k] <= bound for k, (bound, _) in targets.items())


def cmd_demo(args: argparse.Namespace) -> None:
    from tqdm import tqdm

    from agents.plots import save_plot
    from agents.rollout import run_episode

    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    _writable(str(out_dir / "probe.png"), (".png",), "--out-dir")
    rows: dict[str, list[dict[str, Any]]] = {task: [] for task in DEMO_TARGETS}
    ok = True
    for task, scenario, ctrl_kw, label, scored in tqdm(DEMO_RUNS, desc="demo", leave=False,
                                                       disable=None):
        traj = run_episode(task, "smc", scenario, 0, controller_overrides=ctrl_kw)
        m = traj.metrics()
        passed = meets(m, DEMO_TARGETS[task]) and not m["failed"]
        ok &= passed or not scored
        name = f"{task}_{scenario}" + ("_alpha" if ctrl_kw else "") + ".png"
        save_plot(traj, out_dir / name)
        rows[task].append({"scenario": scenario, "controller": label, **m,
                           "target": ("met" if passed else "MISSED") if scored else "-",
                           "plot": str(out_dir / name)})
    for task, task_rows in rows.items():
        print(DEMO_TITLES[task])
        print(format_table(task_rows, DEMO_COLUMNS[task]))
        print("targets: " + ", ".join(f"{k} <= {bound:g} {unit}".rstrip()
                                      for k, (bound, unit) in DEMO_TARGETS[task].items()))
        print()
    if not ok:
        raise SystemExit(1)


# --- entry point ---------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    from smc_gym.tasks import TASK_SPECS

    tasks = list(TASK_SPECS)
    ap = _Parser(prog="smc-gym", description="Learned controllers vs sliding-mode control.")
    sub = ap.add_subparsers(dest="verb", required=True, parser_class=_Parser)

    p = sub.add_parser("list", help="list tasks, scenarios and controllers")
    p.add_argument("--task", choices=tasks)
    p.add_argument("--ranges", action="store_true", help="also print the sampled-range tables")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("simulate", help="run one episode of a controller and print its metrics")
    p.add_argument("--task", choices=tasks, default="contact")
    p.add_argument("--controller", default="smc", help="see `smc-gym list`")
    p.add_argument("--scenario", help="see `smc-gym list` (default: nominal for contact, "
                   "sponge for bilateral)")
    p.add_argument("--seed", type=_seed, default=0, help="episode seed, an integer >= 0")
    p.add_argument("--out", help="write the trajectory to this .npz")
    p.add_argument("--plot", help="write a plot to this .png/.pdf/.svg")
    p.add_argument("--json", action="store_true", help="print metrics as JSON")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override env.<field> or controller.<field> (repeatable)")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("demo", help="SMC on the paper's scenarios of both tasks: metrics, plots")
    p.add_argument("--out-dir", default="demo")
    p.set_defaults(func=cmd_demo)
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    args.command = shlex.join(["smc-gym", *argv])
    try:
        # Overflow in a controller is caught where it matters (a non-finite action raises a
        # ValueError naming it), so NumPy's warnings would only add lines to the one-line error.
        with np.errstate(all="ignore"):
            args.func(args)
    except (UsageError, ConfigError) as exc:
        print(f"smc-gym: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ValueError as exc:  # invalid parameter combinations raised by the envs
        print(f"smc-gym: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        print(f"smc-gym: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE
    return 0


if __name__ == "__main__":
    sys.exit(main())
