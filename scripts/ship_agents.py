"""Copy trained runs into the package as shipped agents, with their recorded scores.

    python -m scripts.ship_agents RUN_DIR [RUN_DIR ...]

Each run's best model (by validation cost) goes to ``agents/shipped/<config name>/`` with its
resolved config, command, versions, compute and ``eval.json``, plus ``score.json``: the agent's
metrics on 100 evaluation seeds of its training scenario, measured now, which
``tests/test_shipped.py`` reproduces. ``smc-gym benchmark`` refers to them as ``agent: <name>``.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from agents.benchmark import SHIPPED_DIR
from agents.evaluate import evaluate_batched, summarize
from agents.policy import BEST_MODEL, BEST_NORM, read_run_config, run_factory
from agents.rollout import strict_json
from agents.seeds import eval_seeds

FILES = ("config.yaml", "command.txt", "versions.json", "compute.json", "eval.json",
         BEST_MODEL, BEST_NORM)
EPISODES = 100


def ship(run_dir: Path) -> Path:
    cfg = read_run_config(run_dir)
    dest = SHIPPED_DIR / cfg["name"]
    tmp = dest.with_name(dest.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for f in FILES:
        if (run_dir / f).is_file():
            shutil.copy2(run_dir / f, tmp / f)
    task, factory, _ = run_factory(tmp)
    seeds = list(eval_seeds(EPISODES))
    rows = evaluate_batched(task, factory, cfg["scenario"], seeds)
    score = {"scenario": cfg["scenario"], "seeds": seeds, "cost": [m["cost"] for m in rows],
             "summary": summarize(rows)}
    (tmp / "score.json").write_text(strict_json(score, indent=1) + "\n")
    shutil.rmtree(dest, ignore_errors=True)
    tmp.rename(dest)
    return dest


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m scripts.ship_agents", description=__doc__)
    ap.add_argument("runs", nargs="+", type=Path)
    for run in ap.parse_args(argv).runs:
        dest = ship(run)
        print(f"shipped {run} -> {dest}")


if __name__ == "__main__":
    main()
