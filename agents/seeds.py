"""The seed policy of every benchmark: evaluation seeds are fixed and never used for training.

Training, tuning and tests use seeds below ``EVAL_SEED_BASE``; evaluation of every method uses
``EVAL_SEEDS`` (the same seeds for every controller). :func:`check_training_seed` is called by
anything that trains or tunes, so an evaluation seed cannot leak into training.
"""

from __future__ import annotations

from smc_gym.config import ConfigError

EVAL_SEED_BASE = 1_000_000
#: Evaluation seeds shared by every method and scenario (take the first n).
EVAL_SEEDS: tuple[int, ...] = tuple(range(EVAL_SEED_BASE, EVAL_SEED_BASE + 1000))


def eval_seeds(n: int) -> tuple[int, ...]:
    if not 1 <= n <= len(EVAL_SEEDS):
        raise ConfigError(f"number of evaluation episodes must be in 1..{len(EVAL_SEEDS)}, "
                          f"got {n}")
    return EVAL_SEEDS[:n]


def check_training_seed(seed: int) -> int:
    if not 0 <= seed < EVAL_SEED_BASE:
        raise ConfigError(f"training seed must be in 0..{EVAL_SEED_BASE - 1} (seeds from "
                          f"{EVAL_SEED_BASE} on are reserved for evaluation), got {seed}")
    return seed
