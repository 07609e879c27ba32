"""The tasks of smc-gym and what tools need to know about each: env id, signals, scenarios and
the metrics function (so the CLI, the benchmark and plots are written once for all tasks)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from smc_gym import metrics
from smc_gym.bilateral import physics as bilateral_physics
from smc_gym.bilateral.scenarios import SCENARIOS as BILATERAL_SCENARIOS
from smc_gym.contact import physics as contact_physics
from smc_gym.contact.scenarios import SCENARIOS as CONTACT_SCENARIOS
from smc_gym.scenarios import ScenarioRegistry


@dataclass(frozen=True)
class TaskSpec:
    name: str
    env_id: str
    #: names of the true signals in ``info`` of every step
    signals: tuple[str, ...]
    scenarios: ScenarioRegistry
    #: (signals, params as dict, failed) -> metrics dict
    score: Callable[[Mapping[str, np.ndarray], Mapping[str, Any], bool], dict]
    #: the env's default scenario
    default_scenario: str

    def metrics(self, traj: Any) -> dict[str, float | None]:
        return self.score(traj.signals, traj.meta["params"], bool(traj.meta.get("failure")))


def _contact_score(signals, params, failed):
    return metrics.contact_metrics(signals, dt=params["control_dt"], u_max=params["u_max"],
                                   failed=failed, obstacle=params["obstacle"])


def _bilateral_score(signals, params, failed):
    return metrics.bilateral_metrics(signals, dt=params["control_dt"], alpha=params["alpha"],
                                     beta=params["beta"], f_max_m=params["f_max_m"],
                                     f_max_s=params["f_max_s"], failed=failed)


TASK_SPECS: dict[str, TaskSpec] = {
    "contact": TaskSpec("contact", "smc_gym/Contact1D-v0", contact_physics.SIGNALS,
                        CONTACT_SCENARIOS, _contact_score, "nominal"),
    "bilateral": TaskSpec("bilateral", "smc_gym/Bilateral1D-v0", bilateral_physics.SIGNALS,
                          BILATERAL_SCENARIOS, _bilateral_score, "sponge"),
}
