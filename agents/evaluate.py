"""Batched evaluation: one vectorised rollout of a controller over many seeds.

A controller is given by name (a baseline of ``baselines.CONTROLLERS``) or by a factory
``factory(nominal, num_envs) -> Controller``: a learned policy, a hybrid and a baseline go
through the same path. :func:`rollout_batched` runs ``len(seeds)`` episodes at once in the
task's native vector env (``gym.make_vec``), with one batched controller acting on all of them,
and returns one
:class:`~agents.rollout.Trajectory` per seed, equal bit for bit to what
:func:`agents.rollout.run_episode` records for that seed (``tests/test_evaluate.py``).
:func:`evaluate_batched` scores them with the task's metrics function (``smc_gym.metrics``
through ``smc_gym.tasks.TASK_SPECS``); nothing here computes a metric itself.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import smc_gym
from agents.rollout import Trajectory, jsonable, versions
from baselines import Controller, make_controller
from smc_gym.tasks import TASK_SPECS

_ = smc_gym  # registers the envs

#: ``factory(nominal, num_envs)`` -> a batched controller (``baselines.Controller``).
ControllerFactory = Callable[[Any, int], Controller]
ControllerRef = str | ControllerFactory


def controller_label(controller: ControllerRef) -> str:
    """The name recorded in a trajectory's metadata: the baseline name or the factory's
    ``label`` attribute (its ``repr`` without one)."""
    if isinstance(controller, str):
        return controller
    return str(getattr(controller, "label", repr(controller)))


def build_controller(task: str, controller: ControllerRef, nominal: Any, num_envs: int,
                     overrides: dict[str, Any] | None = None) -> Controller:
    """A controller for ``num_envs`` envs from a baseline name or a factory."""
    if isinstance(controller, str):
        return make_controller(task, controller, nominal, num_envs, **(overrides or {}))
    if overrides:
        raise ValueError("controller overrides apply to baselines given by name only")
    if not callable(controller):
        raise TypeError(f"controller must be a baseline name or a factory "
                        f"(nominal, num_envs) -> Controller, got {type(controller).__name__}")
    return controller(nominal, num_envs)


def _check_seeds(seeds: Sequence[int]) -> list[int]:
    out = list(seeds)
    if not out:
        raise ValueError("seeds must be a non-empty list of non-negative ints, got []")
    for s in out:
        if isinstance(s, bool) or not isinstance(s, int | np.integer) or s < 0:
            raise ValueError(f"seeds must be non-negative ints, got {s!r}")
    return [int(s) for s in out]


def _per_env(venv: gym.vector.VectorEnv, name: str) -> list[Any]:
    """Attribute ``name`` of every sub-env (native vector env or SyncVectorEnv)."""
    base = venv.unwrapped
    if hasattr(base, "get_attr"):
        return list(base.get_attr(name))
    return list(getattr(base, name))


def _nominal(venv: gym.vector.VectorEnv) -> Any:
    base = venv.unwrapped
    return base.nominal if hasattr(base, "nominal") else base.get_attr("nominal")[0]


def rollout_batched(task: str, controller: ControllerRef, scenario: str, seeds: Sequence[int],
                    env_overrides: dict[str, Any] | None = None,
                    controller_overrides: dict[str, Any] | None = None,
                    batch_size: int = 512, progress: bool = False) -> list[Trajectory]:
    """One episode per seed, ``batch_size`` episodes per vectorised rollout.

    Sub-env ``i`` of a batch is reset with ``seeds[i]``; an episode's record stops at its own
    end (``terminated`` or ``truncated``), while the batch runs until every episode has ended.
    """
    if task not in TASK_SPECS:
        raise ValueError(f"unknown task {task!r}; accepted: {', '.join(TASK_SPECS)}")
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise ValueError(f"batch_size must be an int >= 1, got {batch_size!r}")
    seeds = _check_seeds(seeds)
    chunks = [seeds[i:i + batch_size] for i in range(0, len(seeds), batch_size)]
    if progress:
        from tqdm import tqdm

        chunks = tqdm(chunks, desc=f"evaluate {controller_label(controller)} on {scenario}",
                      unit="batch",
                      leave=False)
    out: list[Trajectory] = []
    for chunk in chunks:
        out.extend(_rollout_chunk(task, controller, scenario, chunk, dict(env_overrides or {}),
                                  dict(controller_overrides or {})))
    return out


def _rollout_chunk(task: str, controller: ControllerRef, scenario: str, seeds: list[int],
                   env_overrides: dict[str, Any],
                   controller_overrides: dict[str, Any]) -> list[Trajectory]:
    spec = TASK_SPECS[task]
    n = len(seeds)
    venv = gym.make_vec(spec.env_id, num_envs=n, scenario=scenario, **env_overrides)
    nominal = _nominal(venv)
    ctrl = build_controller(task, controller, nominal, n, controller_overrides)
    obs, _ = venv.reset(seed=seeds)
    params = _per_env(venv, "params")  # frozen dataclasses: safe to keep across autoresets
    ctrl.reset()
    act_shape = venv.action_space.shape
    ended = np.zeros(n, dtype=bool)
    length = np.zeros(n, dtype=np.int64)
    failure = [""] * n
    rows: dict[str, list[np.ndarray]] = {k: [] for k in spec.signals}
    diag_rows: dict[str, list[np.ndarray]] = {}
    step = 0
    while not ended.all():
        action = ctrl.act(obs)
        for k, v in ctrl.diagnostics().items():
            diag_rows.setdefault(k, []).append(np.array(v, copy=True))
        obs, _, terminated, truncated, info = venv.step(
            np.asarray(action, dtype=np.float32).reshape(act_shape))
        step += 1
        for k in spec.signals:
            rows[k].append(np.array(info[k], dtype=np.float64))
        new = (terminated | truncated) & ~ended
        if new.any():
            length[new] = step
            for i in np.flatnonzero(new & terminated):
                failure[i] = str(info["failure"][i])
            ended |= new
    venv.close()
    signals = {k: np.stack(v) for k, v in rows.items()}
    diag = {k: np.stack(v) for k, v in diag_rows.items()}
    meta_common = {"task": task, "controller": controller_label(controller),
                   "scenario": scenario,
                   "env_overrides": env_overrides, "controller_overrides": controller_overrides,
                   "nominal": dataclasses.asdict(nominal), "versions": versions()}
    trajs = []
    for i, seed in enumerate(seeds):
        L = int(length[i])
        sig = {k: signals[k][:L, i].copy() for k in spec.signals}
        sig.update({k: diag[k][:L, i].copy() for k in diag})
        meta = {**meta_common, "seed": seed, "failure": failure[i],
                "params": jsonable(dataclasses.asdict(params[i]))}
        trajs.append(Trajectory(sig, meta))
    return trajs


def evaluate_batched(task: str, controller: ControllerRef, scenario: str, seeds: Sequence[int],
                     env_overrides: dict[str, Any] | None = None,
                     controller_overrides: dict[str, Any] | None = None,
                     batch_size: int = 512, progress: bool = False) -> list[dict[str, Any]]:
    """Metrics of one episode per seed (in the order of ``seeds``), from one batched rollout.

    Each dict is the task's metrics (``Trajectory.metrics``) plus ``"seed"``.
    """
    trajs = rollout_batched(task, controller, scenario, seeds, env_overrides,
                            controller_overrides, batch_size, progress)
    return [{"seed": t.meta["seed"], **t.metrics()} for t in trajs]


def describe(values: Sequence[float | None]) -> dict[str, float | int | None]:
    """mean, IQM (scipy's 25 % trimmed mean), min, max and count of the non-``None`` values."""
    from scipy.stats import trim_mean

    v = np.array([x for x in values if x is not None], dtype=np.float64)
    if v.size == 0:
        return {"n": 0, "mean": None, "iqm": None, "min": None, "max": None}
    return {"n": int(v.size), "mean": float(v.mean()), "iqm": float(trim_mean(v, 0.25)),
            "min": float(v.min()), "max": float(v.max())}


def summarize(metrics: Sequence[dict[str, Any]],
              reference: Sequence[dict[str, Any]] | None = None) -> dict[str, Any]:
    """Per-metric :func:`describe` of per-episode metrics, the failure count and, against a
    ``reference`` on the same seeds (the SMC), the number of episodes with a lower cost and
    ``score``: the benchmark's paired comparison (:func:`agents.stats.compare`: geometric mean
    of cost_SMC / cost with its interval, share of seeds won, failures, tail, verdict as one
    test), with at least ``agents.stats.MIN_EPISODES`` episodes."""
    keys = [k for k in metrics[0] if k not in ("seed", "failed")]
    out: dict[str, Any] = {"episodes": len(metrics),
                           "failures": int(sum(m["failed"] for m in metrics)),
                           "metrics": {k: describe([m[k] for m in metrics]) for k in keys}}
    if reference is not None:
        if [m["seed"] for m in reference] != [m["seed"] for m in metrics]:
            raise ValueError("reference metrics must be on the same seeds, in the same order")
        cost = np.array([m["cost"] for m in metrics])
        ref = np.array([m["cost"] for m in reference])
        out["reference_cost"] = describe(list(ref))
        out["better_than_reference"] = int(np.sum(cost < ref))
        from agents.stats import MIN_EPISODES, compare

        if len(metrics) >= MIN_EPISODES:
            out["score"] = compare(cost, ref,
                                   entry_failed=[bool(m["failed"]) for m in metrics],
                                   smc_failed=[bool(m["failed"]) for m in reference])
    return out
