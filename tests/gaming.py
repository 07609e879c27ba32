"""Run a scripted policy that may read ``info`` and the true parameters (a red-team attack on
a task's scoring rule) through the native vector env, scored with the task's own metrics."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np

import smc_gym  # noqa: F401  (registers the envs)
from smc_gym.baselines import make_controller
from smc_gym.tasks import TASK_SPECS


def run_policy(task, scenario, policy, seeds):
    """Metrics of ``policy(obs, info, smc, rng, params) -> actions`` on one episode per seed.

    ``smc`` is the task's tuned SMC for the batch (the base of the privileged attacks),
    ``params`` the episodes' true parameters, which no benchmarked controller may read.
    """
    return run_policy_returns(task, scenario, policy, seeds)[0]


def run_policy_returns(task, scenario, policy, seeds):
    """(metrics, returns) of :func:`run_policy`: the returns are each episode's sum of the
    env's (single-agent) rewards."""
    spec = TASK_SPECS[task]
    n = len(seeds)
    venv = gym.make_vec(spec.env_id, num_envs=n, scenario=scenario)
    base = venv.unwrapped
    smc = make_controller(task, "smc", base.nominal, n)
    obs, info = venv.reset(seed=list(seeds))
    params = list(base.params)
    rng = np.random.default_rng(0)
    shape = venv.action_space.shape
    rows = {k: [] for k in spec.signals}
    ended = np.zeros(n, dtype=bool)
    length = np.zeros(n, dtype=int)
    failed = np.zeros(n, dtype=bool)
    returns = np.zeros(n)
    step = 0
    while not ended.all():
        action = policy(obs.copy(), info, smc, rng, params)
        obs, reward, term, trunc, info = venv.step(np.asarray(action, np.float32).reshape(shape))
        returns += np.where(ended, 0.0, reward)
        step += 1
        for k in spec.signals:
            rows[k].append(np.array(info[k], dtype=np.float64))
        new = (term | trunc) & ~ended
        length[new] = step
        failed |= new & term
        ended |= new
    venv.close()
    sig = {k: np.stack(v) for k, v in rows.items()}
    metrics = [spec.score({k: sig[k][:length[i], i] for k in spec.signals},
                          dataclasses.asdict(params[i]), bool(failed[i])) for i in range(n)]
    return metrics, returns


def costs(metrics):
    return np.array([m["cost"] for m in metrics])
