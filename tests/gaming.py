"""Run a scripted policy that may read ``info`` and the true parameters (a red-team attack on
a task's scoring rule) through the project's one rollout loop
(``smc_gym.agents.core.rollout.rollout_batched``, whose ``observer`` hands it what the env
reports), scored with the task's own metrics."""

from __future__ import annotations

from typing import Any

import numpy as np

import smc_gym  # noqa: F401  (registers the envs)
from smc_gym.agents.core.rollout import rollout_batched
from smc_gym.baselines import make_controller


class _Attack:
    """A controller and observer at once: ``policy(obs, info, smc, rng, params)`` acts on the
    last ``info`` and the episodes' true parameters, which no benchmarked controller may read."""

    def __init__(self, task: str, policy: Any) -> None:
        self.task, self.policy = task, policy
        self.rng = np.random.default_rng(0)
        self.info: dict[str, Any] = {}
        self.params: list[Any] = []

    # the controller factory and protocol
    def __call__(self, nominal: Any, num_envs: int) -> _Attack:
        self.smc = make_controller(self.task, "smc", nominal, num_envs)
        return self

    def reset(self, mask: Any = None) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.policy(obs.copy(), self.info, self.smc, self.rng, self.params)

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {}



def _observer(attack: _Attack) -> Any:
    class Observer:
        @staticmethod
        def reset(venv: Any, info: dict[str, Any]) -> None:
            attack.info, attack.params = info, list(venv.unwrapped.params)

        @staticmethod
        def step(info: dict[str, Any]) -> None:
            attack.info = info

    return Observer()


def run_policy(task, scenario, policy, seeds):
    """Metrics of ``policy(obs, info, smc, rng, params) -> actions`` on one episode per seed.

    ``smc`` is the task's tuned SMC for the batch (the base of the privileged attacks),
    ``params`` the episodes' true parameters, which no benchmarked controller may read.
    """
    return run_policy_returns(task, scenario, policy, seeds)[0]


def run_policy_returns(task, scenario, policy, seeds):
    """(metrics, returns) of :func:`run_policy`: the returns are each episode's sum of the
    env's (single-agent) rewards."""
    attack = _Attack(task, policy)
    trajs = rollout_batched(task, attack, scenario, list(seeds), batch_size=len(seeds),
                            observer=_observer(attack))
    return [t.metrics() for t in trajs], np.array([t.meta["return"] for t in trajs])


def costs(metrics):
    return np.array([m["cost"] for m in metrics])
