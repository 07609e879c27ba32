"""The piezo task of paper Sec. 3.2 (Figs. 4-5): params, scenarios, physics and the env.

The interface the baselines and the next phases build on:

* :class:`PiezoParams` (every field with unit, source and range) and :class:`PiezoNominal`
  (what a controller may know: the data-sheet gain, stiffness, mass, amplifier range, load-cell
  stiffness, sample time and the nominal Prandtl-Ishlinskii operator);
* the observation layout :data:`OBS_FIELDS` (the contact task's names at the piezo's scales)
  and :func:`decode_observation`;
* the PI operator: :func:`pi_operator` (thresholds and weights from the major-loop and
  small-signal widths), :func:`loop_width` (the relative width of a loop of any amplitude),
  :func:`pi_inverse` (its inverse, a PI operator) and :func:`pi_apply`;
* :data:`SCENARIOS` and the metrics :func:`smc_gym.piezo.metrics.piezo_metrics`.
"""

from __future__ import annotations

import numpy as np

from smc_gym.piezo.params import PiezoNominal, PiezoParams, loop_width
from smc_gym.piezo.physics import (
    OBS_DIM,
    OBS_FIELDS,
    OBS_SCALE,
    SIGNALS,
    pi_apply,
    pi_inverse,
    pi_operator,
)
from smc_gym.piezo.scenarios import SCENARIOS


def decode_observation(obs: np.ndarray) -> dict[str, np.ndarray]:
    """Observation(s) ``(..., OBS_DIM)`` -> dict of SI signals (float64), keyed by the names of
    ``OBS_FIELDS``."""
    obs = np.asarray(obs, dtype=np.float64)
    return {name: obs[..., i] * scale for i, (name, scale) in enumerate(OBS_FIELDS)}


__all__ = ["OBS_DIM", "OBS_FIELDS", "OBS_SCALE", "PiezoNominal", "PiezoParams", "SCENARIOS",
           "SIGNALS", "decode_observation", "loop_width", "pi_apply", "pi_inverse", "pi_operator"]
