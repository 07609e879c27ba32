"""What the single Gymnasium envs of every task share: one batched simulator run with
``num_envs == 1``, scenario sampling on reset, action checking and the step contract.

A task's env subclasses :class:`SimEnv` and sets the class attributes that name its parts
(scenario registry, nominal-model class, simulator class, physics module, action size); its
class docstring documents the task.
"""

from __future__ import annotations

import dataclasses
import time
from math import isfinite
from types import ModuleType
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from smc_gym.config import check_choice, describe, unexpected_keyword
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

    ``owner`` is the callable as Python names it in its own message (``Contact1DEnv.__init__``);
    ``named`` are its other keyword arguments. The error is a ``TypeError`` worded as Python's
    (:func:`smc_gym.config.unexpected_keyword`), then the closest name and what is accepted.
    """
    params = scenario.defaults
    fields = [f.name for f in dataclasses.fields(params)]
    for name in overrides:
        if name not in fields:
            raise unexpected_keyword(
                owner, name, [*named, *fields],
                f"{', '.join(named)} and the fields of {type(params).__name__}: "
                f"{', '.join(fields)}")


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
    """Single env over a batched simulator (see the task envs for the documentation).

    ``info`` has the same keys at every step and at reset (:meth:`info_keys`), each a Python
    ``float``, ``int`` or ``bool``: the true signals, the task's agent rewards, ``clipped``,
    ``n_clipped`` and ``failure`` (a code, 0 = none; names in :attr:`failures`). A reset reports
    the new episode's signals with ``clipped`` False, ``n_clipped``, ``failure`` and the rewards
    0. The episode's parameters, scenario and nominal model are the attributes ``params``,
    ``scenario`` and ``nominal``.

    ``render_mode="human"`` draws the picture of :meth:`render_frame` in a matplotlib window:
    at reset and then every ``1 / render_fps`` s of episode time during ``step``, paced to real
    time while a window is on screen. Without a display (the Agg backend) the frame is drawn into
    the figure ``window`` only. ``close()`` closes the window.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}

    #: set by each task
    scenarios: ClassVar[ScenarioRegistry]
    nominal_cls: ClassVar[type]
    sim_cls: ClassVar[type]
    physics: ClassVar[ModuleType]
    act_dim: ClassVar[int]
    #: names of the failure codes of ``info["failure"]`` (index = code, 0 = none: ``""``)
    failures: ClassVar[tuple[str, ...]]
    #: column of ``sim.reward`` that is the Gymnasium reward (None: ``sim.reward`` is 1-D)
    reward_column: ClassVar[int | None] = None
    #: further columns of ``sim.reward`` reported in ``info``, as ``(key, column)`` pairs
    reward_keys: ClassVar[tuple[tuple[str, int], ...]] = ()

    def __init__(self, scenario: str, render_mode: str | None = None, **overrides: Any) -> None:
        self.scenario: Scenario = self.scenarios.get(scenario)
        check_keywords(f"{type(self).__name__}.__init__", overrides, self.scenario)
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
        #: the matplotlib figure of ``render_mode="human"`` (opened by the first frame)
        self.window: Any = None
        self._image: Any = None
        self._shown_at = 0.0
        fps = float(self.metadata["render_fps"])
        self._steps_per_frame = max(1, round(1.0 / (fps * self.params.control_dt)))

    @classmethod
    def info_keys(cls) -> tuple[str, ...]:
        """The keys of ``info``, the same at every step and at reset."""
        return (*cls.physics.SIGNALS, *(key for key, _ in cls.reward_keys), "clipped",
                "n_clipped", "failure")

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=check_seed(seed))
        self.params, key = draw_episode(self.scenario, self.np_random, self.overrides)
        self.sim.reset(self._zero, [self.params], np.array([key], dtype=np.uint64))
        self._n_clipped = 0
        self._max_steps = self.params.max_steps
        self._ended = None
        if self.render_mode == "human":
            self.render()
        return self.sim.obs[0].copy(), self._info(False, int(self.sim.failure[0]),
                                                  self.sim.reward[0].tolist())

    def step(self, action):
        if self._ended is not None:
            raise ValueError(self._ended)
        a, clipped = action_values(action, self._shape)
        if clipped:
            self._n_clipped += 1
        self._action[0] = a if self.act_dim > 1 else a[0]
        self.sim.step(self._action)
        code = int(self.sim.failure[0])
        terminated = code != 0
        k = int(self.sim.k[0])
        truncated = not terminated and k >= self._max_steps
        if terminated or truncated:
            self._ended = FINISHED
        if self.render_mode == "human" and (k % self._steps_per_frame == 0 or terminated
                                            or truncated):
            self.render()
        rewards = self.sim.reward[0].tolist()  # a float, or a list of the reward columns
        reward = rewards if self.reward_column is None else rewards[self.reward_column]
        return self.sim.obs[0].copy(), reward, terminated, truncated, \
            self._info(clipped, code, rewards)

    def render(self):
        """The frame (``rgb_array``), or draw it in the window (``human``, returns None)."""
        if self.render_mode == "rgb_array":
            return self.render_frame(self.sim.sig[0], self.params)
        if self.render_mode == "human":
            self._show(self.render_frame(self.sim.sig[0], self.params))
        return None

    def close(self) -> None:
        if self.window is not None:
            import matplotlib.pyplot as plt

            plt.close(self.window)
            self.window = self._image = None
        super().close()

    @staticmethod
    def render_frame(sig: np.ndarray, params: Any) -> np.ndarray:
        """RGB frame of one row of signals (a task draws its own picture)."""
        raise NotImplementedError

    def _info(self, clipped: bool, failure: int, rewards: Any) -> dict[str, Any]:
        info = dict(zip(self.physics.SIGNALS, self.sim.sig[0].tolist()))
        for key, col in self.reward_keys:
            info[key] = rewards[col]
        info["clipped"] = clipped
        info["n_clipped"] = self._n_clipped
        info["failure"] = failure
        return info

    def _show(self, frame: np.ndarray) -> None:
        # pyplot is imported here: importing smc_gym or rendering rgb_array never loads it
        import matplotlib.pyplot as plt

        if self.window is None or not plt.fignum_exists(self.window.number):
            h, w = frame.shape[:2]
            self.window = plt.figure(figsize=(w / 100, h / 100), dpi=100)
            if self.window.canvas.manager is not None:
                self.window.canvas.manager.set_window_title(type(self).__name__)
            ax = self.window.add_axes((0.0, 0.0, 1.0, 1.0))
            ax.set_axis_off()
            self._image = ax.imshow(frame)
            if self.window.canvas.required_interactive_framework is not None:
                plt.show(block=False)
        else:
            self._image.set_data(frame)
        canvas = self.window.canvas
        if canvas.required_interactive_framework is None:
            canvas.draw()  # no display: the frame goes into the figure, nothing waits
            return
        canvas.draw_idle()
        # running the GUI loop shows the frame and keeps the window responsive; waiting out the
        # rest of the frame interval plays the episode at render_fps
        left = 1.0 / float(self.metadata["render_fps"]) - (time.perf_counter() - self._shown_at)
        canvas.start_event_loop(max(left, 1e-3))
        self._shown_at = time.perf_counter()
