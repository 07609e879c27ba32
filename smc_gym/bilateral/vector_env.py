"""Native vector env of the bilateral task: ``gym.make_vec("smc_gym/Bilateral1D-v0", ...)``."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from smc_gym.bilateral import physics as ph
from smc_gym.bilateral.env import Bilateral1DEnv
from smc_gym.vector import SimVectorEnv


class Bilateral1DVectorEnv(SimVectorEnv):
    """``num_envs`` copies of ``smc_gym/Bilateral1D-v0`` stepped in one call of the kernel.

    ## Description
    The task, observation, action, reward and episode end are those of
    :class:`smc_gym.bilateral.env.Bilateral1DEnv` (see its docstring); this class batches them.
    All sub-envs share one :class:`~smc_gym.bilateral.sim.BilateralSim` with ``num_envs`` rows,
    so a step of every sub-env is one call of the compiled kernel
    :func:`smc_gym.bilateral.physics.bilateral_step`, the same code the single env runs with one
    row. Each sub-env samples its own episode parameters from the scenario at every reset.

    ## Action space
    ``Box(-1, 1, (num_envs, 2), float32)``: (master, slave) per sub-env. Out-of-range actions
    are clipped and counted per sub-env; a non-finite action raises ``ValueError`` naming the
    sub-env and the value.

    ## Observation space
    The single env's observation space batched: ``(num_envs, 22)`` float32 (master side, then
    slave side).

    ## Rewards, starting state, episode end
    As the single env, per sub-env: ``rewards``, ``terminations`` and ``truncations`` are arrays
    of shape ``(num_envs,)``.

    ## Seeding
    ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i``; ``reset(seed=[s0, s1, ...])`` with the
    listed seeds; ``seed=None`` keeps the sub-envs' generators. Sub-env ``i`` then reproduces
    ``gym.make("smc_gym/Bilateral1D-v0")`` reset with the same seed, bit for bit, over every
    episode including the automatic resets (``tests/test_bilateral_vector_env.py``).

    ## Autoreset
    ``metadata["autoreset_mode"]`` is the mode given by ``autoreset_mode``: ``"NextStep"``
    (default, as ``SyncVectorEnv``), ``"SameStep"`` (the ended episode's last observation and
    info are in ``info["final_obs"]`` and ``info["final_info"]``) or ``"Disabled"`` (reset
    ended sub-envs with ``reset(options={"reset_mask": mask})``).

    ## Info
    The single env's keys as arrays with ``_key`` masks (``VectorEnv._add_info`` layout): the
    true signals ``t, x_m, v_m, x_s, v_s, x_d, f_h, f_e, u_m, u_s`` (SI, shape ``(num_envs,)``),
    ``rewards`` (``{"master": ..., "slave": ...}``, the PettingZoo agents' rewards), ``clipped``
    and ``n_clipped`` for sub-envs that stepped, ``failure`` for sub-envs that terminated, and
    ``params``, ``scenario`` and ``nominal`` for sub-envs that (auto)reset. The current
    parameters of every sub-env are ``env.params`` (a list of ``BilateralParams``).

    ## Arguments
    ``gym.make_vec("smc_gym/Bilateral1D-v0", num_envs=N, scenario="sponge",
    autoreset_mode="NextStep", **overrides)``; ``scenario`` and ``overrides`` as for the single
    env (shared by all sub-envs).

    ## Version history
    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50,
                "autoreset_mode": AutoresetMode.NEXT_STEP}
    single_env_cls = Bilateral1DEnv
    reward_column = ph.R_GYM

    def __init__(self, num_envs: int = 1, scenario: str = "sponge",
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, **overrides: Any) -> None:
        super().__init__(num_envs, scenario, autoreset_mode, render_mode, **overrides)

    def _put_step_info(self, infos: dict[str, Any], live: np.ndarray) -> None:
        reward = self.sim.reward
        sub = {}
        for name, col in (("master", ph.R_MASTER), ("slave", ph.R_SLAVE)):
            sub[name] = np.where(live, reward[:, col], 0.0)
            sub[f"_{name}"] = live.copy()
        infos["rewards"], infos["_rewards"] = sub, live.copy()

