"""Do 16 validation episodes over-select? The optimism of every shipped run's chosen checkpoint.

    python -m scripts.selection_bias [--fresh 100] [--out docs/results/selection_bias.json]

Training keeps the checkpoint with the lowest geometric-mean validation cost over
``eval.validation_episodes`` (16) fixed validation seeds. Picking the minimum of noisy estimates
is optimistic: the chosen checkpoint looks better on those seeds than it is. Per shipped run this
script measures

    optimism = [log best_val - log model_fresh] - [log smc_val - log smc_fresh]

``best_val`` is the run's recorded best validation cost; ``model_fresh`` the chosen model's
geometric-mean cost on ``--fresh`` episodes of its training distribution with seeds from the
tuning range (never validation, training or evaluation seeds); ``smc_val`` and ``smc_fresh``
the SMC's on the same two seed sets. The SMC's term removes what is only the fixed difficulty
of the 16 validation seeds, the same for every checkpoint. Below 0: the selection flattered the
chosen checkpoint. Only runs trained on a scenario that samples parameters count towards the
verdict (on one that samples none, every validation episode is the same one up to sensor noise
and there is nothing to over-select). The verdict: 16 episodes over-select when the mean
optimism over those runs is beyond the benchmark's minimum effect (1 %, ``log 1.01``) and its
95 % t-interval excludes 0; then validation should use 32.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from smc_gym.agents.benchmark.config import shipped_agents, shipped_runs
from smc_gym.agents.core.io import atomic_write_bytes, strict_json, versions
from smc_gym.agents.core.rollout import evaluate_group
from smc_gym.agents.core.seeds import tuning_seeds, validation_seeds
from smc_gym.agents.core.stats import MIN_EFFECT, mean_log_cost
from smc_gym.agents.learning.policy import read_run_config
from smc_gym.agents.learning.refs import run_factory
from smc_gym.tasks import TASK_SPECS


def _mean_log(task: str, controller: Any, scenario: str, env: dict, seeds: list[int]) -> float:
    (metrics,) = evaluate_group(task, controller, [(scenario, env, seeds)])
    return mean_log_cost(m["cost"] for m in metrics)


def measure(fresh: int) -> dict[str, Any]:
    import torch

    torch.set_num_threads(1)
    fresh_seeds = list(tuning_seeds(fresh))
    rows, smc_cache = [], {}
    for name in shipped_agents():
        for run in shipped_runs(name):
            cfg = read_run_config(run)
            compute = json.loads((Path(run) / "compute.json").read_text())
            best_val = compute.get("best_val_cost")
            if best_val is None:
                continue
            val_seeds = list(validation_seeds(cfg["eval"]["validation_episodes"]))
            task, factory, label = run_factory(run)
            key = (task, cfg["scenario"], json.dumps(cfg["env"], sort_keys=True), len(val_seeds))
            if key not in smc_cache:
                smc_cache[key] = (_mean_log(task, "smc", cfg["scenario"], cfg["env"], val_seeds),
                                  _mean_log(task, "smc", cfg["scenario"], cfg["env"],
                                            fresh_seeds))
            smc_val, smc_fresh = smc_cache[key]
            model_fresh = _mean_log(task, factory, cfg["scenario"], cfg["env"], fresh_seeds)
            optimism = (math.log(best_val) - model_fresh) - (smc_val - smc_fresh)
            samples = bool(TASK_SPECS[task].scenarios.get(cfg["scenario"]).ranges)
            rows.append({"agent": name, "run": label, "scenario": cfg["scenario"],
                         "scenario_samples": samples,
                         "validation_episodes": len(val_seeds), "best_val_cost": best_val,
                         "model_fresh_geomean": math.exp(model_fresh),
                         "smc_val_geomean": math.exp(smc_val),
                         "smc_fresh_geomean": math.exp(smc_fresh), "optimism": optimism})
            print(f"  {label:45s} optimism {optimism:+.4f}", flush=True)
    return {"rows": rows, "fresh_episodes": fresh, **verdict(rows)}


def verdict(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The mean optimism of the runs on sampling scenarios, its t-interval, and the call."""
    o = np.array([r["optimism"] for r in rows if r["scenario_samples"]])
    half = float(stats.t.ppf(0.975, o.size - 1) * o.std(ddof=1) / math.sqrt(o.size))
    mean = float(o.mean())
    over = bool(mean < -math.log1p(MIN_EFFECT) and mean + half < 0)
    return {"runs": int(o.size), "mean_optimism": mean, "ci": [mean - half, mean + half],
            "median_optimism": float(np.median(o)), "worst_optimism": float(o.min()),
            "margin": -math.log1p(MIN_EFFECT), "over_select": over}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fresh", type=int, default=100, help="fresh episodes per run (tuning seeds)")
    p.add_argument("--out", default="docs/results/selection_bias.json")
    args = p.parse_args(argv)
    if not 16 <= args.fresh <= 1000:
        p.error("--fresh must be in 16..1000")
    res = measure(args.fresh)
    res.update({"command": "python -m scripts.selection_bias " + " ".join(argv or []),
                "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                "versions": versions()})
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out, lambda tmp: Path(tmp).write_text(strict_json(res)))
    print(f"{res['runs']} runs: mean optimism {res['mean_optimism']:+.4f} "
          f"[{res['ci'][0]:+.4f}, {res['ci'][1]:+.4f}], median {res['median_optimism']:+.4f}, "
          f"worst {res['worst_optimism']:+.4f} (the minimum effect: {res['margin']:+.4f}); "
          f"16 episodes {'over-select' if res['over_select'] else 'do not over-select'}")
    return res


if __name__ == "__main__":
    main()
