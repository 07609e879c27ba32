"""PettingZoo views of the smc-gym tasks (optional extra ``marl``: ``pip install smc-gym[marl]``).

This is the only package of ``smc_gym`` that imports ``pettingzoo``.

* :mod:`smc_gym.pz.bilateral_v0`: the bilateral task with agents ``master`` and ``slave``;
  also registered in PettingZoo's parallel registry as ``smc_gym/Bilateral1D-v0`` when the
  installed PettingZoo has one (``pettingzoo.make("parallel", "smc_gym/Bilateral1D-v0")``).
"""

from __future__ import annotations

import pettingzoo

from smc_gym.pz import bilateral_v0

PZ_ENV_ID = "smc_gym/Bilateral1D-v0"

# PettingZoo grew a registry in 1.25; older versions only have the module-level constructors.
if hasattr(pettingzoo, "parallel_registry") and PZ_ENV_ID not in pettingzoo.parallel_registry:
    pettingzoo.register("parallel", PZ_ENV_ID, entry_point="smc_gym.pz.bilateral_v0:parallel_env")

__all__ = ["PZ_ENV_ID", "bilateral_v0"]
