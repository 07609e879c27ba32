"""Residual-on-SMC hybrids: ``u = sat(u_SMC(o) + lambda a_pi(o, u_SMC))``.

A residual policy acts on the task's observation with the base controller's action appended
(so the problem stays Markov: the policy sees what it corrects) and outputs a correction
``a_pi`` in [-1, 1]; ``authority`` (lambda) bounds how far it can move the command. The applied
action is clipped to the actuator range.

Three views of one rule (:func:`hybrid_action`), so they cannot disagree:

* :class:`ResidualEnv`, a single Gymnasium env (registered as ``smc_gym/Contact1DResidual-v0``
  and ``smc_gym/Bilateral1DResidual-v0``, for plain SB3 and rl_zoo3 users);
* :class:`ResidualVectorEnv`, the same over a task's native vector env (what training uses);
* :class:`HybridController`, a batched controller for evaluation, which adds a learned
  residual policy to the base controller.

With a residual of zero the hybrid is the base controller, bit for bit
(``tests/test_residual.py``).

**What the SMC integrates.** The discrete SMC is an increment law, ``u(k) = u(k-1) + ...``. By
default (``integrate="own"``) it adds the increment to its *own* previous output: its integral
action then sees a persistent residual as a disturbance and slowly cancels it, which keeps the
hybrid close to the SMC (safe, but it limits what the residual can change). With
``integrate="applied"`` the SMC adds to the *applied* previous action (the observation's
``prev_action``), so a persistent correction stays. Both are offered; the shipped configs say
which they use.

**Bilateral sides.** ``side="both"`` corrects both actuators; ``"slave"`` or ``"master"``
corrects one side, the other is the plain SMC (the residual action then has one entry).
"""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from smc_gym.baselines import Controller, make_controller
from smc_gym.config import ConfigError
from smc_gym.env_base import check_keywords
from smc_gym.tasks import TASK_SPECS
from smc_gym.vector import SubEnvAttributes, parse_autoreset_mode

INTEGRATE = ("own", "applied")


def check_residual(task: str, authority: float, integrate: str, side: str) -> None:
    """``ConfigError`` (one line) for settings a hybrid cannot have."""
    if task not in TASK_SPECS:
        raise ConfigError(f"unknown task {task!r}; accepted: {', '.join(TASK_SPECS)}")
    if isinstance(authority, bool) or not isinstance(authority, int | float) \
            or not 0.0 <= float(authority) <= 2.0:
        raise ConfigError(f"residual authority must be a number in [0, 2], got {authority!r}")
    if integrate not in INTEGRATE:
        raise ConfigError(f"residual integrate must be one of {', '.join(INTEGRATE)}, "
                          f"got {integrate!r}")
    if side not in TASK_SPECS[task].hybrid_sides:
        raise ConfigError(f"residual side for task {task} must be one of "
                          f"{', '.join(TASK_SPECS[task].hybrid_sides)}, got {side!r}")


def base_controller(task: str, nominal: Any, num_envs: int, base: str = "smc",
                    integrate: str = "own", overrides: dict | None = None) -> Controller:
    """The base controller of a hybrid, with the ``integrate`` choice applied."""
    kw = dict(overrides or {})
    if integrate == "applied":
        kw["integrate_applied"] = True
    return make_controller(task, base, nominal, num_envs, **kw)


def side_columns(task: str, side: str) -> list[int] | None:
    """The action columns a hybrid's learned part drives: all (``None``) for ``"both"``, else
    the agent's columns from the task's multi-agent view."""
    return None if side == "both" else list(TASK_SPECS[task].agents[side].action)


def hybrid_action(a_base: np.ndarray, a_res: np.ndarray, authority: float,
                  cols: list[int] | None = None) -> np.ndarray:
    """``clip(a_base + authority * a_res, -1, 1)`` on the corrected columns ``cols`` (all when
    ``None``; :func:`side_columns`), in float64."""
    a = np.array(a_base, dtype=np.float64, copy=True)
    res = np.clip(np.asarray(a_res, dtype=np.float64), -1.0, 1.0).reshape(a.shape[0], -1)
    if cols is None:
        a = a + authority * res
    else:
        a[:, cols] = a[:, cols] + authority * res
    return np.clip(a, -1.0, 1.0)


def _residual_dim(act_dim: int, cols: list[int] | None) -> int:
    return act_dim if cols is None else len(cols)


def _augmented_space(obs_space: spaces.Box, act_dim: int) -> spaces.Box:
    low = np.concatenate([obs_space.low, -np.ones(act_dim, dtype=np.float32)])
    high = np.concatenate([obs_space.high, np.ones(act_dim, dtype=np.float32)])
    return spaces.Box(low, high, dtype=np.float32)


def augment(obs: np.ndarray, a_base: np.ndarray) -> np.ndarray:
    """The residual policy's observation: the task's observation, then the base action."""
    return np.concatenate([np.asarray(obs, dtype=np.float32),
                           np.asarray(a_base, dtype=np.float32)], axis=-1)


#: keyword arguments of the hybrids besides the task's parameter fields
RESIDUAL_KEYWORDS = ("scenario", "authority", "integrate", "side", "base", "render_mode")
#: the autoreset modes of :class:`ResidualVectorEnv` (a batched base controller restarts some
#: rows only at a step, so a ``reset_mask`` reset, which the disabled mode needs, is not offered)
HYBRID_AUTORESET = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)


def check_env_keywords(owner: str, task: str, scenario: str | None,
                       env_overrides: dict[str, Any], named: tuple[str, ...]) -> None:
    """``TypeError`` worded as Python's for a keyword that is neither in ``named`` nor a
    parameter field of ``task`` (``render_mode`` goes on to the task's env)."""
    spec = TASK_SPECS[task]
    fields = {k: v for k, v in env_overrides.items() if k != "render_mode"}
    check_keywords(owner, fields, spec.scenarios.get(scenario or spec.default_scenario), named)


class ResidualEnv(gym.Wrapper):
    """A task's single env driven by ``sat(u_SMC + authority * a)``; ``a`` is the action.

    ``gym.make("smc_gym/Contact1DResidual-v0", scenario=..., authority=0.2, integrate="own",
    render_mode=None, **env_overrides)``. Observation: the task's observation followed by the
    base controller's action (``act_dim`` more entries in [-1, 1]). ``info`` is the task env's
    (the same keys at every step and at reset) plus ``u_base``, that base action.
    """

    def __init__(self, task: str, scenario: str | None = None, authority: float = 0.2,
                 integrate: str = "own", side: str = "both", base: str = "smc",
                 **env_overrides: Any) -> None:
        check_residual(task, authority, integrate, side)
        check_env_keywords(f"{type(self).__name__}.__init__", task, scenario, env_overrides,
                           RESIDUAL_KEYWORDS)
        spec = TASK_SPECS[task]
        env = gym.make(spec.env_id, scenario=scenario or spec.default_scenario,
                       disable_env_checker=True, **env_overrides).unwrapped
        super().__init__(env)
        self.task, self.authority, self.side = task, float(authority), side
        self.cols = side_columns(task, side)
        self.ctrl = base_controller(task, env.nominal, 1, base, integrate)
        act_dim = env.action_space.shape[0]
        self.observation_space = _augmented_space(env.observation_space, act_dim)
        self.action_space = spaces.Box(-1.0, 1.0, (_residual_dim(act_dim, self.cols),), np.float32)
        self._a_base = np.zeros((1, act_dim))

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.ctrl.reset()
        self._a_base = self.ctrl.act(obs[None, :])
        info["u_base"] = self._a_base[0].copy()
        return augment(obs, self._a_base[0]), info

    def step(self, action):
        res = np.asarray(action, dtype=np.float64)
        if res.size != self.action_space.shape[0] or not np.all(np.isfinite(res)):
            raise ValueError(f"residual action must be {self.action_space.shape[0]} finite "
                             f"numbers, got {np.asarray(action).tolist()}")
        applied = hybrid_action(self._a_base, res.reshape(1, -1), self.authority, self.cols)
        obs, reward, terminated, truncated, info = self.env.step(
            applied[0].astype(np.float32))
        self._a_base = self.ctrl.act(obs[None, :])
        info["u_base"] = self._a_base[0].copy()
        return augment(obs, self._a_base[0]), reward, terminated, truncated, info


class HybridVectorEnv(SubEnvAttributes, VectorEnv):
    """What the hybrid vector envs share (:class:`ResidualVectorEnv`,
    ``scheduled.ScheduledVectorEnv``): the task's native vector env underneath, in the
    ``NextStep`` (default) or ``SameStep`` autoreset mode, one reset for every sub-env, the
    native env's rendering and sub-env attributes plus the hybrid's own (:meth:`_own_attrs`).
    """

    def _open(self, task: str, num_envs: int, scenario: str | None,
              autoreset_mode: str | AutoresetMode, env_overrides: dict[str, Any]) -> None:
        mode = parse_autoreset_mode(autoreset_mode, HYBRID_AUTORESET, type(self).__name__)
        spec = TASK_SPECS[task]
        self.venv = gym.make_vec(spec.env_id, num_envs=num_envs,
                                 scenario=scenario or spec.default_scenario,
                                 autoreset_mode=mode, **env_overrides)
        self.task, self.num_envs, self.autoreset_mode = task, num_envs, mode
        self.nominal = self.venv.unwrapped.nominal
        self.metadata = {**self.venv.metadata, "autoreset_mode": mode}
        self.render_mode = self.venv.render_mode
        self._restarting = np.zeros(num_envs, dtype=bool)  # next-step: starts a new episode

    def _spaces(self, single_obs: spaces.Box, single_act: spaces.Box) -> None:
        self.single_observation_space, self.single_action_space = single_obs, single_act
        self.observation_space = gym.vector.utils.batch_space(single_obs, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(single_act, self.num_envs)

    @property
    def params(self):
        return self.venv.unwrapped.params

    def _reset_all(self, seed: Any, options: dict | None):
        if options is not None and "reset_mask" in options:
            raise ValueError(f"{type(self).__name__} resets every sub-env at once (its batched "
                             f"base controller starts some rows' episodes only at a step); "
                             f"use autoreset_mode 'NextStep' or 'SameStep'")
        self._restarting[:] = False
        return self.venv.reset(seed=seed, options=options)

    def render(self):
        return self.venv.render()

    def close(self, **kwargs: Any) -> None:
        self.venv.close()

    def _own_attrs(self) -> dict[str, Any]:
        return {}

    def _sub_env_getters(self) -> dict[str, Any]:
        n = self.num_envs

        def shared(value: Any) -> Any:
            return lambda: (value,) * n

        return {**self.venv.unwrapped._sub_env_getters(),
                "observation_space": shared(self.single_observation_space),
                "action_space": shared(self.single_action_space), "task": shared(self.task),
                **{k: shared(v) for k, v in self._own_attrs().items()}}

    def _sub_env_setters(self) -> dict[str, Any]:
        return self.venv.unwrapped._sub_env_setters()


class ResidualVectorEnv(HybridVectorEnv):
    """:class:`ResidualEnv` over a task's native vector env.

    ``ResidualVectorEnv(task, num_envs, scenario=None, authority=0.2, integrate="own",
    side="both", base="smc", autoreset_mode="NextStep", **env_overrides)``, also
    ``gym.make_vec("smc_gym/Contact1DResidual-v0", num_envs=N, ...)``. Sub-env ``i`` reproduces
    a :class:`ResidualEnv` seeded alike.

    * Autoreset, ``metadata["autoreset_mode"]``: ``"NextStep"`` (the default, Gymnasium's: the
      step after an episode ended starts the next one, ignoring its action) or ``"SameStep"``
      (what SB3 training uses: the ending step starts the next episode; ``info["final_obs"]``
      holds the ended episode's last observation, augmented with the base action computed from
      it by a copy of the base controller, so the terminal value is bootstrapped from a
      consistent observation, and ``info["final_info"]`` its info). ``"Disabled"`` and
      ``reset(options={"reset_mask": ...})`` are not offered: the batched base controller can
      start some rows' episodes only at a step.
    * ``info``: the task's vector info plus ``u_base`` ``(num_envs, act_dim)``, the base action
      in the returned observation (the same keys at every step and at reset).
    * ``get_attr``, ``call`` and ``set_attr``: as the task's native vector env, with the
      hybrid's ``observation_space``, ``action_space``, ``task``, ``authority``, ``side`` and
      ``cols``.
    """

    def __init__(self, task: str, num_envs: int, scenario: str | None = None,
                 authority: float = 0.2, integrate: str = "own", side: str = "both",
                 base: str = "smc",
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 **env_overrides: Any) -> None:
        check_residual(task, authority, integrate, side)
        check_env_keywords(f"{type(self).__name__}.__init__", task, scenario, env_overrides,
                           ("num_envs", *RESIDUAL_KEYWORDS, "autoreset_mode"))
        self._open(task, num_envs, scenario, autoreset_mode, env_overrides)
        self.authority, self.side = float(authority), side
        self.cols = side_columns(task, side)
        self.ctrl = base_controller(task, self.nominal, num_envs, base, integrate)
        act_dim = self.venv.single_action_space.shape[0]
        self._spaces(_augmented_space(self.venv.single_observation_space, act_dim),
                     spaces.Box(-1.0, 1.0, (_residual_dim(act_dim, self.cols),), np.float32))
        self._a_base = np.zeros((num_envs, act_dim))

    def reset(self, *, seed=None, options=None):
        obs, info = self._reset_all(seed, options)
        self.ctrl.reset()
        self._a_base = self.ctrl.act(obs)
        _put_u_base(info, self._a_base)
        return augment(obs, self._a_base), info

    def step(self, actions):
        res = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)
        if not np.all(np.isfinite(res)):
            raise ValueError("residual actions must be finite")
        applied = hybrid_action(self._a_base, res, self.authority, self.cols)
        obs, reward, terminated, truncated, info = self.venv.step(
            applied.astype(np.float32).reshape(self.venv.action_space.shape))
        done = np.asarray(terminated) | np.asarray(truncated)
        if self.autoreset_mode is AutoresetMode.SAME_STEP and done.any():
            final = np.array(obs, dtype=np.float32, copy=True)
            for i in np.flatnonzero(done):
                final[i] = info["final_obs"][i]
            # a copy acts on the last observations, so the live controller's state is intact
            a_final = copy.deepcopy(self.ctrl).act(final)
            out = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):
                out[i] = augment(final[i], a_final[i])
            info["final_obs"] = out
            _put_u_base(info["final_info"], a_final, done)
            self.ctrl.reset(done)
        elif self._restarting.any():
            # next-step: these sub-envs ignored the action and started a new episode
            self.ctrl.reset(self._restarting)
        if self.autoreset_mode is AutoresetMode.NEXT_STEP:
            self._restarting = done
        self._a_base = self.ctrl.act(obs)
        _put_u_base(info, self._a_base)
        return augment(obs, self._a_base), reward, terminated, truncated, info

    def _own_attrs(self) -> dict[str, Any]:
        return {"authority": self.authority, "side": self.side, "cols": self.cols}


def _put_u_base(info: dict[str, Any], a_base: np.ndarray, rows: np.ndarray | None = None) -> None:
    """``info["u_base"]`` (float64, ``(num_envs, act_dim)``) as ``SyncVectorEnv`` batches the
    single hybrid's: every row, or ``rows`` only (zeros and unset mask elsewhere)."""
    if rows is None:
        info["u_base"] = np.array(a_base, dtype=np.float64, copy=True)
        info["_u_base"] = np.ones(len(a_base), dtype=np.bool_)
    else:
        u = np.zeros_like(a_base, dtype=np.float64)
        u[rows] = a_base[rows]
        info["u_base"], info["_u_base"] = u, np.asarray(rows, dtype=np.bool_).copy()


class HybridController:
    """Batched controller ``sat(base(o) + authority * policy(o, base(o)))`` for evaluation.

    ``policy`` maps augmented observations ``(num_envs, obs_dim + act_dim)`` to residual
    actions; a policy that returns zeros gives the base controller exactly.
    """

    def __init__(self, base: Controller, policy: Any, authority: float,
                 side: str = "both") -> None:
        self.base, self.policy = base, policy
        self.authority, self.side = float(authority), side
        self.task, self.num_envs = base.task, base.num_envs
        self.cols = side_columns(self.task, side)

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.base.reset(mask)
        if hasattr(self.policy, "reset"):
            self.policy.reset(mask)

    def act(self, obs: np.ndarray) -> np.ndarray:
        a_base = self.base.act(obs)
        res = self.policy.act(augment(obs, a_base))
        return hybrid_action(a_base, res, self.authority, self.cols)

    def diagnostics(self) -> dict[str, np.ndarray]:
        return self.base.diagnostics()


def contact_residual_env(**kwargs: Any) -> ResidualEnv:
    return ResidualEnv("contact", **kwargs)


def bilateral_residual_env(**kwargs: Any) -> ResidualEnv:
    return ResidualEnv("bilateral", **kwargs)


def contact_residual_vector_env(num_envs: int, **kwargs: Any) -> ResidualVectorEnv:
    return ResidualVectorEnv("contact", num_envs, **kwargs)


def bilateral_residual_vector_env(num_envs: int, **kwargs: Any) -> ResidualVectorEnv:
    return ResidualVectorEnv("bilateral", num_envs, **kwargs)
