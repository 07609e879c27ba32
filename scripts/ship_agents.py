"""Copy trained runs into the package as shipped agents, with their recorded scores.

    python -m scripts.ship_agents RUN_DIR [RUN_DIR ...]
    python -m scripts.ship_agents --rescore          # re-measure score.json of every shipped
                                                     # agent (after a change of the metrics)

Each run's best model (by validation cost) goes to ``agents/shipped/<config name>/<training seed>/``
with its resolved config, command, versions, compute, ``eval.json`` and ``progress.csv`` (its
validation curve), plus ``score.json``: the run's metrics on 100 evaluation seeds of its training
scenario, measured now, which ``tests/test_shipped.py`` reproduces. ``smc-gym benchmark`` refers
to an agent as ``agent: <name>`` (every shipped training seed, or the ones its ``seeds`` name).

A shipped folder names no path of the machine it was trained on: the command's ``--runs-dir``
becomes ``runs``, paths inside the repository become relative, and the model forgets its
TensorBoard folder (SB3 stores it in the zip).
"""

from __future__ import annotations

import argparse
import re
import shutil
from pathlib import Path

from smc_gym.agents.benchmark.config import SHIPPED_DIR, shipped_agents, shipped_runs
from smc_gym.agents.core.io import strict_json
from smc_gym.agents.core.rollout import evaluate_batched
from smc_gym.agents.core.seeds import eval_seeds
from smc_gym.agents.core.stats import summarize
from smc_gym.agents.learning.policy import BEST_MODEL, BEST_NORM, read_run_config
from smc_gym.agents.learning.refs import run_factory

#: progress.csv carries the run's validation curve, so a benchmark of the shipped agents plots
#: their learning curves (the training seeds as a band) and what parity cost
FILES = ("config.yaml", "command.txt", "versions.json", "compute.json", "eval.json",
         "progress.csv", BEST_MODEL, BEST_NORM)
EPISODES = 100
REPO = Path(__file__).resolve().parents[1]


def ship(run_dir: Path) -> Path:
    cfg = read_run_config(run_dir)
    dest = SHIPPED_DIR / cfg["name"] / str(cfg["train"]["seed"])
    tmp = dest.with_name(dest.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for f in FILES:
        if (run_dir / f).is_file():
            shutil.copy2(run_dir / f, tmp / f)
    cmd = tmp / "command.txt"
    if cmd.is_file():
        text = cmd.read_text().replace(f"{REPO}/", "")
        cmd.write_text(re.sub(r"--runs-dir(=|\s+)\S+", "--runs-dir runs", text))
    _forget_tensorboard_dir(cfg, tmp / BEST_MODEL)
    write_score(tmp)
    shutil.rmtree(dest, ignore_errors=True)
    tmp.rename(dest)
    return dest


def write_score(agent_dir: Path) -> None:
    """``score.json``: the agent's metrics on the first 100 evaluation seeds of its training
    scenario, measured now (the model is not touched)."""
    cfg = read_run_config(agent_dir)
    task, factory, _ = run_factory(agent_dir)
    seeds = list(eval_seeds(EPISODES))
    rows = evaluate_batched(task, factory, cfg["scenario"], seeds)
    score = {"scenario": cfg["scenario"], "seeds": seeds, "cost": [m["cost"] for m in rows],
             "summary": summarize(rows)}
    (agent_dir / "score.json").write_text(strict_json(score, indent=1) + "\n")


def _forget_tensorboard_dir(cfg: dict, model_path: Path) -> None:
    from smc_gym.agents.learning.policy import algo_class

    model = algo_class(cfg["algo"]["name"]).load(model_path, device="cpu")
    if model.tensorboard_log is not None:
        model.tensorboard_log = None
        model.save(model_path)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m scripts.ship_agents", description=__doc__)
    ap.add_argument("runs", nargs="*", type=Path)
    ap.add_argument("--rescore", action="store_true",
                    help="re-measure score.json of every shipped agent")
    args = ap.parse_args(argv)
    if args.rescore:
        for name in shipped_agents():
            for run in shipped_runs(name):
                write_score(run)
                print(f"re-scored {name}/{run.name}")
    elif not args.runs:
        ap.error("give run folders to ship, or --rescore")
    for run in args.runs:
        dest = ship(run)
        print(f"shipped {run} -> {dest}")


if __name__ == "__main__":
    main()
