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

from smc_gym.scenarios import Scenario, ScenarioRegistry


def check_action(action: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Float64 copy of ``action``; ``ValueError`` naming the value if non-finite or misshaped."""
    a = np.asarray(action, dtype=np.float64)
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
    if type(action) is np.ndarray and action.shape == shape:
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
        self.overrides = dict(overrides)
        self.params = self.scenario.base(self.overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or "
                             f"None, got {render_mode!r}")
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

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.params, key = draw_episode(self.scenario, self.np_random, self.overrides)
        self.sim.reset(self._zero, [self.params], np.array([key], dtype=np.uint64))
        self._n_clipped = 0
        self._max_steps = self.params.max_steps
        info = self._signals()
        info.update(params=dataclasses.asdict(self.params), scenario=self.scenario.name,
                    nominal=dataclasses.asdict(self.nominal))
        return self.sim.obs[0].copy(), info

    def step(self, action):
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
