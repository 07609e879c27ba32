"""Hand a Gymnasium ``VectorEnv`` (e.g. smc-gym's native vector env) to stable-baselines3.

SB3 2.x trains on its own ``VecEnv`` API and cannot take a ``gymnasium.vector.VectorEnv``.
:class:`SB3VecEnv` translates, following what SB3's ``DummyVecEnv`` does for N single envs:

* ``step`` returns ``(obs, rewards, dones, infos)`` with ``dones = terminated | truncated``,
  ``rewards`` float32 and ``infos`` a list of dicts. Every info has ``"TimeLimit.truncated"``
  (``truncated and not terminated``); an ended env's info has ``"terminal_observation"`` (its
  last observation) while ``obs`` already holds the first observation of its next episode.
* ``reset()`` returns only the observations; the reset infos are in ``reset_infos``.
* seeding goes through ``seed(s)`` (env ``i`` gets ``s + i`` at the next ``reset()``), and
  options through ``set_options``, as for every SB3 ``VecEnv``.

With the same seeds it produces the same observations, rewards, dones and terminal
observations as ``DummyVecEnv`` over the single envs (``tests/test_sb3_vec.py``).

Vector envs in same-step autoreset mode are used as they are (the cheapest path). Next-step
and disabled modes are supported by resetting ended envs at once with
``reset(options={"reset_mask": ...})``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
    VecEnvWrapper,
)


class SB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` view of a Gymnasium ``VectorEnv`` with a ``Box`` observation space.

    :param venv: the vector env; it is reset by the first ``reset()``.
    :param info_keys: keys of the vector env's ``info`` (e.g. ``"x"``, ``"f_env"``) copied into
        every per-env info dict. Empty by default, because building N dicts of signals on every
        step costs more than the physics at large N.

    ``get_attr`` returns each env's attribute where the vector env answers Gymnasium's
    ``VectorEnv.get_attr`` for it (smc-gym's vector envs do: ``get_attr("params")`` gives each
    env's episode parameters), else the vector env's own attribute for every index;
    ``set_attr`` and ``env_method`` act on the vector env itself (its attributes are shared by,
    or batched over, all envs), so they return the same value for every index.
    """

    def __init__(self, venv: VectorEnv, info_keys: Sequence[str] = ()) -> None:
        if not isinstance(venv, VectorEnv):
            raise ValueError(f"venv must be a gymnasium.vector.VectorEnv, got "
                             f"{type(venv).__name__}")
        if not isinstance(venv.single_observation_space, gym.spaces.Box):
            raise ValueError(f"only Box observation spaces are supported, got "
                             f"{venv.single_observation_space}")
        mode = venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        self.venv = venv
        self.autoreset_mode = AutoresetMode(mode)
        self.info_keys = tuple(info_keys)
        self._actions: np.ndarray | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    @classmethod
    def make(cls, env_id: str, num_envs: int, info_keys: Sequence[str] = (),
             **kwargs: Any) -> SB3VecEnv:
        """``gym.make_vec(env_id, num_envs, autoreset_mode="SameStep", **kwargs)`` adapted."""
        venv = gym.make_vec(env_id, num_envs=num_envs, autoreset_mode=AutoresetMode.SAME_STEP,
                            **kwargs)
        return cls(venv, info_keys=info_keys)

    # -- VecEnv API -----------------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._common_options()
        obs, infos = self.venv.reset(seed=seeds, options=options)
        self.reset_infos = self._split(infos, np.ones(self.num_envs, dtype=bool))
        self._reset_seeds()
        self._reset_options()
        return np.asarray(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise ValueError("step_wait() called without step_async(actions)")
        actions = np.asarray(self._actions).reshape(self.venv.action_space.shape)
        self._actions = None
        obs, rewards, terminated, truncated, infos = self.venv.step(actions)
        obs = np.array(obs)
        terminated = np.asarray(terminated, dtype=bool)
        truncated = np.asarray(truncated, dtype=bool)
        dones = terminated | truncated
        time_limit = (truncated & ~terminated).tolist()
        out = [{"TimeLimit.truncated": t} for t in time_limit]
        if self.info_keys:
            self._copy_keys(infos, out)
        if dones.any():
            done_idx = np.flatnonzero(dones)
            if self.autoreset_mode is AutoresetMode.SAME_STEP:
                final_obs = infos["final_obs"]
                for i in done_idx:
                    out[i]["terminal_observation"] = np.asarray(final_obs[i])
                final_info = infos.get("final_info", {})
                if self.info_keys:
                    self._copy_keys(final_info, out, only=dones)
                reset_infos = self._split(infos, dones)
            else:
                for i in done_idx:
                    out[i]["terminal_observation"] = obs[i].copy()
                new_obs, new_infos = self.venv.reset(options={"reset_mask": dones})
                obs[dones] = np.asarray(new_obs)[dones]
                reset_infos = self._split(new_infos, dones)
            for i in done_idx:
                self.reset_infos[i] = reset_infos[i]
        return obs, np.asarray(rewards, dtype=np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        idx = self._indices(indices)
        if hasattr(self.venv, "get_attr"):
            try:
                values = self.venv.get_attr(attr_name)
            except AttributeError:
                pass  # not an attribute of the sub-envs: perhaps one of the vector env
            else:
                return [values[i] for i in idx]
        value = getattr(self.venv, attr_name)
        return [value] * len(idx)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs

    # -- helpers --------------------------------------------------------------------------------
    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def _common_options(self) -> dict[str, Any] | None:
        opts = [o for o in self._options if o]
        if not opts:
            return None
        if len(opts) != self.num_envs or any(o != opts[0] for o in opts):
            raise ValueError("the vector env takes one options dict for all envs; set_options "
                             "got different options per env")
        return dict(opts[0])

    def _copy_keys(self, infos: dict[str, Any], out: list[dict[str, Any]],
                   only: np.ndarray | None = None) -> None:
        for key in self.info_keys:
            if key not in infos:
                continue
            values, mask = infos[key], infos.get(f"_{key}")
            for i in range(self.num_envs):
                if (only is None or only[i]) and (mask is None or mask[i]):
                    if isinstance(values, dict):  # a nested info of an outside vector env
                        out[i][key] = _unbatch(values, i)
                        continue
                    item = values[i]
                    out[i][key] = item.item() if isinstance(item, np.generic) else item

    def _split(self, infos: dict[str, Any], which: np.ndarray) -> list[dict[str, Any]]:
        """Per-env dicts of the vector info for envs in ``which`` (others empty)."""
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(which):
            out[i] = _unbatch(infos, int(i))
        return out


def _unbatch(infos: dict[str, Any], i: int) -> dict[str, Any]:
    """The info of env ``i`` from a vector info (the inverse of ``VectorEnv._add_info``)."""
    out: dict[str, Any] = {}
    for key, value in infos.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        mask = infos.get(f"_{key}")
        if mask is not None and not mask[i]:
            continue
        if isinstance(value, dict):
            out[key] = _unbatch(value, i)
        else:
            item = value[i]
            out[key] = item.item() if isinstance(item, np.generic) else item
    return out


class RewardFloor(VecEnvWrapper):
    """Each reward bounded below at ``floor`` (``train.py`` puts it between ``VecMonitor``,
    which records the env's own returns, and ``VecNormalize``).

    Why: an env's failure step costs the worst return of the rest of the episode plus a whole
    episode's (``-step_cost_max (2 max_steps - k + 1)``, -4e5 on contact), so that failing never
    pays. ``VecNormalize`` divides rewards by a running standard deviation of the return over
    the whole of training; the failures of the first random episodes inflate it for good (the
    shipped contact_ppo's: 5260, against about 1 for the tracking errors PPO must resolve), and
    the fine tracking signal drowns in the value function's error. With ``floor = -step_cost_max
    / (1 - gamma)``, the discounted return of the costliest possible rest of an episode, a
    failure still never pays under the discounted objective the learner maximises, and the
    reward scale stays that of ordinary steps.
    """

    def __init__(self, venv: VecEnv, floor: float) -> None:
        if not np.isfinite(floor):
            raise ValueError(f"the reward floor must be finite, got {floor}")
        super().__init__(venv)
        self.floor = float(floor)

    def reset(self) -> VecEnvObs:
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        return obs, np.maximum(rewards, np.float32(self.floor)), dones, infos


def discounted_floor(step_cost_max: float, gamma: float) -> float:
    """``-step_cost_max / (1 - gamma)``: no discounted return of the rest of an episode is
    lower, so a failure bounded at it still never pays."""
    if not 0 <= gamma < 1:
        raise ValueError(f"gamma must be in [0, 1), got {gamma}")
    return -float(step_cost_max) / (1.0 - gamma)
