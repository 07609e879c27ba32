"""How episode costs are ranked: the statistic model selection, tuning, learning curves and
the benchmark's score share (:func:`mean_log_cost`), and the floor under a cost of 0.

It lives apart from the verdict statistics (:mod:`smc_gym.agents.core.stats`) because a
trained model depends on it (its checkpoint is chosen by it) and on nothing in those."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

#: Costs below this floor are raised to it (ties at the floor are ties): a millionth of the
#: unit of every task's cost, below what any of their sensors resolves.
COST_FLOOR = 1e-6


def mean_log_cost(costs: Iterable[float]) -> float:
    """``mean(log cost)`` of episodes: the log of their geometric mean. Against any fixed
    reference on the same seeds, lowering it raises the benchmark's score by exactly as much,
    so model selection, tuning and learning curves rank by it."""
    c = np.asarray(list(costs), dtype=np.float64)
    if c.size == 0 or not np.isfinite(c).all() or (c < 0).any():
        raise ValueError(f"episode costs must be finite and >= 0, got {c.tolist()}")
    return float(np.mean(np.log(np.maximum(c, COST_FLOOR))))
