"""Observation history: the last K observations and actions, for policies that need memory.

Under a measurement delay of d steps the state includes the last d actions, and the delay is
unknown: a memoryless policy that sees one observation (with one previous action in it) cannot
act on what it needs. With ``history = K`` the observation becomes, in this order::

    [o_t, o_{t-1}, ..., o_{t-K}, a_{t-1}, ..., a_{t-K}]

``o`` the observation the env (or hybrid) returns, ``a`` the action the policy gave it (clipped
to the action space, as the env applies it). At the start of an episode the past observations
are the first one repeated and the past actions zero (nothing was applied yet). Three views
share :class:`History`, so they cannot disagree:

* :class:`ObsHistory`, a Gymnasium wrapper of a single env;
* :class:`VectorObsHistory`, a wrapper of a vector env that follows its autoreset mode
  (``NextStep``: the step that starts a sub-env's new episode restarts its history;
  ``SameStep``: ``info["final_obs"]`` gets the ended episode's history);
* the learned policy's controller in evaluation (``smc_gym.agents.learning.policy``), which
  rebuilds the same observation from what it sees and what it did.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv, VectorWrapper
from gymnasium.vector.utils import batch_space

from smc_gym.config import ConfigError

#: the longest history offered (a delay of the held-out scenarios is at most a few steps)
MAX_HISTORY = 32


def check_history(k: Any) -> int:
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or not 0 <= k <= MAX_HISTORY:
        raise ConfigError(f"history must be an integer in [0, {MAX_HISTORY}], got {k!r}")
    return int(k)


def history_space(obs_space: spaces.Box, act_space: spaces.Box, k: int) -> spaces.Box:
    """The single observation space with a history of ``k``."""
    low = np.concatenate([np.tile(obs_space.low, k + 1), np.tile(act_space.low, k)])
    high = np.concatenate([np.tile(obs_space.high, k + 1), np.tile(act_space.high, k)])
    return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)


class History:
    """The last ``k`` observations and actions of ``n`` envs (float32 ring of shifts)."""

    def __init__(self, n: int, obs_dim: int, act_dim: int, k: int,
                 act_low: np.ndarray | float = -1.0, act_high: np.ndarray | float = 1.0) -> None:
        self.k = check_history(k)
        self.obs = np.zeros((n, k + 1, obs_dim), np.float32)
        self.act = np.zeros((n, k, act_dim), np.float32)
        self.low, self.high = act_low, act_high

    def start(self, obs: np.ndarray, mask: np.ndarray | None = None) -> None:
        """A new episode in the rows of ``mask`` (all when ``None``) whose first observation
        is ``obs`` (rows of all envs)."""
        m = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        o = np.asarray(obs, np.float32)
        self.obs[m] = o[m][:, None, :]
        self.act[m] = 0.0

    def push(self, action: np.ndarray, obs: np.ndarray) -> None:
        """``action`` was applied and ``obs`` came back (rows of all envs)."""
        a = np.clip(np.asarray(action, np.float32).reshape(self.act.shape[0], -1),
                    self.low, self.high)
        if self.k:
            self.obs[:, 1:] = self.obs[:, :-1]
            self.act[:, 1:] = self.act[:, :-1]
            self.act[:, 0] = a
        self.obs[:, 0] = np.asarray(obs, np.float32)

    def observation(self, rows: Any = slice(None)) -> np.ndarray:
        o, a = self.obs[rows], self.act[rows]
        return np.concatenate([o.reshape(o.shape[0], -1), a.reshape(a.shape[0], -1)], axis=1)


class ObsHistory(gym.Wrapper):
    """A single env whose observation carries the last ``k`` observations and actions."""

    def __init__(self, env: gym.Env, k: int) -> None:
        super().__init__(env)
        self.history = History(1, env.observation_space.shape[0], env.action_space.shape[0],
                               k, env.action_space.low, env.action_space.high)
        self.observation_space = history_space(env.observation_space, env.action_space, k)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.history.start(obs[None, :])
        return self.history.observation()[0], info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.history.push(action, obs[None, :])
        return self.history.observation()[0], reward, terminated, truncated, info


class VectorObsHistory(VectorWrapper):
    """A vector env whose observations carry the last ``k`` observations and actions of each
    sub-env, restarted where the wrapped env's autoreset starts a new episode."""

    def __init__(self, env: VectorEnv, k: int) -> None:
        super().__init__(env)
        single_obs, single_act = env.single_observation_space, env.single_action_space
        self.mode = env.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        if self.mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ConfigError(f"an observation history follows the NextStep or SameStep "
                              f"autoreset, got {self.mode}")
        self.history = History(env.num_envs, single_obs.shape[0], single_act.shape[0], k,
                               single_act.low, single_act.high)
        self.single_observation_space = history_space(single_obs, single_act, k)
        self.observation_space = batch_space(self.single_observation_space, env.num_envs)
        self._restarting = np.zeros(env.num_envs, dtype=bool)

    def reset(self, *, seed: Any = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.history.start(obs)
        self._restarting[:] = False
        return self.history.observation(), info

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.env.step(actions)
        done = np.asarray(terminated) | np.asarray(truncated)
        self.history.push(actions, obs)
        if self._restarting.any():  # these sub-envs ignored the action and started anew
            self.history.start(obs, self._restarting)
        if self.mode is AutoresetMode.SAME_STEP and done.any():
            # the returned rows are new episodes; the ended ones' last observation is final_obs
            final = self.history.obs.copy(), self.history.act.copy()
            rows = np.flatnonzero(done)
            for i in rows:
                self.history.obs[i, 0] = np.asarray(info["final_obs"][i], np.float32)
            out = np.full(self.num_envs, None, dtype=object)
            for i in rows:
                out[i] = self.history.observation(slice(i, i + 1))[0]
            self.history.obs[:], self.history.act[:] = final
            info["final_obs"] = out
            self.history.start(obs, done)
        self._restarting = done if self.mode is AutoresetMode.NEXT_STEP else \
            np.zeros(self.num_envs, dtype=bool)
        return self.history.observation(), reward, terminated, truncated, info
