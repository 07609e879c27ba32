"""Does a learning-rate schedule or a KL stop steady a long PPO run? Validation curves per variant.

    python -m scripts.lr_stability [--steps 4000000] [--seeds 11 12] [--runs-dir runs/stability]
                                   [--out docs/results/lr_stability] [--keep-runs]

Trained 8x longer than its tuning trials (4M steps), the tuned bilateral gain-scheduled hybrid
(``configs/train/bilateral_scheduled_ppo_tuned.yaml``) found its best validation cost early and
then wandered. This script trains that config for ``--steps`` on each training seed in four
variants that differ in one key each:

- ``constant``: the config as it is (its tuned learning rate throughout);
- ``linear``: ``algo.lr_schedule=linear``, the same rate falling to 0 at the last step;
- ``target-kl``: ``algo.target_kl=0.002``, PPO's epochs stopped once the approximate KL
  divergence from the rollout's policy passes 1.5 x 0.002 (about 5x what the first updates
  reach, 4e-4, so it binds only on large steps);
- ``log-std-1.5``: ``algo.policy_kwargs.log_std_init=-1.5``, a third of the tuned exploration
  noise (the tuned -0.43 is a standard deviation of 0.65 in the policy's action units, and PPO
  improves the return of the noisy policy, not of its mean action, which validation runs).

It reads each run's validation costs (``progress.csv``: the geometric mean over the 32
validation episodes, every 250k steps as in the config's training) and writes ``<out>.json``
and ``<out>.png``: per variant and seed, the best cost and its step, the last cost, and the
worst cost after the first half of the run (how far it wanders once it has had time to
learn), beside the validation cost of the SMC (the hybrid's own step 0) and of the SMC re-tuned
for the same training distribution (``configs/benchmark/bilateral_tuned.yaml``'s
``smc-tuned-randomized``) on the same seeds; and how the arithmetic mean and the median of the
validation cost and the training return moved between the first validation and the last (the
return sums step costs, so it follows the mean; the benchmark selects and scores by the
geometric mean, which follows the typical episode).

Runs already finished with the same config under the same code are reused
(``finished_run``), so a stopped study resumes; a run cut short is trained again from its
start. ``--keep-runs`` also reuses finished runs that other code trained, recording each
run's code digest and whether it matches today's.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from smc_gym.agents.core.io import atomic_write_bytes, atomic_write_text, strict_json, versions
from smc_gym.agents.core.rollout import evaluate_batched
from smc_gym.agents.core.seeds import validation_seeds
from smc_gym.agents.core.stats import mean_log_cost
from smc_gym.agents.learning import config as train_config
from smc_gym.agents.learning.policy import learning_code_version, read_run_config
from smc_gym.agents.learning.train import finished_run, train
from smc_gym.config import parse_assignments

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "train" / "bilateral_scheduled_ppo_tuned.yaml"
RIVALS = ROOT / "configs" / "benchmark" / "bilateral_tuned.yaml"
#: one key changed per variant
VARIANTS: dict[str, list[str]] = {
    "constant": [],
    "linear": ["algo.lr_schedule=linear"],
    "target-kl": ["algo.target_kl=0.002"],
    "log-std-1.5": ["algo.policy_kwargs.log_std_init=-1.5"],
}


def _tuned_smc() -> dict[str, Any]:
    """The re-tuned SMC's gains, as the benchmark config names them."""
    raw = yaml.safe_load(RIVALS.read_text())
    (entry,) = [e for e in raw["entries"] if e.get("label") == "smc-tuned-randomized"]
    return {k.removeprefix("controller."): v for k, v in parse_assignments(entry["set"]).items()}


#: progress.csv's validation columns a curve keeps (and the training return beside them)
CURVE_COLUMNS = {"geomean": "val_cost_geomean", "mean": "val_cost_mean",
                 "median": "val_cost_median", "train_reward": "train_reward"}


def _curve(run_dir: Path) -> dict[str, np.ndarray]:
    """The validation rows of a run: steps and each of :data:`CURVE_COLUMNS` (the training
    return is that of the episodes finished before the validation; NaN at step 0)."""
    rows = []
    with open(run_dir / "progress.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["val_cost_geomean"]]
    out = {"steps": np.array([int(r["steps"]) for r in rows])}
    for key, col in CURVE_COLUMNS.items():
        out[key] = np.array([float(r[col]) if r[col] not in ("", None) else np.nan
                             for r in rows])
    return out


def _tb_scalars(run_dir: Path, tag: str) -> list[float] | None:
    """A scalar's values over the run from its tensorboard logs (None without tensorboard)."""
    try:
        from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    except ImportError:
        return None
    points = []
    for f in sorted((run_dir / "tb").rglob("events.out.tfevents.*")):
        acc = EventAccumulator(str(f))
        acc.Reload()
        if tag in acc.Tags()["scalars"]:
            points += [(e.step, e.value) for e in acc.Scalars(tag)]
    return [v for _, v in sorted(points)]


def _updates(run_dir: Path) -> dict[str, Any]:
    """How hard the trust region bound: PPO's epochs per update, and its approximate KL."""
    import zipfile

    with zipfile.ZipFile(run_dir / "model.zip") as z:  # SB3's saved attributes
        data = json.loads(z.read("data"))
    rollouts = data["num_timesteps"] / (data["n_steps"] * data["n_envs"])
    out = {"epochs_per_update_mean": data["_n_updates"] / rollouts, "n_epochs": data["n_epochs"]}
    kl = _tb_scalars(run_dir, "train/approx_kl")
    if kl:
        out.update(approx_kl_median=float(np.median(kl)), approx_kl_max=float(np.max(kl)))
    return out


def summary(curve: dict[str, np.ndarray], total: int) -> dict[str, Any]:
    """Best and last geometric-mean cost, the worst once half the run is done, and how the mean
    and median validation cost and the training return moved from the first validation to the
    last."""
    steps, costs = curve["steps"], curve["geomean"]
    i = int(np.argmin(costs))
    late = costs[steps >= total / 2]
    reward = curve["train_reward"][np.isfinite(curve["train_reward"])]
    return {"best": float(costs[i]), "best_steps": int(steps[i]), "last": float(costs[-1]),
            "worst_late": float(late.max()) if late.size else None,
            "validations": int(costs.size),
            "mean_first": float(curve["mean"][0]), "mean_last": float(curve["mean"][-1]),
            "median_first": float(curve["median"][0]),
            "median_last": float(curve["median"][-1]),
            "train_reward_first": float(reward[0]) if reward.size else None,
            "train_reward_last": float(reward[-1]) if reward.size else None}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4_000_000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[11, 12])
    ap.add_argument("--runs-dir", default="runs/stability")
    ap.add_argument("--out", default="docs/results/lr_stability")
    ap.add_argument("--keep-runs", action="store_true",
                    help="reuse finished runs of the same config that other code trained "
                         "(each run's code digest and whether it matches are recorded)")
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    code = learning_code_version("bilateral")
    runs: dict[str, dict[int, dict[str, Any]]] = {}
    for variant, sets in VARIANTS.items():
        for seed in args.seeds:
            cfg = train_config.load(CONFIG, [f"train.total_timesteps={args.steps}",
                                             f"train.seed={seed}",
                                             f"name=bilateral_sched_{variant}", *sets])
            run_dir = Path(args.runs_dir) / cfg["name"] / str(seed)
            done = finished_run(run_dir) and read_run_config(run_dir) == cfg
            trained_by = json.loads((run_dir / "versions.json").read_text()).get("code") \
                if done else None
            if not done or (trained_by != code and not args.keep_runs):
                train(cfg, run_dir, command=f"python -m scripts.lr_stability ({variant})",
                      force=True)
                trained_by = code
            curve = _curve(run_dir)
            compute = json.loads((run_dir / "compute.json").read_text())
            runs.setdefault(variant, {})[seed] = {
                **summary(curve, args.steps), "cpu_seconds": compute["cpu_seconds"],
                **_updates(run_dir), "code": trained_by, "code_matches": trained_by == code,
                "curve": {k: v.tolist() for k, v in curve.items()}}
    seeds = validation_seeds(cfg["eval"]["validation_episodes"])
    refs = {}
    for label, over in (("smc", None), ("smc-tuned-randomized", _tuned_smc())):
        ms = evaluate_batched("bilateral", "smc", cfg["scenario"], seeds,
                              controller_overrides=over)
        refs[label] = float(np.exp(mean_log_cost(m["cost"] for m in ms)))
    out = {"config": str(CONFIG.relative_to(ROOT)), "steps": args.steps, "seeds": args.seeds,
           "code": code,
           "variants": {v: VARIANTS[v] for v in VARIANTS}, "references": refs, "runs": runs,
           "command": " ".join(["python -m scripts.lr_stability",
                                *(sys.argv[1:] if argv is None else argv)]),
           "versions": versions(), "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path.with_suffix(".json"), strict_json(out, indent=1) + "\n")
    _plot(out, path.with_suffix(".png"))
    print(f"{'variant':10s} {'seed':>4s} {'best':>7s} {'at':>9s} {'last':>7s} "
          f"{'worst 2nd half':>14s} {'mean':>13s} {'median':>11s} {'train return':>17s} "
          f"{'CPU-s':>6s} {'median KL':>9s} {'epochs':>6s}")
    nan = float("nan")
    for variant, by_seed in runs.items():
        for seed, r in by_seed.items():
            print(f"{variant:10s} {seed:4d} {r['best']:7.3f} {r['best_steps']:9d} "
                  f"{r['last']:7.3f} {r['worst_late'] or nan:14.3f} "
                  f"{r['mean_first']:6.1f}>{r['mean_last']:6.1f} "
                  f"{r['median_first']:5.2f}>{r['median_last']:5.2f} "
                  f"{r['train_reward_first'] or nan:8.0f}>{r['train_reward_last'] or nan:8.0f} "
                  f"{r['cpu_seconds']:6.0f} {r.get('approx_kl_median', nan):9.2g} "
                  f"{r.get('epochs_per_update_mean', nan):6.2f}")
    print("  ".join(f"{k}: {v:.3f}" for k, v in refs.items()))


def _plot(out: dict[str, Any], path: Path) -> None:
    """Per variant (columns): the geometric-mean validation cost each run is selected by
    (top) and the arithmetic mean the training return sums (below), per training seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from smc_gym.agents.core.plots import label_log_axis

    n = len(out["runs"])
    fig, axes = plt.subplots(2, n, figsize=(4 * n, 6.2), sharex=True, sharey="row",
                             squeeze=False, layout="constrained")
    for col, (variant, by_seed) in enumerate(out["runs"].items()):
        for row, key in enumerate(("geomean", "mean")):
            ax = axes[row][col]
            for seed, r in by_seed.items():
                ax.plot(np.array(r["curve"]["steps"]) / 1e6, r["curve"][key], lw=1,
                        marker=".", label=f"seed {seed}")
            if key == "geomean":
                for (label, cost), ls in zip(out["references"].items(), ("--", ":")):
                    ax.axhline(cost, color="k", ls=ls, lw=1, label=label)
                ax.set_title(variant)
            ax.set_yscale("log")
            ax.grid(alpha=0.3, which="both")
        axes[1][col].set_xlabel("env steps (M)")
    for row in axes:
        label_log_axis(row[0].yaxis, *row[0].get_ylim())
    axes[0][0].set_ylabel("geometric mean (what selects)")
    axes[1][0].set_ylabel("arithmetic mean (what the return sums)")
    axes[0][-1].legend(fontsize=7)
    fig.suptitle("bilateral gain-scheduled hybrid, 8x its tuning trials: validation cost over "
                 "32 episodes", fontsize=10)
    atomic_write_bytes(path, lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    plt.close(fig)


if __name__ == "__main__":
    main()
