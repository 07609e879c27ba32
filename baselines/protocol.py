"""The one interface every analytic controller implements.

A controller sees exactly what a learned policy sees (the observation) plus the *nominal* model
of the task (``env.unwrapped.nominal``). It never reads the sampled true parameters or the
simulator state. It is batched: ``act`` takes observations of shape ``(num_envs, obs_dim)`` and
returns actions ``(num_envs, act_dim)`` in [-1, 1], so one controller object serves a single env
(``num_envs == 1``) and a vector env alike.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Controller(Protocol):
    #: ``"contact"`` or ``"bilateral"``.
    task: str
    num_envs: int

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget the internal state of the envs in ``mask`` (all envs when ``None``)."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions in [-1, 1] for a batch of observations."""

    def diagnostics(self) -> dict[str, np.ndarray]:
        """Internal signals of the last ``act`` call (e.g. ``sigma``), each of shape (num_envs,)."""


@runtime_checkable
class Schedulable(Protocol):
    """A controller whose gains a gain-scheduling hybrid may set per env and per step.

    ``SCHEDULED`` names the parameter fields, in column order; ``schedule(scales)`` multiplies
    each by ``scales[:, j]`` (shape ``(num_envs, len(SCHEDULED))``, > 0) from the next ``act``
    on. Scales of 1 give the controller's own gains bit for bit; ``reset`` restores them.
    """

    SCHEDULED: tuple[str, ...]

    def schedule(self, scales: np.ndarray) -> None:
        """Gain multipliers for the next ``act`` calls."""


def check_scales(scales: np.ndarray, num_envs: int, fields: tuple[str, ...]) -> np.ndarray:
    """``scales`` as float64 ``(num_envs, len(fields))``, every entry finite and > 0."""
    s = np.asarray(scales, dtype=np.float64)
    if s.shape != (num_envs, len(fields)):
        raise ValueError(f"scales must have shape ({num_envs}, {len(fields)}) for "
                         f"{', '.join(fields)}; got {s.shape}")
    if not (np.isfinite(s).all() and (s > 0).all()):
        raise ValueError(f"scales must be finite and > 0, got {s[~(np.isfinite(s) & (s > 0))]}")
    return s


def as_mask(mask: np.ndarray | None, num_envs: int) -> np.ndarray:
    if mask is None:
        return np.ones(num_envs, dtype=bool)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != (num_envs,):
        raise ValueError(f"mask must have shape ({num_envs},), got {mask.shape}")
    return mask
