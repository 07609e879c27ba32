"""What the single Gymnasium envs of every task share: one batched simulator run with
``num_envs == 1``, scenario sampling on reset, action checking and the step contract.

A task's env subclasses :class:`SimEnv` and sets the class attributes that name its parts
(scenario registry, nominal-model class, simulator class, physics module, action size); its
class docstring documents the task.
"""

from __future__ import annotations

import dataclasses
from math import isfinite
from types import ModuleType
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from smc_gym.config import UnknownKeyError, check_choice, describe, suggest
from smc_gym.scenarios import Scenario, ScenarioRegistry

#: dtype kinds accepted as actions: signed and unsigned integers, floats
NUMERIC_KINDS = "iuf"
FINISHED = "step() called on a finished episode; call reset() first"
NOT_STARTED = "step() called before reset(); call reset() first"


def numeric_array(value: Any, what: str = "action") -> np.ndarray:
    """``value`` as a float64 array; ``ValueError`` unless it is numbers (ints or floats).

    NumPy would turn the string ``"0.5"`` or ``True`` into a float without complaint, so the
    dtype is checked before converting.
    """
    if isinstance(value, np.ndarray):
        raw = value
    else:
        try:
            raw = np.asarray(value)
        except (ValueError, TypeError):  # ragged nesting
            raise ValueError(f"{what} must be an array of numbers, got {describe(value)}") from None
    if raw.dtype.kind not in NUMERIC_KINDS:
        of = f" of dtype {raw.dtype}" if isinstance(value, np.ndarray) else ""
        raise ValueError(f"{what} must be numbers (ints or floats), got {describe(value)}{of}")
    return raw.astype(np.float64, copy=False)


def check_action(action: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Float64 copy of ``action``; ``ValueError`` naming the value if non-numeric, non-finite
    or misshaped."""
    a = numeric_array(action)
    if a.shape != shape:
        a = a.reshape(shape) if a.size == int(np.prod(shape)) else None
        if a is None:
            raise ValueError(f"action must have shape {shape}, got {np.shape(action)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action must be finite, got {np.asarray(action).tolist()}")
    return a


def action_values(action: Any, shape: tuple[int, ...]) -> tuple[list[float], bool]:
    """``action`` as a flat list of Python floats, clipped to [-1, 1], and whether it was clipped.

    ``ValueError`` naming the value if it is non-finite or misshaped. This runs on every step of
    a single env, so an array of the right shape takes a path of plain Python floats (a third
    of the time of the NumPy calls it replaces; the values are the same: float32 -> float64 is
    exact, and so is clipping).
    """
    if type(action) is np.ndarray and action.shape == shape \
            and action.dtype.kind in NUMERIC_KINDS:
        values = action.tolist()
    else:
        values = check_action(action, shape).reshape(-1).tolist()
    clipped = False
    for j, x in enumerate(values):
        if not isfinite(x):
            raise ValueError(f"action must be finite, got {np.asarray(action).tolist()}")
        if x < -1.0:
            values[j], clipped = -1.0, True
        elif x > 1.0:
            values[j], clipped = 1.0, True
    return values, clipped


def check_keywords(owner: str, overrides: dict[str, Any], scenario: Scenario,
                   named: tuple[str, ...] = ("scenario", "render_mode")) -> None:
    """``UnknownKeyError`` unless every key of ``overrides`` is a parameter field of the task.

    It is a ``TypeError`` too, as Python raises for an unexpected keyword argument (libraries
    that probe optional constructor arguments catch that), and lists what is accepted.
    """
    params = scenario.defaults
    fields = [f.name for f in dataclasses.fields(params)]
    for name in overrides:
        if name not in fields:
            raise UnknownKeyError(
                f"unknown {scenario.task} env field {name!r}{suggest(name, fields)}, an "
                f"unexpected keyword argument of {owner}(); accepted: {', '.join(named)} and "
                f"the fields of {type(params).__name__}: {', '.join(fields)}")


def check_seed(seed: Any, what: str = "seed") -> int | None:
    """``seed`` as an int (or None); ``ValueError`` unless it is None or an integer >= 0."""
    if seed is None:
        return None
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool | np.bool_) and seed >= 0:
        return int(seed)
    raise ValueError(f"{what} must be None or an integer >= 0, got {describe(seed)}")


def draw_episode(scenario: Scenario, rng: np.random.Generator,
                 overrides: dict[str, Any]) -> tuple[Any, int]:
    """Parameters and measurement-noise key of one episode, drawn from ``rng``.

    The single env and every sub-env of a native vector env draw their episodes through this
    one function, which is why sub-env ``i`` reproduces a single env with the same seed.
    """
    params = scenario.sample(rng, overrides)
    return params, int(rng.integers(0, 2**63 - 1))


class SimEnv(gym.Env):
    """Single env over a batched simulator (see the task envs for the documentation)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    #: set by each task
    scenarios: ClassVar[ScenarioRegistry]
    nominal_cls: ClassVar[type]
    sim_cls: ClassVar[type]
    physics: ClassVar[ModuleType]
    act_dim: ClassVar[int]

    def __init__(self, scenario: str, render_mode: str | None = None, **overrides: Any) -> None:
        self.scenario: Scenario = self.scenarios.get(scenario)
        check_keywords(type(self).__name__, overrides, self.scenario)
        self.overrides = dict(overrides)
        self.params = self.scenario.base(self.overrides)
        if render_mode is not None:
            check_choice("render_mode", render_mode, [*self.metadata["render_modes"], "None"])
        self.render_mode = render_mode
        self.nominal = self.nominal_cls.from_params(self.params)
        self.sim = self.sim_cls(1, self.params.control_dt, self.params.n_substeps,
                                int(self.scenario.max_of("delay_steps", self.overrides)))
        self.action_space = spaces.Box(-1.0, 1.0, (self.act_dim,), np.float32)
        self.observation_space = spaces.Box(self.physics.OBS_LOW, self.physics.OBS_HIGH,
                                            dtype=np.float32)
        self._shape = (self.act_dim,)
        self._action = np.zeros((1, self.act_dim)) if self.act_dim > 1 else np.zeros(1)
        self._zero = np.zeros(1, dtype=np.int64)
        self._n_clipped = 0
        self._max_steps = self.params.max_steps
        self._ended: str | None = NOT_STARTED  # why step() may not run now (None: it may)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=check_seed(seed))
        self.params, key = draw_episode(self.scenario, self.np_random, self.overrides)
        self.sim.reset(self._zero, [self.params], np.array([key], dtype=np.uint64))
        self._n_clipped = 0
        self._max_steps = self.params.max_steps
        self._ended = None
        info = self._signals()
        info.update(params=dataclasses.asdict(self.params), scenario=self.scenario.name,
                    nominal=dataclasses.asdict(self.nominal))
        return self.sim.obs[0].copy(), info

    def step(self, action):
        if self._ended is not None:
            raise ValueError(self._ended)
        a, clipped = action_values(action, self._shape)
        if clipped:
            self._n_clipped += 1
        self._action[0] = a if self.act_dim > 1 else a[0]
        self.sim.step(self._action)
        info = self._signals()
        reward = self._reward(info)
        info["clipped"] = clipped
        info["n_clipped"] = self._n_clipped
        code = int(self.sim.failure[0])
        terminated = code != 0
        if terminated:
            info["failure"] = self.physics.FAILURES[code]
        truncated = not terminated and int(self.sim.k[0]) >= self._max_steps
        if terminated or truncated:
            self._ended = FINISHED
        return self.sim.obs[0].copy(), reward, terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self.render_frame(self.sim.sig[0], self.params)

    @staticmethod
    def render_frame(sig: np.ndarray, params: Any) -> np.ndarray:
        """RGB frame of one row of signals (a task draws its own picture)."""
        raise NotImplementedError

    def _reward(self, info: dict[str, Any]) -> float:
        """The step's reward; a task may add per-agent rewards to ``info``."""
        return float(self.sim.reward[0])

    def _signals(self) -> dict[str, float]:
        return dict(zip(self.physics.SIGNALS, self.sim.sig[0].tolist()))
