"""What an evaluation cell costs: the SMC and every shipped agent on the quick benchmark's
suites, against the physics alone, measured in one process and one run.

    python -m scripts.cell_cost [--repeats 3] [--episodes 100] [--out runs/speed/cells.json]

For each task, the cells of one entry on all of the task's suites in ``quick.yaml`` are one
lockstep rollout (``smc_gym.agents.core.rollout.evaluate_group``, as the benchmark runs them).
Per entry: CPU-seconds per cell (the group's process time over its number of suites, the median
of ``--repeats``, model loading excluded), its ratio to the SMC's cell on the same suites (the
design's target: at most 1.3), and the physics floor, the compiled step kernel alone on the
same episodes with zero actions. One torch thread; the 1-minute load average before and after is
part of the output, since a shared machine slows every figure (the ratios less so).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from smc_gym.agents.benchmark.config import config_path, load_config, shipped_agents, shipped_runs
from smc_gym.agents.core.io import atomic_write_bytes, strict_json, versions
from smc_gym.agents.core.rollout import evaluate_group
from smc_gym.agents.core.seeds import eval_seeds
from smc_gym.tasks import TASK_SPECS, compile_kernels


def _median_cpu(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


def physics_seconds(task: str, jobs: list[tuple[str, dict, list[int]]], repeats: int) -> float:
    """Process time of the step kernel alone on the jobs' episodes (zero actions), per job."""
    spec = TASK_SPECS[task]

    def run() -> None:
        for scenario, env, seeds in jobs:
            venv = gym.make_vec(spec.env_id, num_envs=len(seeds), scenario=scenario, **env)
            venv.reset(seed=seeds)
            sim = venv.unwrapped.sim
            steps = max(int(p.max_steps) for p in venv.unwrapped.params)
            action = np.zeros_like(sim.prev_action)
            for _ in range(steps):
                sim.step(action)
            venv.close()

    return _median_cpu(run, repeats) / len(jobs)


def measure(episodes: int, repeats: int) -> dict[str, Any]:
    import torch

    from smc_gym.agents.learning.refs import run_factory

    torch.set_num_threads(1)
    compile_kernels()
    cfg = load_config(config_path("quick"))
    seeds = list(eval_seeds(episodes))
    by_task: dict[str, list] = {}
    for suite in cfg["suites"]:
        by_task.setdefault(suite["task"], []).append((suite["scenario"], suite["env"], seeds))
    agents: dict[str, list[tuple[str, Any]]] = {t: [] for t in by_task}
    for name in shipped_agents():
        task, factory, _ = run_factory(shipped_runs(name)[0])
        if task in agents:
            agents[task].append((name, factory))
    rows = []
    for task, jobs in by_task.items():
        floor = physics_seconds(task, jobs, repeats)
        smc = _median_cpu(lambda j=jobs, t=task: evaluate_group(t, "smc", j), repeats) / len(jobs)
        rows.append({"task": task, "entry": "smc", "cpu_s_per_cell": smc, "ratio_to_smc": 1.0,
                     "physics_s_per_cell": floor})
        for name, factory in agents[task]:
            evaluate_group(task, factory, [(s, e, seeds[:16]) for s, e, _ in jobs[:1]])  # warm
            c = _median_cpu(lambda j=jobs, t=task, f=factory: evaluate_group(t, f, j),
                            repeats) / len(jobs)
            rows.append({"task": task, "entry": name, "cpu_s_per_cell": c,
                         "ratio_to_smc": c / smc, "physics_s_per_cell": floor})
            print(f"  {task:10s} {name:45s} {c:6.3f} CPU-s a cell, {c / smc:4.2f}x the SMC",
                  flush=True)
    return {"rows": rows}


def markdown(res: dict[str, Any]) -> str:
    lines = [f"`{res['command']}`, {res['date']}, load average {res['load_before']:.2f} before, "
             f"{res['load_after']:.2f} after; {res['episodes']} episodes a cell, median of "
             f"{res['repeats']}.", "",
             "| task | entry | CPU-s a cell | x the SMC | physics alone |", "|---|---|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| {r['task']} | `{r['entry']}` | {r['cpu_s_per_cell']:.3f} | "
                     f"{r['ratio_to_smc']:.2f} | {r['physics_s_per_cell']:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--out", default="runs/speed/cells.json")
    args = p.parse_args(argv)
    if args.episodes < 16 or args.repeats < 1:
        p.error("--episodes must be >= 16 and --repeats >= 1")
    before = os.getloadavg()[0]
    res = measure(args.episodes, args.repeats)
    res.update({"command": "python -m scripts.cell_cost " + " ".join(argv or []),
                "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                "load_before": before, "load_after": os.getloadavg()[0],
                "episodes": args.episodes, "repeats": args.repeats, "versions": versions()})
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out, lambda tmp: Path(tmp).write_text(strict_json(res)))
    md = markdown(res)
    atomic_write_bytes(out.with_suffix(".md"), lambda tmp: Path(tmp).write_text(md))
    print(md)
    return res


if __name__ == "__main__":
    main()
