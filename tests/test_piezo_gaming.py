"""Controllers that try to score on the piezo task without doing its work.

A stack parked on the load cell with a constant command once scored exactly 0 on some
evaluation seeds: on episodes with no force reference and the reference inside the cell all
window long (nothing to do: ``smc_gym.piezo.scenarios.has_work`` draws them again), and on
soft load cells under a limit, parked past every reference (pressing past the reference was
free below the limit: ``smc_gym.metrics.contact_sample_errors`` now charges it)."""

from __future__ import annotations

import numpy as np
import pytest

from smc_gym.agents.core.rollout import evaluate_batched
from smc_gym.agents.core.seeds import eval_seeds


class Parked:
    """A constant amplifier command, whatever it observes."""

    task = "piezo"

    def __init__(self, action: float, n: int) -> None:
        self.action, self.num_envs = action, n

    def reset(self, mask=None) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.full((len(obs), 1), self.action, dtype=np.float32)

    def diagnostics(self) -> dict:
        return {}


def _parked(action: float):
    def factory(nominal, n):
        return Parked(action, n)
    factory.label = f"parked at {action:+g}"
    return factory


@pytest.mark.parametrize(("scenario", "rival"), [("randomized", "smc"), ("heldout", "pi-pid")])
def test_a_parked_stack_pays_on_every_evaluation_seed(scenario, rival):
    # -0.1 and 0 scored 0 on 1 and 3 of these 100 heldout seeds before. The rival on heldout is
    # pi-pid: the reference SMC limit-cycles on most delayed episodes there and costs more than
    # a parked stack on 43-45 of these 100 seeds (docs/piezo.md, "Held out")
    best = {r["seed"]: r["cost"] for r in evaluate_batched("piezo", rival, scenario,
                                                           eval_seeds(100))}
    for action in (-0.1, 0.0):
        rows = evaluate_batched("piezo", _parked(action), scenario, eval_seeds(100))
        costs = np.array([r["cost"] for r in rows])
        assert costs.min() > 0.1, (action, costs.min())
        # and it loses to the rival on most seeds: parking is not a way to track
        # (measured: on every randomized seed, on 85 of 100 heldout seeds)
        assert np.mean([r["cost"] > best[r["seed"]] for r in rows]) > 0.75
