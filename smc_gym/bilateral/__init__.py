"""The bilateral task of paper Sec. 3.4: params, scenarios, physics and the Gymnasium env."""

from __future__ import annotations

import numpy as np

from smc_gym.bilateral.params import BilateralNominal, BilateralParams
from smc_gym.bilateral.physics import (
    OBS_DIM,
    SIDE_OBS_DIM,
    SIDE_OBS_FIELDS,
    SIDE_OBS_SCALE,
    SIGNALS,
)
from smc_gym.bilateral.scenarios import SCENARIOS


def decode_side(obs: np.ndarray) -> dict[str, np.ndarray]:
    """One side's observation(s) ``(..., SIDE_OBS_DIM)`` -> dict of SI signals keyed by the
    names of ``SIDE_OBS_FIELDS``."""
    obs = np.asarray(obs, dtype=np.float64)
    return {name: obs[..., i] * scale for i, (name, scale) in enumerate(SIDE_OBS_FIELDS)}


def decode_observation(obs: np.ndarray) -> dict[str, dict[str, np.ndarray]]:
    """Single-agent observation(s) ``(..., OBS_DIM)`` (the master's side, then the slave's) ->
    ``{"master": {...}, "slave": {...}}``."""
    obs = np.asarray(obs, dtype=np.float64)
    return {"master": decode_side(obs[..., :SIDE_OBS_DIM]),
            "slave": decode_side(obs[..., SIDE_OBS_DIM:])}


__all__ = ["BilateralNominal", "BilateralParams", "OBS_DIM", "SCENARIOS", "SIDE_OBS_DIM",
           "SIDE_OBS_FIELDS", "SIDE_OBS_SCALE", "SIGNALS", "decode_observation", "decode_side"]
