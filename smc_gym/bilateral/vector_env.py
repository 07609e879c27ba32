"""Native vector env of the bilateral task: ``gym.make_vec("smc_gym/Bilateral1D-v0", ...)``."""

from __future__ import annotations

from typing import Any

from gymnasium.vector import AutoresetMode, VectorEnv

from smc_gym.bilateral.env import Bilateral1DEnv
from smc_gym.vector import SimVectorEnv


# VectorEnv again among the direct bases (the MRO is unchanged: SimVectorEnv already derives
# from it): skrl's wrap_env(env, wrapper="auto") looks for a gymnasium class among
# type(env).__bases__ and type(env.unwrapped).__bases__ only, not the whole MRO.
class Bilateral1DVectorEnv(SimVectorEnv, VectorEnv):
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
    One mode per env, ``autoreset_mode``, in ``metadata["autoreset_mode"]``:

    * ``"NextStep"`` (the default, Gymnasium's): the step after an episode ended resets that
      sub-env, ignores its action and returns reward 0, ``terminated = truncated = False`` and
      the new episode's first observation and (reset) info;
    * ``"SameStep"`` (what SB3 training uses): the ending step resets the sub-env at once and
      returns the new episode's first observation and info; the ended episode's last
      observation and info are ``info["final_obs"]`` and ``info["final_info"]`` (with masks
      ``_final_obs``, ``_final_info``), present on the steps where a sub-env ended, as
      ``SyncVectorEnv`` gives them;
    * ``"Disabled"``: reset ended sub-envs with ``reset(options={"reset_mask": mask})``.

    ## Info
    The single env's keys, the same at every step and at reset, as arrays of shape
    ``(num_envs,)`` with ``_key`` masks (``VectorEnv._add_info`` layout, every mask True on a
    step): the true signals ``t, x_m, v_m, x_s, v_s, x_d, f_h, f_e, u_m, u_s`` (SI),
    ``reward_master`` and ``reward_slave`` (the PettingZoo agents' rewards), ``clipped``,
    ``n_clipped`` and ``failure`` (the code, names in ``env.failures``). A sub-env that
    (auto)reset reports its reset info. The current parameters of every sub-env are
    ``env.params`` (a list of ``BilateralParams``), also ``env.get_attr("params")``.

    ## Sub-env attributes
    ``get_attr(name)``, ``call(name, *args, **kwargs)`` and ``set_attr(name, values)`` answer as
    ``SyncVectorEnv`` does for its sub-envs (a tuple of one value per sub-env):
    ``params``, ``np_random`` and ``np_random_seed`` per sub-env; ``scenario``, ``nominal``,
    ``overrides``, ``failures``, ``info_keys``, ``render_mode``, ``metadata``,
    ``observation_space`` and ``action_space`` (the single env's) shared; ``call("render")``
    gives each sub-env's frame. ``set_attr`` sets ``np_random`` or a new attribute of the
    sub-envs; the others are read-only (``AttributeError``).

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns one frame per sub-env. A window
    (``"human"``) is the single env's; many sub-envs have no one picture to show.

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

    def __init__(self, num_envs: int = 1, scenario: str = "sponge",
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, **overrides: Any) -> None:
        super().__init__(num_envs, scenario, autoreset_mode, render_mode, **overrides)
