"""Learning curves and what a learner costs: the validation a run already records
(``progress.csv``: env steps, CPU-seconds, the geometric-mean validation cost, which is the
benchmark's statistic and the model selection's) against the SMC and the other baselines scored
the same way on the same validation seeds, scenario and overrides.

For an entry with several training seeds the curve is the median over seeds with the range as a
band, against env steps and against CPU-seconds (each seed's own clock, on a common grid).
:func:`time_to` reports when a learner first reaches a baseline (parity: the median over seeds
at or below the baseline's validation cost) and when it first beats it significantly (every
seed's validation cost below the baseline's, which for 5 seeds is a one-sided sign test at
p = 1/32; with fewer seeds it is not reported). A learner that never gets there says so.
:func:`last_half_trend` says whether training settled: over the last half of each seed's
validations, whether the cost still rises (Kendall's tau, one-sided) and how far it ever rose
above the best so far.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from smc_gym.agents.core.plots import label_log_axis, save_figure
from smc_gym.agents.core.selection import mean_log_cost

#: the fewest training seeds for "significantly better" (sign test, p = 1/32 < 0.05)
MIN_SEEDS_SIGNIFICANT = 5
#: the fewest validations in a last half for a trend test (Kendall's tau on fewer says nothing)
MIN_TREND_POINTS = 4


def read_curve(run_dir: str | Path) -> dict[str, np.ndarray] | None:
    """``{steps, cpu_seconds, cost}`` of a run's validations, or ``None`` if it has none."""
    path = Path(run_dir) / "progress.csv"
    if not path.is_file():
        return None
    # the geometric mean, the benchmark's statistic (runs that predate it record none)
    rows = [r for r in csv.DictReader(path.open()) if r.get("val_cost_geomean")]
    if not rows:
        return None
    return {"steps": np.array([float(r["steps"]) for r in rows]),
            "cpu_seconds": np.array([float(r["cpu_seconds"]) for r in rows]),
            "cost": np.array([float(r["val_cost_geomean"]) for r in rows])}


def on_grid(curves: Sequence[Mapping[str, np.ndarray]], x: str, n: int = 60
            ) -> tuple[np.ndarray, np.ndarray]:
    """(grid, costs (seeds, grid)): each seed's cost as a step function of ``x`` (the last
    validation so far), on a grid up to where every seed has data."""
    hi = min(float(c[x][-1]) for c in curves)
    lo = max(float(c[x][0]) for c in curves)
    grid = np.linspace(lo, hi, n) if hi > lo else np.array([hi])
    out = np.empty((len(curves), grid.size))
    for i, c in enumerate(curves):
        idx = np.searchsorted(c[x], grid, side="right") - 1
        out[i] = c["cost"][np.clip(idx, 0, len(c["cost"]) - 1)]
    return grid, out


def time_to(curves: Sequence[Mapping[str, np.ndarray]], level: float) -> dict[str, Any]:
    """When the entry first reaches ``level`` (parity) and first beats it on every seed
    (significant with at least :data:`MIN_SEEDS_SIGNIFICANT` seeds), in env steps and in
    CPU-seconds (the slowest seed's clock at that validation); ``None`` where it never does."""
    n = min(len(c["cost"]) for c in curves)
    costs = np.stack([c["cost"][:n] for c in curves])
    steps = np.stack([c["steps"][:n] for c in curves]).max(axis=0)
    cpu = np.stack([c["cpu_seconds"][:n] for c in curves]).max(axis=0)

    def first(mask: np.ndarray) -> dict[str, float] | None:
        hits = np.flatnonzero(mask)
        return None if hits.size == 0 else {"steps": float(steps[hits[0]]),
                                            "cpu_seconds": float(cpu[hits[0]])}

    parity = first(np.median(costs, axis=0) <= level)
    better = first((costs < level).all(axis=0)) if len(curves) >= MIN_SEEDS_SIGNIFICANT \
        else None
    return {"level": float(level), "parity": parity, "better_all_seeds": better,
            "seeds": len(curves), "validations": int(n)}


def last_half_trend(curve: Mapping[str, np.ndarray]) -> dict[str, Any] | None:
    """Over the last half of one run's validations (by count): Kendall's tau of cost against
    steps, the one-sided p-value of a rising trend (scipy), and ``max_rise``, the largest cost
    in that half above the best validation so far (the first half included), as a ratio minus
    one (0 for a curve that never rises). ``None`` with fewer than :data:`MIN_TREND_POINTS`
    validations in the half.

    A curve that falls or settles has tau <= 0 and a small ``max_rise``; one that swings, as
    an unconverged two-agent pair does (62 to 6200), has a ``max_rise`` of orders of magnitude
    whatever its tau. A constant curve has no trend: tau 0, p 1."""
    from scipy.stats import kendalltau

    cost = np.asarray(curve["cost"], float)
    k = len(cost) // 2
    half, steps = cost[k:], np.asarray(curve["steps"], float)[k:]
    if half.size < MIN_TREND_POINTS:
        return None
    best = np.minimum.accumulate(cost)[k:]
    max_rise = float((half / best - 1.0).max())
    if np.ptp(half) == 0.0:
        return {"tau": 0.0, "p_rise": 1.0, "max_rise": max_rise, "points": int(half.size)}
    res = kendalltau(steps, half, alternative="greater")
    return {"tau": float(res.statistic), "p_rise": float(res.pvalue), "max_rise": max_rise,
            "points": int(half.size)}


def plot_learning_curves(label: str, curves: Sequence[Mapping[str, np.ndarray]],
                         lines: Mapping[str, float], path: Path) -> None:
    """Validation cost against env steps and CPU-seconds: median over seeds, range as a band,
    each baseline of ``lines`` as a horizontal line (log cost axis)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    for ax, x, xlabel in zip(axes, ("steps", "cpu_seconds"), ("env steps", "CPU-seconds"),
                             strict=True):
        grid, costs = on_grid(curves, x)
        ax.fill_between(grid, costs.min(axis=0), costs.max(axis=0), alpha=0.25,
                        color="tab:blue", label=f"range over {len(curves)} training seeds")
        ax.plot(grid, np.median(costs, axis=0), color="tab:blue", label=f"{label} (median)")
        for k, (name, level) in enumerate(lines.items()):
            # eight distinct styles before any repeats (colour and dash cycle together)
            ax.axhline(level, color=("k", "tab:red", "tab:green", "tab:purple", "tab:orange",
                                     "tab:brown", "tab:pink", "tab:olive")[k % 8],
                       ls=("--", ":", "-.", (0, (5, 1, 1, 1)))[k % 4], lw=1.2, label=name)
        ax.set_xlabel(xlabel)
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    lo, hi = axes[0].get_ylim()
    label_log_axis(axes[0].yaxis, lo, hi)
    axes[0].set_ylabel("validation cost (geometric mean)")
    axes[1].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{label}: validation cost while training (same validation seeds for every "
                 f"line)", fontsize=10)
    save_figure(fig, path)


def level_jobs(cfg: Mapping[str, Any],
               baselines: Sequence[str | tuple[str, str, Mapping[str, Any]]],
               cache_dir: Path | None) -> list[tuple[str, dict[str, Any]]]:
    """``(label, evaluate_reference keyword arguments)`` of each baseline level of a run
    config's curves: its validation seeds, scenario and env overrides (the benchmark computes
    them in its worker pool first; :func:`entry_curves` then reads them from ``cache_dir``)."""
    from smc_gym.agents.core.seeds import validation_seeds

    seeds = [int(s) for s in validation_seeds(cfg["eval"]["validation_episodes"])]
    out = []
    for b in baselines:
        label, name, over = (b, b, None) if isinstance(b, str) else b
        out.append((label, {"task": cfg["task"], "controller": name, "scenario": cfg["scenario"],
                            "seeds": seeds, "env_overrides": dict(cfg["env"]),
                            "cache_dir": None if cache_dir is None else str(cache_dir),
                            "controller_overrides": dict(over) if over else None}))
    return out


def entry_curves(entry: Mapping[str, Any], task: str,
                 baselines: Sequence[str | tuple[str, str, Mapping[str, Any]]],
                 cache_dir: Path | None) -> dict[str, Any] | None:
    """Curves, baseline levels and times of one learned entry of ``task`` (``None`` if its
    runs have no recorded validation). The levels are each baseline's geometric-mean cost on the
    runs' validation seeds, scenario and env overrides (all seeds of an entry share them)."""
    from smc_gym.agents.core.rollout import evaluate_reference
    from smc_gym.agents.learning.policy import read_run_config

    curves, cfg = [], None
    for s in entry["strata"]:
        c = read_curve(s["ref"])
        if c is not None:
            curves.append(c)
            cfg = cfg or read_run_config(s["ref"])
    if not curves or cfg is None or cfg["task"] != task:
        return None
    levels = {}
    for label, job in level_jobs(cfg, baselines, cache_dir):
        ms = evaluate_reference(**job)
        levels[label] = float(np.exp(mean_log_cost([m["cost"] for m in ms])))
    return {"label": entry["label"], "curves": curves, "levels": levels,
            "times": {b: time_to(curves, v) for b, v in levels.items()},
            "trend": [last_half_trend(c) for c in curves],
            "scenario": cfg["scenario"]}
