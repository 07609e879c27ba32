"""``smc-gym evaluate``: score a run folder, a baseline, a hybrid or an outside policy on the
evaluation seeds.

    smc-gym evaluate runs/contact_ppo/1 --scenario heldout --episodes 100 [--json]
    smc-gym evaluate smc --task contact --scenario heldout --episodes 100 [--out trajs.npz]
    smc-gym evaluate my_policies:make_controller --task contact
    smc-gym evaluate exported/policy.onnx          # with exported/policy.yaml beside it

How a reference is read (a baseline name wins over a folder of the same name, which is written
``./smc``) is in ``smc_gym.agents.learning.refs``; outside policies and their sidecar in
``smc_gym.agents.learning.outside`` and docs/outside_policies.md.

Episodes run batched through the task's native vector env on the fixed evaluation seeds (the
same seeds for every controller); each metric is reported as mean, IQM, min and max with the
failure count, and the SMC on the same seeds is the reference (``--no-reference`` skips it).
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from smc_gym.agents.cli._common import (
    StagedOutputs,
    UsageError,
    check_env_keys,
    failure_summary,
    format_table,
    metric_unit,
    output_path,
    overrides,
)

if TYPE_CHECKING:
    from collections.abc import Mapping
    from typing import Any

    from smc_gym.agents.core.stats import Comparison

HELP = "score a run folder, a baseline or an outside policy on the evaluation seeds"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from smc_gym.tasks import TASK_SPECS

    p.add_argument("controller", help="a baseline name, a run folder (runs/<name>/<seed>; "
                   "./smc for a folder named like a baseline), module:callable, or a policy "
                   "file (.pt TorchScript, .pt2 torch.export, .onnx) with its <stem>.yaml sidecar")
    p.add_argument("--task", choices=[*TASK_SPECS],
                   help="needed for a baseline name or module:callable; checked for the rest")
    p.add_argument("--scenario", help="default: the run's (or the sidecar's) training "
                   "scenario, or the task's")
    p.add_argument("--episodes", type=int, default=100, help="evaluation seeds (1..1000)")
    p.add_argument("--json", action="store_true", help="print strict JSON")
    p.add_argument("--out", help="write every episode's trajectory to this .npz")
    p.add_argument("--no-reference", action="store_true", help="do not run the SMC alongside")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override env.<field> (repeatable)")
    p.add_argument("--torch-threads", type=int, default=1, metavar="N",
                   help="torch threads for a learned policy (default 1: the same numbers on "
                        "every machine)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from smc_gym.agents.core.io import strict_json
    from smc_gym.agents.core.rollout import rollout_batched
    from smc_gym.agents.core.seeds import eval_seeds
    from smc_gym.agents.core.stats import summarize
    from smc_gym.agents.learning.outside import is_callable_ref
    from smc_gym.agents.learning.refs import controller_factory
    from smc_gym.scenarios import selected_on_test
    from smc_gym.tasks import TASK_SPECS

    if not 1 <= args.torch_threads <= 64:
        raise UsageError(f"--torch-threads must be in 1..64, got {args.torch_threads}")
    out = output_path(args.out, (".npz",), "--out")
    env_kw = overrides(args.set, ("env",))["env"]
    task, ctrl, label = controller_factory(args.controller, args.task)
    if not isinstance(ctrl, str):
        _torch_threads(args.torch_threads, is_callable_ref(args.controller))
    check_env_keys(task, env_kw)
    spec = TASK_SPECS[task]
    scenario = args.scenario or getattr(ctrl, "scenario", None) or spec.default_scenario
    spec.scenarios.get(scenario).base(env_kw)  # names and values, before any work
    seeds = list(eval_seeds(args.episodes))
    trajs = rollout_batched(task, ctrl, scenario, seeds, env_overrides=env_kw,
                            progress=not args.quiet)
    metrics = [{"seed": t.meta["seed"], **t.metrics()} for t in trajs]
    ref = None
    if not args.no_reference and ctrl != "smc":
        ref = [{"seed": t.meta["seed"], **t.metrics()} for t in
               rollout_batched(task, "smc", scenario, seeds, env_overrides=env_kw,
                               progress=not args.quiet)]
    # a run scored on the scenario and overrides it trained on, where nothing is sampled: its
    # checkpoint was chosen on these episodes (up to sensor noise), so no verdict; a policy
    # file's sidecar names a scenario but not how its checkpoint was chosen: it is tested
    on_test = (hasattr(ctrl, "scenario") and hasattr(ctrl, "env")
               and selected_on_test(spec.scenarios, ctrl.scenario, ctrl.env, scenario, env_kw))
    summary = {"controller": label, "task": task, "scenario": scenario,
               "seeds": [seeds[0], seeds[-1]],
               **summarize(metrics, ref, selected_on_test=on_test)}
    with StagedOutputs() as staged:
        if out:
            staged.write(out, "--out", lambda tmp: _write_all(trajs, tmp))
    if args.json:
        print(strict_json(summary))
        return 0
    rows = [{"metric": k, **v, "unit": metric_unit(task, k)}
            for k, v in summary["metrics"].items()]
    failed = [(t.meta["seed"], t.meta["failure"]) for t in trajs if t.meta["failure"]]
    what = f": {failure_summary(failed)}" if failed else ""
    print(f"{label} on {task}/{scenario}: {summary['episodes']} episodes (evaluation seeds "
          f"{seeds[0]}..{seeds[-1]}), {summary['failures']} failures{what}")
    print(format_table(rows, ["metric", "mean", "iqm", "min", "max", "n", "unit"]))
    if ref is not None:
        r = summary["reference_cost"]
        print(f"SMC on the same seeds: cost mean {r['mean']:.4g}, IQM {r['iqm']:.4g}; "
              f"better than the SMC on {summary['better_than_reference']}/{len(seeds)} seeds")
        if "score" in summary:
            print(f"score cost_SMC/cost: {score_line(summary['score'])}")
    return 0


def _torch_threads(n: int, may_import: bool) -> None:
    """``n`` torch threads if torch serves the policy: a run folder or a TorchScript file has
    imported it already, an outside callable may import it later; an ONNX policy needs no
    torch (and onnxruntime runs on one thread)."""
    import sys

    torch = sys.modules.get("torch")
    if torch is None and may_import:
        try:
            import torch
        except ImportError:
            return
    if torch is not None:
        torch.set_num_threads(n)


def score_line(sc: Comparison | Mapping[str, Any]) -> str:
    """The benchmark's headline figures of one comparison (or its JSON record), as one
    line."""
    from smc_gym.agents.core.stats import Comparison

    sc = Comparison.of(sc)
    ci = sc.score_ci
    untested = ("selected on the test episode" if sc.selected_on_test else "n = 1")
    interval = f" [{ci[0]:.4g}, {ci[1]:.4g}]" if ci else f" ({untested}, no interval)"
    return (f"geometric mean {sc.score_geomean:.4g}{interval}, share of seeds won "
            f"{sc.p_improve:.4g} ({sc.wins} won, {sc.ties} tied of "
            f"{sc.distinct_episodes} distinct episodes), {sc.failures} failures "
            f"({sc.failures_reference} for the SMC), mean-ratio {sc.mean_ratio:.4g}: "
            f"{sc.verdict}" + (f" ({sc.interval_covers})" if sc.interval_covers else ""))


def _write_all(trajs, tmp: str) -> None:
    """Every episode's signals as ``<signal>_<seed>`` arrays plus one JSON metadata string."""
    import json

    import numpy as np

    arrays = {f"{k}_{t.meta['seed']}": v for t in trajs for k, v in t.signals.items()}
    meta = json.dumps({"episodes": [t.meta for t in trajs]}, default=str)
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays, meta=np.array(meta))

