"""The bilateral task as a PettingZoo env: agents ``master`` and ``slave``.

As PettingZoo's own modules: ``parallel_env(**kwargs)`` is the parallel env
(:class:`BilateralParallelEnv`) and ``env(**kwargs)`` the same env in the AEC API (PettingZoo's
``parallel_to_aec``, which wraps it in ``OrderEnforcingWrapper``; the agents act in turn,
master then slave, and the simulator steps when both have acted). Both take the arguments of
``smc_gym/Bilateral1D-v0`` (``scenario``, ``render_mode`` and any ``BilateralParams`` field)
plus ``max_cycles``: the episode is truncated after that many steps (cycles of both agents),
or at the scenario's ``time_limit`` if that comes first; ``None`` keeps the ``time_limit``.
An unknown keyword is a ``TypeError`` worded as Python's (``... got an unexpected keyword
argument 'foo'``).

The env is a view of one :class:`smc_gym.bilateral.env.Bilateral1DEnv` (``.gym_env``): one
simulator, one seed stream, so the same actions give the same trajectory in both APIs
(``tests/test_pz_bilateral.py``).

Agents, spaces, rewards
-----------------------
* ``master`` acts on the master actuator, ``slave`` on the slave actuator; each action is
  ``Box(-1, 1, (1,), float32)`` (f = f_max a).
* Each observation is ``Box(low, high, (11,), float32)``, that side's half of the single-agent
  observation: its own encoder position, velocity and force sensor (fresh), the other side's
  position, velocity and force as delivered by the channel (``delay_steps`` late), alpha, beta,
  its own previous action and the position and force errors x_m - alpha x_s, f_h - beta f_e
  from what it has. Layout: ``smc_gym.bilateral.SIDE_OBS_FIELDS``.
* Rewards, with J_x = w_pos H((x_m - alpha x_s)/(pos_tol pos_norm)) and J_F = w_force H((f_h -
  beta f_e)/(force_tol force_norm)) (the single-agent env's terms), H the Huber term of
  ``smc_gym.kernel.cost_term``: the master answers for
  force reflection, the slave for position tracking, and each carries ``w_shared`` (default
  0.5) of the other's term::

      r_master = -min(J_F + w_shared J_x + w_rate (da_m)^2, step_cost_max)
      r_slave  = -min(J_x + w_shared J_F + w_rate (da_s)^2, step_cost_max)

  On a failure step both get ``-step_cost_max (2 max_steps - k + 1)``.

  With ``w_shared = 1`` both agents get the full transparency term (fully cooperative).
* Both agents end together: on a failure both are terminated, at the time limit both are
  truncated. ``infos[agent]`` is the Gym env's ``info`` of the step: the same flat keys at
  every step and at reset (``Bilateral1DEnv.info_keys``).
* ``render_mode``: ``"rgb_array"`` (``render()`` returns the frame) or ``"human"`` (a matplotlib
  window, drawn during ``reset`` and ``step`` as the Gym env does); ``close()`` closes it.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from smc_gym.bilateral import SIDE_OBS_DIM
from smc_gym.bilateral.env import Bilateral1DEnv
from smc_gym.bilateral.physics import SIDE_OBS_HIGH, SIDE_OBS_LOW
from smc_gym.config import ConfigError, describe
from smc_gym.env_base import FINISHED, NOT_STARTED, check_keywords, numeric_array

AGENTS = ("master", "slave")


class BilateralParallelEnv(ParallelEnv):
    """Bilateral teleoperation with a master agent and a slave agent (see module docstring)."""

    metadata = {"name": "bilateral_v0", "render_modes": ["human", "rgb_array"],
                "is_parallelizable": True, "render_fps": 50}

    def __init__(self, scenario: str = "sponge", render_mode: str | None = None,
                 max_cycles: int | None = None, **overrides: Any) -> None:
        if max_cycles is not None:
            if isinstance(max_cycles, bool | np.bool_) or not isinstance(
                    max_cycles, int | np.integer) or max_cycles < 1:
                raise ConfigError(f"max_cycles must be an integer >= 1 or None, got "
                                  f"{describe(max_cycles)}")
            max_cycles = int(max_cycles)
        check_keywords(f"{type(self).__name__}.__init__", overrides,
                       Bilateral1DEnv.scenarios.get(scenario),
                       ("scenario", "render_mode", "max_cycles"))
        self.gym_env = Bilateral1DEnv(scenario=scenario, render_mode=render_mode, **overrides)
        self.render_mode = render_mode
        self.max_cycles = max_cycles
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self._obs_spaces = {a: spaces.Box(SIDE_OBS_LOW, SIDE_OBS_HIGH, dtype=np.float32)
                            for a in AGENTS}
        self._act_spaces = {a: spaces.Box(-1.0, 1.0, (1,), np.float32) for a in AGENTS}
        self._cycles = 0
        self._started = False

    @property
    def nominal(self):
        return self.gym_env.nominal

    @property
    def params(self):
        return self.gym_env.params

    @functools.cache  # noqa: B019 - PettingZoo wants the same object back
    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_spaces[self._check_agent(agent)]

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.Box:
        return self._act_spaces[self._check_agent(agent)]

    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, info = self.gym_env.reset(seed=seed, options=options)
        if seed is not None:  # the spaces' own sampling follows the env seed, as Gymnasium's
            for i, a in enumerate(AGENTS):
                self._act_spaces[a].seed(seed + 1 + i)
                self._obs_spaces[a].seed(seed + 11 + i)
        self.agents = list(AGENTS)
        self._cycles = 0
        self._started = True
        return self._split(obs), {a: dict(info) for a in AGENTS}

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise ValueError(FINISHED if self._started else NOT_STARTED)
        if not isinstance(actions, dict):
            raise ValueError(f"actions must be a dict keyed by agent ({', '.join(AGENTS)}), got "
                             f"{describe(actions)}")
        unknown = [k for k in actions if k not in AGENTS]
        if unknown:
            raise ValueError(f"unknown agent {unknown[0]!r} in actions; accepted: "
                             f"{', '.join(AGENTS)}")
        missing = [a for a in AGENTS if a not in actions]
        if missing:
            raise ValueError(f"actions must contain every live agent {list(AGENTS)}, missing "
                             f"{missing}")
        a = np.concatenate([numeric_array(actions[ag], f"action of {ag}").reshape(-1)
                            for ag in AGENTS])
        if a.shape != (2,):
            raise ValueError(f"each action must have shape (1,), got "
                             f"{[np.shape(actions[ag]) for ag in AGENTS]}")
        obs, _, terminated, truncated, info = self.gym_env.step(a)
        self._cycles += 1
        if self.max_cycles is not None and self._cycles >= self.max_cycles:
            truncated = not terminated
        rewards = {ag: float(info[f"reward_{ag}"]) for ag in AGENTS}
        terms = dict.fromkeys(AGENTS, bool(terminated))
        truncs = dict.fromkeys(AGENTS, bool(truncated))
        infos = {ag: dict(info) for ag in AGENTS}
        if terminated or truncated:
            self.agents = []
        return self._split(obs), rewards, terms, truncs, infos

    def render(self):
        return self.gym_env.render()

    def close(self) -> None:
        self.gym_env.close()

    # -- helpers --------------------------------------------------------------------------------
    @staticmethod
    def _split(obs: np.ndarray) -> dict[str, np.ndarray]:
        return {"master": obs[:SIDE_OBS_DIM].copy(), "slave": obs[SIDE_OBS_DIM:].copy()}

    def _check_agent(self, agent: str) -> str:
        if agent not in AGENTS:
            raise ValueError(f"unknown agent {agent!r}; accepted: {', '.join(AGENTS)}")
        return agent


def parallel_env(**kwargs: Any) -> BilateralParallelEnv:
    """The parallel env; keyword arguments as ``smc_gym/Bilateral1D-v0`` plus ``max_cycles``."""
    return BilateralParallelEnv(**kwargs)


def env(**kwargs: Any) -> AECEnv:
    """The AEC env (PettingZoo's ``parallel_to_aec`` of :func:`parallel_env`, order-enforced);
    keyword arguments as :func:`parallel_env`.

    Actions are not wrapped in ``ClipOutOfBoundsWrapper``: the env clips an out-of-range action
    itself and counts it (``infos[agent]["n_clipped"]``), which a clipping wrapper would hide.
    """
    return parallel_to_aec(parallel_env(**kwargs))
