"""Soak test: many ``heldout`` episodes through the native vector envs, counting non-finite values.

    python -m scripts.soak [--episodes 100000] [--num-envs 2048] [--task contact|bilateral]
                           [--policy random|smc-perturbed] [--metric-episodes 2000]
                           [--seed 0] [--json runs/soak/soak.json]

For each task and policy, ``gym.make_vec(env_id, num_envs=N, scenario="heldout",
autoreset_mode="SameStep")`` runs until ``--episodes`` episodes have ended (the episodes still
running then are not counted). Policies:

* ``random``: actions uniform in [-1, 1];
* ``smc-perturbed``: the task's tuned SMC (``smc_gym.baselines.make_controller(task, "smc", nominal,
  N)``, reset for each sub-env whose episode ended) plus N(0, 0.3) noise on every action, and
  with probability 0.05 per step a uniform random action instead. Noisy actions leave
  [-1, 1], so the env's clipping is exercised too.

Counted on every step: non-finite entries of the observations (and of ``final_obs``), of the
rewards, and of every numeric array of ``info`` (the task's signals, the agent rewards,
``final_info``, ...; the ``_name`` masks are skipped). ``f_ref`` = +inf
where no force limit is active is the one documented exception: only NaN and -inf count there.
Per-episode metrics (``smc_gym.tasks.TASK_SPECS[task].score`` on the recorded signals) are
computed on the first ``--metric-episodes`` episodes that end in the first ``--record-envs``
sub-envs (scoring all 1e5 would cost more than the soak), and every non-finite float among
them is counted (``None``, "nothing to score", is not). ``failures`` counts terminated
episodes (``info["failure"]``, a code, whose names ``venv.failures`` lists, are in the JSON).

Prints one row per (task, policy) and writes them, with a per-key breakdown, to ``--json``.
Exit status 1 if any non-finite value or any error was seen.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import platform
import sys
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import smc_gym
from smc_gym.baselines import make_controller
from smc_gym.tasks import TASK_SPECS

_ = smc_gym  # registers the envs

POLICIES = ("random", "smc-perturbed")
NOISE_STD = 0.3
P_RANDOM = 0.05
#: the one documented non-finite value: +inf in ``f_ref`` where no force limit is active
INF_OK = ("f_ref",)


class NonFinite:
    """Counts of non-finite entries, per key path (``info/x``, ``obs``, ``metrics/cost``)."""

    def __init__(self) -> None:
        self.by_key: Counter[str] = Counter()

    def add(self, key: str, values: Any) -> None:
        a = np.asarray(values)
        if a.dtype.kind not in "fc" or a.size == 0:
            return
        bad = ~np.isfinite(a)
        if key.rsplit("/", 1)[-1] in INF_OK:
            bad &= ~np.isposinf(a)
        n = int(bad.sum())
        if n:
            self.by_key[key] += n

    def add_tree(self, prefix: str, tree: dict[str, Any]) -> None:
        """Every numeric array or scalar of a (nested) info dict; masks ``_name`` skipped."""
        for k, v in tree.items():
            if k.startswith("_"):
                continue
            key = f"{prefix}/{k}"
            if isinstance(v, dict):
                self.add_tree(key, v)
            elif isinstance(v, np.ndarray) and v.dtype == object:
                for item in v:
                    if item is not None and not isinstance(item, str):
                        self.add(key, np.asarray(item, dtype=np.float64)
                                 if not isinstance(item, np.ndarray) else item)
            else:
                self.add(key, v)

    def total(self, prefix: str) -> int:
        return sum(n for k, n in self.by_key.items() if k == prefix or k.startswith(prefix + "/"))


def make_policy(name: str, task: str, venv: gym.vector.VectorEnv,
                rng: np.random.Generator) -> tuple[Callable[[np.ndarray], np.ndarray],
                                                   Callable[[np.ndarray], None]]:
    """``(act(obs) -> actions, reset(ended_mask))`` for the vector env's batch."""
    n = venv.num_envs
    shape = venv.action_space.shape

    def uniform() -> np.ndarray:
        return rng.uniform(-1.0, 1.0, size=shape).astype(np.float32)

    if name == "random":
        return (lambda obs: uniform()), (lambda mask: None)
    if name == "smc-perturbed":
        ctrl = make_controller(task, "smc", venv.unwrapped.nominal, n)
        ctrl.reset()

        def act(obs: np.ndarray) -> np.ndarray:
            a = np.asarray(ctrl.act(obs), dtype=np.float64).reshape(shape)
            a = a + rng.normal(0.0, NOISE_STD, size=shape)
            swap = rng.random(n) < P_RANDOM
            if swap.any():
                a[swap] = uniform()[swap]
            return a.astype(np.float32)

        def reset(mask: np.ndarray) -> None:
            if mask.any():
                ctrl.reset(mask)

        return act, reset
    raise ValueError(f"unknown policy {name!r}; accepted: {', '.join(POLICIES)}")


def soak(task: str, policy: str, episodes: int, num_envs: int, metric_episodes: int,
         record_envs: int, seed: int, progress: bool = True) -> dict[str, Any]:
    """One (task, policy) soak; returns its row (counts, breakdown, timing)."""
    spec = TASK_SPECS[task]
    rng = np.random.default_rng(seed)
    counts = NonFinite()
    failures: Counter[str] = Counter()
    row: dict[str, Any] = {"task": task, "policy": policy, "scenario": "heldout",
                           "num_envs": num_envs, "episodes": 0, "env_steps": 0,
                           "scored_episodes": 0, "clipped_actions": 0, "error": ""}
    start = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=episodes, desc=f"{task} {policy}", unit="ep", leave=False,
                   dynamic_ncols=True)
    try:
        venv = gym.make_vec(spec.env_id, num_envs=num_envs, scenario="heldout",
                            autoreset_mode="SameStep")
        act, reset_policy = make_policy(policy, task, venv, rng)
        obs, info = venv.reset(seed=seed)
        counts.add("obs", obs)
        counts.add_tree("info", info)
        signals = spec.signals
        rec = np.arange(min(record_envs, num_envs))  # sub-envs whose episodes are recorded
        rec_params = [_params_of(venv, int(i)) for i in rec]
        rec_rows: list[np.ndarray] = []  # (len(rec), n_signals) per step
        rec_start = np.zeros(len(rec), dtype=np.int64)  # index into rec_rows of each episode
        rec_base = 0  # rec_rows[0] is step rec_base
        step = 0
        while row["episodes"] < episodes:
            a = act(obs)
            row["clipped_actions"] += int((np.abs(a) > 1.0).any(axis=-1).sum()
                                          if a.ndim > 1 else (np.abs(a) > 1.0).sum())
            obs, reward, terminated, truncated, info = venv.step(a)
            step += 1
            row["env_steps"] += num_envs
            counts.add("obs", obs)
            counts.add("reward", reward)
            counts.add_tree("info", info)
            ended = terminated | truncated
            final = info.get("final_info", {})
            if ended.any():
                for i in np.flatnonzero(terminated):
                    failures[venv.failures[int(final["failure"][i])]] += 1
                row["episodes"] += int(ended.sum())
                reset_policy(ended)
                if bar is not None:
                    bar.update(int(ended.sum()))
            if row["scored_episodes"] < metric_episodes and len(rec):
                sig = np.stack([np.asarray(info[k], dtype=np.float64)[rec] for k in signals],
                               axis=1)
                done_rec = ended[rec]
                for j in np.flatnonzero(done_rec):  # the last row of an ended episode
                    sig[j] = [final[k][rec[j]] for k in signals]
                rec_rows.append(sig)
                for j in np.flatnonzero(done_rec):
                    if row["scored_episodes"] >= metric_episodes:
                        break
                    rows = np.stack([r[j] for r in
                                     rec_rows[rec_start[j] - rec_base:]])
                    failed = bool(terminated[rec[j]])
                    m = spec.score({k: rows[:, c] for c, k in enumerate(signals)},
                                   rec_params[j], failed)
                    for k, v in m.items():
                        if isinstance(v, float | np.floating):
                            counts.add(f"metrics/{k}", v)
                    row["scored_episodes"] += 1
                    rec_start[j] = rec_base + len(rec_rows)
                    rec_params[j] = _params_of(venv, int(rec[j]))
                drop = int(rec_start.min()) - rec_base  # rows no open episode needs
                if drop > 0:
                    del rec_rows[:drop]
                    rec_base += drop
            elif rec_rows:
                rec_rows.clear()
        venv.close()
        row["vector_steps"] = step
    except Exception as exc:  # reported in the table, then the next (task, policy) runs
        row["error"] = f"{type(exc).__name__}: {exc}"
    finally:
        if bar is not None:
            bar.close()
    row["seconds"] = round(time.perf_counter() - start, 2)
    row["nonfinite_obs"] = counts.total("obs")
    row["nonfinite_reward"] = counts.total("reward")
    row["nonfinite_info"] = counts.total("info")
    row["nonfinite_metrics"] = counts.total("metrics")
    row["failures"] = sum(failures.values())
    row["failure_reasons"] = dict(failures)
    row["nonfinite_by_key"] = dict(counts.by_key)
    return row


def _params_of(venv: Any, i: int) -> dict[str, Any]:
    """Sub-env ``i``'s current episode parameters (Python values)."""
    return dataclasses.asdict(venv.get_attr("params")[i])


COLUMNS = ("task", "policy", "episodes", "env_steps", "nonfinite_obs", "nonfinite_reward",
           "nonfinite_info", "nonfinite_metrics", "scored_episodes", "failures", "seconds")


def format_table(rows: list[dict[str, Any]]) -> str:
    cols = list(COLUMNS) + (["error"] if any(r["error"] for r in rows) else [])
    cells = [[_fmt(r.get(c, "")) for c in cols] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(cols)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths)),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join(lines)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.1f}"
    if isinstance(v, int) and abs(v) >= 10**6:
        return f"{v:.3g}"
    return str(v)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m scripts.soak",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=int, default=100_000,
                   help="episodes per (task, policy) (default 100000)")
    p.add_argument("--num-envs", type=int, default=2048, help="sub-envs (default 2048)")
    p.add_argument("--task", choices=sorted(TASK_SPECS), action="append",
                   help="only this task (repeatable); default: every task")
    p.add_argument("--policy", choices=POLICIES, action="append",
                   help="only this policy (repeatable); default: both")
    p.add_argument("--metric-episodes", type=int, default=2000,
                   help="episodes scored with the task's metrics (default 2000)")
    p.add_argument("--record-envs", type=int, default=256,
                   help="sub-envs whose episodes are recorded for the metrics (default 256)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", type=Path, help="write the rows (and per-key counts) here")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    for name in ("episodes", "num_envs", "record_envs"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    if args.metric_episodes < 0 or args.seed < 0:
        p.error("--metric-episodes and --seed must be >= 0")

    rows = []
    for task in args.task or list(TASK_SPECS):
        for policy in args.policy or POLICIES:
            rows.append(soak(task, policy, args.episodes, args.num_envs, args.metric_episodes,
                             args.record_envs, args.seed, progress=not args.no_progress))
            r = rows[-1]
            nonfinite = sum(r[c] for c in COLUMNS if c.startswith("nonfinite"))
            print(f"{task} {policy}: {r['episodes']} episodes, {r['env_steps']} env steps, "
                  f"{nonfinite} non-finite, {r['failures']} failures, {r['seconds']:.1f} s"
                  + (f", ERROR {r['error']}" if r["error"] else ""), flush=True)
    print()
    print(format_table(rows))
    bad = [r for r in rows if r["error"] or any(r[c] for c in COLUMNS if c.startswith("nonf"))]
    for r in bad:
        print(f"{r['task']} {r['policy']}: {r['error'] or r['nonfinite_by_key']}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        out = {"command": " ".join(["python -m scripts.soak", *(argv or sys.argv[1:])]),
               "machine": {"python": platform.python_version(), "cpu": platform.processor(),
                           "numpy": np.__version__},
               "rows": rows}
        args.json.write_text(json.dumps(out, indent=2, default=_json_default) + "\n")
        print(f"wrote {args.json}")
    return 1 if bad else 0


def _json_default(o: Any) -> Any:
    if hasattr(o, "item"):
        return o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return str(o)
    return str(o)


if __name__ == "__main__":
    sys.exit(main())
