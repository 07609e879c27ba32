"""A learning rate that follows the whole run, though the runner calls ``learn`` per chunk.

stable-baselines3 hands a schedule ``progress_remaining = 1 - num_timesteps / T``, where ``T``
is the end of the current ``learn`` call. The runner (``smc_gym.agents.learning.train``) calls
``learn`` once per chunk (one PPO rollout, or ``OFF_POLICY_CHUNK`` steps per env), so to a plain
SB3 schedule every chunk is a whole run: PPO trains right after its rollout, at
``progress_remaining = 0``, and a linear schedule to zero would train at a learning rate of 0
from the first update on.

:class:`RunSchedule` is told where the current chunk ends (``chunk_end``, set before every
``learn`` call) and turns SB3's progress back into the run's step count, so the learning rate
each update sees is the one a single ``learn(total_timesteps)`` would give it
(``tests/test_lr_schedule.py`` checks that, update by update). Config keys (every algorithm):

- ``algo.lr_schedule``: ``constant`` (SB3's default, the key's absence), ``linear`` or
  ``cosine``: from ``algo.learning_rate`` at step 0 to ``lr_final_fraction`` of it at the end;
- ``algo.lr_final_fraction``: in [0, 1], default 0 (rl-zoo's ``lin_`` schedules end at 0);
  ignored by ``constant``.

A saved model holds the rate its schedule had reached as a constant (:func:`saved_plain`): the
final ``model.zip`` of a schedule to 0 holds a rate of 0, so training it further with plain
SB3 needs a rate of its own (``PPO.load(..., custom_objects={"learning_rate": 3e-4})``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from smc_gym.config import ConfigError

#: the shapes a run config may name (``algo.lr_schedule``)
LR_SCHEDULES = ("constant", "linear", "cosine")
#: the keys this module reads out of an algo block before it goes to the SB3 constructor
LR_KEYS = ("lr_schedule", "lr_final_fraction")


@dataclass
class RunSchedule:
    """The learning rate at each update, as a fraction of the run's ``total`` env steps.

    ``chunk_end``: ``num_timesteps`` at the end of the current ``learn`` call (SB3's ``T``);
    the runner sets it before each call. It starts at ``total``, so one ``learn(total)`` call
    (outside the runner) gets the same rates too. A saved model holds the rate it reached instead
    (:func:`saved_plain`)."""

    initial: float
    kind: str
    final_fraction: float
    total: int
    chunk_end: int = -1

    def __post_init__(self) -> None:
        if self.chunk_end < 0:
            self.chunk_end = self.total

    def run_progress(self, progress_remaining: float) -> float:
        """Fraction of the run done, in [0, 1], from SB3's progress within the chunk."""
        steps = (1.0 - progress_remaining) * self.chunk_end
        return min(max(steps / self.total, 0.0), 1.0)

    def __call__(self, progress_remaining: float) -> float:
        return lr_at(self.initial, self.kind, self.final_fraction,
                     self.run_progress(progress_remaining))


def lr_at(initial: float, kind: str, final_fraction: float, done: float) -> float:
    """The learning rate once ``done`` (in [0, 1]) of the run is done."""
    if kind == "linear":
        return initial * (1.0 - (1.0 - final_fraction) * done)
    if kind == "cosine":
        return initial * (final_fraction
                          + (1.0 - final_fraction) * 0.5 * (1.0 + math.cos(math.pi * done)))
    return initial


def check_lr_keys(algo: Mapping[str, Any]) -> None:
    """A one-line error for a schedule without the rate it starts from. (A final fraction
    with the constant schedule is ignored, so that a search may try both schedules.)"""
    kind = algo.get("lr_schedule", "constant")
    if kind != "constant" and "learning_rate" not in algo:
        raise ConfigError(f"algo.lr_schedule {kind!r} needs algo.learning_rate, the rate it "
                          f"starts from")


def learning_rate(algo: Mapping[str, Any], total: int) -> float | RunSchedule:
    """What the SB3 constructor gets as ``learning_rate`` for a resolved algo block that
    sets one."""
    kind = algo.get("lr_schedule", "constant")
    lr = float(algo["learning_rate"])
    if kind == "constant":
        return lr
    return RunSchedule(lr, kind, float(algo.get("lr_final_fraction", 0.0)), int(total))


def install(model: Any, algo: Mapping[str, Any], total: int) -> None:
    """Give a model (new or loaded from a checkpoint) the config's schedule."""
    if algo.get("lr_schedule", "constant") == "constant":
        return
    model.learning_rate = learning_rate(algo, total)
    model._setup_lr_schedule()


@contextmanager
def saved_plain(model: Any) -> Iterator[None]:
    """While a model is saved: its learning rate the constant it has reached, so the file
    holds no :class:`RunSchedule` and loads without smc_gym (SB3 pickles ``learning_rate`` and
    ``lr_schedule``). A resumed run gets the schedule back from its config (:func:`install`)."""
    if not isinstance(model.learning_rate, RunSchedule):
        yield
        return
    kept = model.learning_rate, model.lr_schedule
    model.learning_rate = float(model.lr_schedule(model._current_progress_remaining))
    model._setup_lr_schedule()
    try:
        yield
    finally:
        model.learning_rate, model.lr_schedule = kept


def set_chunk_end(model: Any, end: int) -> None:
    """Tell the model's schedule (if any) where the next ``learn`` call ends."""
    if isinstance(model.learning_rate, RunSchedule):
        model.learning_rate.chunk_end = int(end)
