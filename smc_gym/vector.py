"""Task-agnostic machinery of the native vector envs: seeding, autoreset, batched ``info`` and
the sub-env attribute API.

A native vector env of smc-gym holds one batched simulator (``num_envs`` rows) and steps every
row in one call of the task's compiled kernel. :class:`SimVectorEnv` implements the parts that do
not depend on the task, following the conventions of ``gymnasium.vector.SyncVectorEnv`` exactly,
so that a native vector env is a drop-in replacement for ``SyncVectorEnv`` of the single env:

* **seeding**: every sub-env has its own ``np.random.Generator``. ``reset(seed=s)`` seeds sub-env
  ``i`` with ``s + i``, ``reset(seed=[s0, s1, ...])`` with the listed seeds, and ``seed=None``
  keeps the current generators (creating unseeded ones on first use), exactly as ``reset`` of
  ``num_envs`` single envs would. An episode's parameters and noise key are drawn from the
  sub-env's generator the same way the single env draws them, so sub-env ``i`` of a vector env
  reproduces a single env seeded with the same seed, bit for bit, over any number of episodes.
* **autoreset**: ``autoreset_mode`` is ``"NextStep"`` by default (Gymnasium's default: the step
  after an episode ended resets that sub-env, ignores its action and returns reward 0 and the
  new episode's first observation and info), ``"SameStep"`` (the ending step resets it at once:
  the returned observation and info are the new episode's, the ended episode's last ones are in
  ``info["final_obs"]`` and ``info["final_info"]``, present on the steps where a sub-env ended,
  as ``SyncVectorEnv`` gives them) or ``"Disabled"`` (reset ended sub-envs with
  ``reset(options={"reset_mask": mask})``); the mode is ``metadata["autoreset_mode"]``.
* **info**: the single env's keys (``SimEnv.info_keys``, the same at every step and at reset) as
  arrays of shape ``(num_envs,)``, each with its boolean mask ``info["_key"]`` saying which
  sub-envs report it (``VectorEnv._add_info``'s layout): every sub-env on a step, the reset
  ones on a ``reset`` with a ``reset_mask``.
* **sub-env attributes**: ``get_attr(name)``, ``call(name, *args, **kwargs)`` and
  ``set_attr(name, values)`` as ``SyncVectorEnv`` answers them from its env objects
  (:class:`SubEnvAttributes`).

A task subclass names its single env (``single_env_cls``, a :class:`smc_gym.env_base.SimEnv`);
the vector env takes the spaces, nominal model, simulator class, signal names, reward columns
and episode draws from it, so the two cannot disagree.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from smc_gym.config import ConfigError, check_choice, describe, suggest
from smc_gym.env_base import (
    NOT_STARTED,
    SimEnv,
    check_keywords,
    check_seed,
    draw_episode,
    numeric_array,
)

#: Upper bound of ``num_envs`` (about 1 GB of simulator state and buffers).
MAX_NUM_ENVS = 1_000_000

Seed = int | Sequence[int | None] | None


def parse_autoreset_mode(mode: str | AutoresetMode,
                         accepted: Sequence[AutoresetMode] = tuple(AutoresetMode),
                         owner: str | None = None) -> AutoresetMode:
    """``AutoresetMode`` from the enum or its value (``"NextStep"``, ``"SameStep"``, ...);
    ``ConfigError`` unless it is one of ``accepted`` (the modes vector env ``owner`` offers)."""
    try:
        parsed = mode if isinstance(mode, AutoresetMode) else AutoresetMode(mode)
    except ValueError:
        parsed = None
    if parsed is None or parsed not in accepted:
        names = ", ".join(repr(m.value) for m in accepted)
        of = f" of {owner}" if owner else ""
        raise ConfigError(f"autoreset_mode{of} must be an AutoresetMode or one of {names}, got "
                          f"{mode!r}")
    return parsed


def per_sub_env(name: str, values: Any, num_envs: int) -> list[Any]:
    """``set_attr``'s ``values`` as one per sub-env: a list or tuple of ``num_envs`` values, or
    any other value for every sub-env (``SyncVectorEnv.set_attr``'s rule)."""
    if not isinstance(values, list | tuple):
        return [values] * num_envs
    if len(values) != num_envs:
        raise ValueError(f"set_attr({name!r}, values) needs a list or tuple of num_envs="
                         f"{num_envs} values (or one value that is not a list or tuple), got "
                         f"{len(values)} values")
    return list(values)


class SubEnvAttributes:
    """Gymnasium's ``VectorEnv.call``, ``get_attr`` and ``set_attr`` for a vector env whose
    sub-envs are rows of batched arrays, not env objects.

    They answer as ``SyncVectorEnv`` does from its env objects:

    * ``get_attr(name)``: a tuple with the attribute of each sub-env (``call(name)``);
    * ``call(name, *args, **kwargs)``: the same tuple, with each entry that is callable called
      with the arguments (``call("render")`` gives each sub-env's frame);
    * ``set_attr(name, values)``: ``values`` a list or tuple of one value per sub-env, or one
      value (not a list or tuple) for all.

    A subclass lists what a sub-env's attributes are (:meth:`_sub_env_getters`) and which of them
    can be set (:meth:`_sub_env_setters`); setting another of them is an ``AttributeError``, as
    for a read-only property. A name that is not an attribute of the sub-envs becomes one, kept
    per sub-env, as ``set_attr`` of ``SyncVectorEnv`` creates it on each env. ``get_attr`` of a
    name that is neither is an ``AttributeError`` listing the names there are.
    """

    num_envs: int

    def _sub_env_getters(self) -> dict[str, Callable[[], tuple[Any, ...]]]:
        """Attribute name -> a function giving its value in each sub-env."""
        return {}

    def _sub_env_setters(self) -> dict[str, Callable[[list[Any]], None]]:
        """Attribute name -> a function setting it from one value per sub-env."""
        return {}

    @property
    def _sub_env_user_attrs(self) -> dict[str, list[Any]]:
        return self.__dict__.setdefault("_sub_env_user_attrs_", {})

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Each sub-env's ``name``, called with the arguments where it is callable."""
        return tuple(v(*args, **kwargs) if callable(v) else v for v in self._sub_env_values(name))

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Each sub-env's attribute ``name`` (``call(name)``, as in ``SyncVectorEnv``)."""
        return self.call(name)

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of the sub-envs: one value each (list or tuple) or one for all."""
        values = per_sub_env(name, values, self.num_envs)
        setters = self._sub_env_setters()
        if name in setters:
            setters[name](values)
        elif name in self._sub_env_getters():
            raise AttributeError(
                f"attribute {name!r} of the sub-envs of {type(self).__name__} cannot be set (it "
                f"is fixed at construction or drawn at reset); settable: "
                f"{', '.join(setters) or 'none'}, or a name that is not an attribute yet")
        else:
            self._sub_env_user_attrs[name] = values

    def _sub_env_values(self, name: str) -> tuple[Any, ...]:
        user = self._sub_env_user_attrs
        if name in user:
            return tuple(user[name])
        getters = self._sub_env_getters()
        if name in getters:
            return getters[name]()
        names = [*getters, *user]
        raise AttributeError(f"the sub-envs of {type(self).__name__} have no attribute "
                             f"{name!r}{suggest(name, names)}; accepted: {', '.join(names)}")


class SimVectorEnv(SubEnvAttributes, VectorEnv):
    """Base class of the native vector envs (see the module docstring)."""

    #: the task's single env
    single_env_cls: ClassVar[type[SimEnv]]

    def __init__(self, num_envs: int, scenario: str,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, **overrides: Any) -> None:
        # The single env validates the arguments and defines the spaces and the nominal model.
        check_keywords(f"{type(self).__name__}.__init__", overrides,
                       self.single_env_cls.scenarios.get(scenario),
                       ("num_envs", "scenario", "autoreset_mode", "render_mode"))
        template = self.single_env_cls(scenario=scenario, **overrides)
        self.scenario = template.scenario
        self.overrides = dict(template.overrides)
        self.nominal = template.nominal
        self.signals = template.physics.SIGNALS
        self.failures = template.failures
        self.reward_column = template.reward_column
        self._reward_keys = template.reward_keys
        self._setup(num_envs, template.action_space, template.observation_space,
                    autoreset_mode, render_mode)
        base = template.params
        self.sim = template.sim_cls(self.num_envs, base.control_dt, base.n_substeps,
                                    template.sim.max_delay)

    # -- set-up ---------------------------------------------------------------------------------
    def _setup(self, num_envs: int, single_action_space: spaces.Box,
               single_observation_space: spaces.Box, autoreset_mode: str | AutoresetMode,
               render_mode: str | None) -> None:
        if isinstance(num_envs, bool | np.bool_) or not isinstance(num_envs, int | np.integer) \
                or not 1 <= num_envs <= MAX_NUM_ENVS:
            raise ConfigError(f"num_envs must be an integer in 1..{MAX_NUM_ENVS}, got "
                              f"{describe(num_envs)}")
        self.num_envs = int(num_envs)
        self.autoreset_mode = parse_autoreset_mode(autoreset_mode)
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        modes = self.metadata.get("render_modes", [])
        if render_mode is not None:
            check_choice("render_mode", render_mode, [*modes, "None"])
        self.render_mode = render_mode
        self.single_action_space = single_action_space
        self.single_observation_space = single_observation_space
        self.action_space = batch_space(single_action_space, self.num_envs)
        self.observation_space = batch_space(single_observation_space, self.num_envs)
        self._act_dim = int(np.prod(single_action_space.shape))
        n = self.num_envs
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._rng_seeds: list[int | None] = [None] * n
        #: parameters of the current episode of every sub-env
        self.params: list[Any] = [None] * n
        self._max_steps = np.zeros(n, dtype=np.int64)
        self._n_clipped = np.zeros(n, dtype=np.int64)
        self._pending = np.zeros(n, dtype=np.bool_)  # episode ended, not yet reset
        self._action = np.zeros((n, self._act_dim)) if self._act_dim > 1 else np.zeros(n)
        self._all = np.arange(n, dtype=np.int64)
        self._no_clip = np.zeros(n, dtype=np.bool_)
        self._float_keys = (*self.signals, *(key for key, _ in self._reward_keys))
        self._started = False

    # -- what a task provides -------------------------------------------------------------------
    def _draw(self, rng: np.random.Generator) -> tuple[Any, int]:
        """Parameters and noise key of one episode, drawn as the single env's ``reset`` does."""
        return draw_episode(self.scenario, rng, self.overrides)

    def _episode_steps(self, params: Any) -> int:
        return int(params.max_steps)

    def episode_steps(self) -> np.ndarray:
        """The number of steps of every sub-env's current episode (truncated when its step
        counter reaches it), a copy."""
        return self._max_steps.copy()

    # -- seeding --------------------------------------------------------------------------------
    @property
    def np_random(self) -> tuple[np.random.Generator, ...]:  # type: ignore[override]
        """The generators of the sub-envs (created unseeded on first access)."""
        return tuple(self._rng(i) for i in range(self.num_envs))

    @property
    def np_random_seed(self) -> tuple[int | None, ...]:  # type: ignore[override]
        """The seeds of the sub-envs' generators (as ``Env.np_random_seed``)."""
        for i in range(self.num_envs):
            self._rng(i)
        return tuple(self._rng_seeds)

    def _rng(self, i: int) -> np.random.Generator:
        if self._rngs[i] is None:
            self._rngs[i], self._rng_seeds[i] = seeding.np_random()
        return self._rngs[i]

    def _seed_list(self, seed: Seed) -> list[int | None]:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool | np.bool_):
            base = check_seed(seed)
            return [base + i for i in range(n)]
        if isinstance(seed, Sequence | np.ndarray) and not isinstance(seed, str | bytes):
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed list must have num_envs={n} entries, got {len(seeds)}")
            return [check_seed(s, f"seed[{i}]") for i, s in enumerate(seeds)]
        raise ValueError(f"seed must be None, an integer >= 0 or a list of num_envs of them, got "
                         f"{describe(seed)}")

    # -- Gymnasium API --------------------------------------------------------------------------
    def reset(self, *, seed: Seed = None, options: dict[str, Any] | None = None):
        """Reset all sub-envs, or those in ``options["reset_mask"]``; returns ``(obs, infos)``."""
        seeds = self._seed_list(seed)
        if options is not None and "reset_mask" in options:
            mask = options["reset_mask"]
            if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_
                    and mask.shape == (self.num_envs,) and mask.any()):
                raise ValueError(f"options['reset_mask'] must be a bool array of shape "
                                 f"({self.num_envs},) with at least one True, got {mask!r}")
            if not self._started and not mask.all():
                raise ValueError("the first reset must reset every sub-env (no reset_mask)")
            idx = np.flatnonzero(mask)
        else:
            idx = self._all
        for i in idx:
            if seeds[i] is not None:
                self._rngs[i], self._rng_seeds[i] = seeding.np_random(seeds[i])
        self._reset_envs(idx)
        self._started = True
        return self.sim.obs.copy(), self._infos(self._no_clip,
                                                None if len(idx) == self.num_envs else idx)

    def step(self, actions: Any):
        """Step every sub-env; returns ``(obs, rewards, terminations, truncations, infos)``."""
        if not self._started:
            raise ValueError(NOT_STARTED)
        n = self.num_envs
        a = numeric_array(actions, "actions")
        if a.shape != (n, self._act_dim):
            if a.size != n * self._act_dim:
                raise ValueError(f"actions must have shape {(n, self._act_dim)}, got "
                                 f"{np.shape(actions)}")
            a = a.reshape(n, self._act_dim)
        mode = self.autoreset_mode
        # a copy: resetting the sub-envs clears _pending, and the mask is still needed after
        resetting = self._pending.copy() if mode is AutoresetMode.NEXT_STEP else None
        if mode is AutoresetMode.DISABLED and self._pending.any():
            raise ValueError(f"sub-envs {np.flatnonzero(self._pending).tolist()} have ended: "
                             f"reset them with reset(options={{'reset_mask': mask}}) (autoreset "
                             f"disabled)")
        if resetting is not None and resetting.any():
            a = a.copy()
            a[resetting] = 0.0  # the action of a sub-env that resets this step is ignored
        if not np.isfinite(a).all():
            bad = int(np.flatnonzero(~np.isfinite(a).all(axis=1))[0])
            raise ValueError(f"action of sub-env {bad} must be finite, got {a[bad].tolist()}")
        clipped = (a < -1.0) | (a > 1.0)
        if self._act_dim == 1:
            clipped = clipped[:, 0]
            np.clip(a[:, 0], -1.0, 1.0, out=self._action)
        else:
            clipped = clipped.any(axis=1)
            np.clip(a, -1.0, 1.0, out=self._action)
        self._n_clipped += clipped
        self.sim.step(self._action)

        sim = self.sim
        terminated = sim.failure != 0
        truncated = ~terminated & (sim.k >= self._max_steps)
        rewards = (sim.reward.copy() if self.reward_column is None
                   else sim.reward[:, self.reward_column].copy())
        ended = terminated | truncated
        infos: dict[str, Any] = {}
        if mode is AutoresetMode.SAME_STEP:
            if ended.any():
                done = np.flatnonzero(ended)
                final_obs = np.full(n, None, dtype=object)
                for i in done:
                    final_obs[i] = sim.obs[i].copy()
                # the ending step's info, read before the reset overwrites it
                final_info = self._infos(clipped, done)
                infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
                infos["final_info"], infos["_final_info"] = final_info, ended.copy()
                self._reset_envs(done)
                clipped = clipped & ~ended  # the reset sub-envs report their reset info
        elif mode is AutoresetMode.NEXT_STEP:
            if resetting.any():
                self._reset_envs(np.flatnonzero(resetting))
                rewards[resetting] = 0.0
                terminated[resetting] = truncated[resetting] = False
            self._pending = terminated | truncated
        else:
            self._pending = ended
        infos.update(self._infos(clipped))
        return sim.obs.copy(), rewards, terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode != "rgb_array":
            return None
        return tuple(self._render_row(i) for i in range(self.num_envs))

    def _render_row(self, i: int) -> np.ndarray:
        return self.single_env_cls.render_frame(self.sim.sig[i], self.params[i])

    # -- sub-env attributes (SubEnvAttributes) --------------------------------------------------
    def _sub_env_getters(self) -> dict[str, Callable[[], tuple[Any, ...]]]:
        n = self.num_envs

        def shared(value: Any) -> Callable[[], tuple[Any, ...]]:
            return lambda: (value,) * n

        def frame(i: int) -> np.ndarray | None:
            return self._render_row(i) if self.render_mode == "rgb_array" else None

        return {
            # what differs between sub-envs
            "params": lambda: tuple(self.params),
            "np_random": lambda: self.np_random,
            "np_random_seed": lambda: self.np_random_seed,
            "render": lambda: tuple(functools.partial(frame, i) for i in range(n)),
            # what every sub-env shares
            "scenario": shared(self.scenario),
            "nominal": shared(self.nominal),
            "overrides": shared(self.overrides),
            "failures": shared(self.failures),
            "info_keys": shared(self.single_env_cls.info_keys),
            "render_mode": shared(self.render_mode),
            "metadata": shared(self.single_env_cls.metadata),
            "observation_space": shared(self.single_observation_space),
            "action_space": shared(self.single_action_space),
        }

    def _sub_env_setters(self) -> dict[str, Callable[[list[Any]], None]]:
        return {"np_random": self._set_generators}

    def _set_generators(self, values: list[Any]) -> None:
        for i, g in enumerate(values):
            if not isinstance(g, np.random.Generator):
                raise ValueError(f"np_random of sub-env {i} must be a numpy.random.Generator, "
                                 f"got {describe(g)}")
        for i, g in enumerate(values):
            # -1 as Env.np_random's setter records it: a generator given, not a seed
            self._rngs[i], self._rng_seeds[i] = g, -1

    # -- helpers --------------------------------------------------------------------------------
    def _reset_envs(self, idx: np.ndarray) -> None:
        params, keys = [], np.zeros(len(idx), dtype=np.uint64)
        for j, i in enumerate(idx):
            p, keys[j] = self._draw(self._rng(int(i)))
            params.append(p)
            self.params[i] = p
            self._max_steps[i] = self._episode_steps(p)
        self.sim.reset(idx, params, keys)
        self._n_clipped[idx] = 0
        self._pending[idx] = False

    def _infos(self, clipped: np.ndarray, idx: np.ndarray | None = None) -> dict[str, Any]:
        """The info keys of every sub-env, from the simulator as it is now (of sub-envs ``idx``
        only, zeros and unset masks elsewhere, if given).

        The float keys are rows of one ``(n_keys, num_envs)`` block and the masks rows of
        another: two allocations per step instead of two per key.
        """
        sim, n = self.sim, self.num_envs
        n_sig, n_float = len(self.signals), len(self._float_keys)
        if idx is None:
            values = np.empty((n_float, n))
            values[:n_sig] = sim.sig.T
            for j, (_, col) in enumerate(self._reward_keys):
                values[n_sig + j] = sim.reward[:, col]
            masks = np.ones((n_float + 3, n), dtype=np.bool_)
            clip, n_clipped, failure = clipped.copy(), self._n_clipped.copy(), sim.failure.copy()
        else:
            values = np.zeros((n_float, n))
            values[:n_sig, idx] = sim.sig[idx].T
            for j, (_, col) in enumerate(self._reward_keys):
                values[n_sig + j, idx] = sim.reward[idx, col]
            masks = np.zeros((n_float + 3, n), dtype=np.bool_)
            masks[:, idx] = True
            clip = np.zeros(n, dtype=np.bool_)
            n_clipped = np.zeros(n, dtype=np.int64)
            failure = np.zeros(n, dtype=np.int64)
            clip[idx], n_clipped[idx], failure[idx] = (clipped[idx], self._n_clipped[idx],
                                                       sim.failure[idx])
        infos: dict[str, Any] = {}
        for c, name in enumerate(self._float_keys):
            infos[name], infos[f"_{name}"] = values[c], masks[c]
        infos["clipped"], infos["_clipped"] = clip, masks[n_float]
        infos["n_clipped"], infos["_n_clipped"] = n_clipped, masks[n_float + 1]
        infos["failure"], infos["_failure"] = failure, masks[n_float + 2]
        return infos
