"""Native vector env of the piezo task: ``gym.make_vec("smc_gym/Piezo1D-v0", num_envs=N)``."""

from __future__ import annotations

from typing import Any

from gymnasium.vector import AutoresetMode, VectorEnv

from smc_gym.piezo.env import Piezo1DEnv
from smc_gym.vector import SimVectorEnv


# VectorEnv again among the direct bases (the MRO is unchanged: SimVectorEnv already derives
# from it): skrl's wrap_env(env, wrapper="auto") looks for a gymnasium class among
# type(env).__bases__ and type(env.unwrapped).__bases__ only, not the whole MRO.
class Piezo1DVectorEnv(SimVectorEnv, VectorEnv):
    """``num_envs`` copies of ``smc_gym/Piezo1D-v0`` stepped in one call of the physics kernel.

    The task, observation, action, reward and episode end are those of
    :class:`smc_gym.piezo.env.Piezo1DEnv`; seeding, autoreset (``"NextStep"`` by default,
    ``"SameStep"``, ``"Disabled"``), the batched ``info`` and ``get_attr`` / ``set_attr`` /
    ``call`` are those of every native vector env of smc-gym (:class:`smc_gym.vector.SimVectorEnv`
    and :class:`smc_gym.contact.vector_env.Contact1DVectorEnv`, whose docstring spells them
    out). Sub-env ``i`` reset with seed ``s + i`` reproduces the single env with seed ``s + i``,
    bit for bit.

    ``gym.make_vec("smc_gym/Piezo1D-v0", num_envs=N, scenario="nominal",
    autoreset_mode="NextStep", **overrides)``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50,
                "autoreset_mode": AutoresetMode.NEXT_STEP}
    single_env_cls = Piezo1DEnv

    def __init__(self, num_envs: int = 1, scenario: str = "nominal",
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, **overrides: Any) -> None:
        super().__init__(num_envs, scenario, autoreset_mode, render_mode, **overrides)
