"""The contact task of paper Sec. 3.2: params, scenarios, physics and the Gymnasium env."""

from __future__ import annotations

import numpy as np

from smc_gym.contact.params import ContactNominal, ContactParams
from smc_gym.contact.physics import OBS_DIM, OBS_FIELDS, OBS_SCALE, SIGNALS
from smc_gym.contact.scenarios import SCENARIOS


def decode_observation(obs: np.ndarray) -> dict[str, np.ndarray]:
    """Observation(s) ``(..., OBS_DIM)`` -> dict of SI signals (float64), keyed by the names of
    ``OBS_FIELDS`` (new channels are appended, so a controller that reads by name is unaffected
    by them)."""
    obs = np.asarray(obs, dtype=np.float64)
    return {name: obs[..., i] * scale for i, (name, scale) in enumerate(OBS_FIELDS)}


__all__ = ["ContactNominal", "ContactParams", "OBS_DIM", "OBS_FIELDS", "OBS_SCALE", "SCENARIOS",
           "SIGNALS", "decode_observation"]
