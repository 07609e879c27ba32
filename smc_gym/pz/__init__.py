"""PettingZoo views of the smc-gym tasks (optional extra ``marl``: ``pip install smc-gym[marl]``).

This is the only package of ``smc_gym`` that imports ``pettingzoo``.

* :mod:`smc_gym.pz.bilateral_v0`: the bilateral task with agents ``master`` and ``slave``:
  ``bilateral_v0.env()`` (AEC) and ``bilateral_v0.parallel_env()``, as PettingZoo's own
  modules. When the installed PettingZoo has registries (1.25 on) both are registered as
  ``smc_gym/Bilateral1D-v0``: ``pettingzoo.make("aec", "smc_gym/Bilateral1D-v0")`` and
  ``pettingzoo.make("parallel", "smc_gym/Bilateral1D-v0")``.
"""

from __future__ import annotations

try:
    import pettingzoo
except ModuleNotFoundError as exc:
    if exc.name != "pettingzoo":
        raise
    # a ModuleNotFoundError still (an ImportError) naming pettingzoo, so code that maps a
    # missing module to its extra (the smc-gym CLI) keeps working
    raise ModuleNotFoundError(
        'smc_gym.pz needs PettingZoo, which is not installed; install the marl extra: '
        'pip install "smc-gym[marl]"', name="pettingzoo") from None

from smc_gym.pz import bilateral_v0

PZ_ENV_ID = "smc_gym/Bilateral1D-v0"

# PettingZoo grew registries in 1.25; older versions only have the module-level constructors.
if hasattr(pettingzoo, "parallel_registry"):
    for _kind, _registry, _entry in (("aec", pettingzoo.aec_registry, "env"),
                                     ("parallel", pettingzoo.parallel_registry, "parallel_env")):
        if PZ_ENV_ID not in _registry:
            pettingzoo.register(_kind, PZ_ENV_ID, entry_point=f"smc_gym.pz.bilateral_v0:{_entry}")

__all__ = ["PZ_ENV_ID", "bilateral_v0"]
