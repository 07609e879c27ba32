"""Task-agnostic machinery of the native vector envs: seeding, autoreset and batched ``info``.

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
* **autoreset**: next-step (the Gymnasium default), same-step (``info["final_obs"]`` and
  ``info["final_info"]`` hold the ended episode's last step) or disabled (reset sub-envs with
  ``reset(options={"reset_mask": mask})``); the mode is ``metadata["autoreset_mode"]``.
* **info**: the single env's ``info`` keys as arrays of shape ``(num_envs,)``, each with its
  boolean mask ``info["_key"]`` saying which sub-envs report it (``VectorEnv._add_info``).

A task subclass names its single env (``single_env_cls``, a :class:`smc_gym.env_base.SimEnv`);
the vector env takes the spaces, nominal model, simulator class, signal names and episode draws
from it, so the two cannot disagree.
"""

from __future__ import annotations

import dataclasses
import operator
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from smc_gym.config import ConfigError, check_choice, describe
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


def parse_autoreset_mode(mode: str | AutoresetMode) -> AutoresetMode:
    """``AutoresetMode`` from the enum or its value (``"NextStep"``, ``"SameStep"``, ...)."""
    if isinstance(mode, AutoresetMode):
        return mode
    try:
        return AutoresetMode(mode)
    except ValueError:
        accepted = ", ".join(repr(m.value) for m in AutoresetMode)
        raise ConfigError(f"autoreset_mode must be an AutoresetMode or one of {accepted}, "
                         f"got {mode!r}") from None


def put_info(infos: dict[str, Any], key: str, idx: np.ndarray, values: Sequence[Any],
             num_envs: int) -> None:
    """Write ``values`` (one per sub-env in ``idx``) into ``infos[key]`` and its ``_key`` mask.

    Same array types as ``VectorEnv._add_info``: Python ``int``/``float``/``bool`` and NumPy
    numbers give an array of that type (zeros where unset), dicts recurse, anything else an
    object array (``None`` where unset).
    """
    if len(idx) == 0:
        return
    first = values[0]
    if isinstance(first, dict):
        sub = infos.get(key, {})
        for name in first:
            put_info(sub, name, idx, [v[name] for v in values], num_envs)
        infos[key] = sub
    else:
        arr = infos.get(key)
        if arr is None:
            if type(first) in (int, float, bool) or isinstance(first, np.number):
                arr = np.zeros(num_envs, dtype=type(first))
            else:
                arr = np.full(num_envs, None, dtype=object)
        if arr.dtype == object:
            for j, i in enumerate(idx):
                arr[i] = values[j]
        else:
            arr[idx] = values
        infos[key] = arr
    mask = infos.get(f"_{key}")
    if mask is None:
        mask = np.zeros(num_envs, dtype=np.bool_)
    mask[idx] = True
    infos[f"_{key}"] = mask


class SimVectorEnv(VectorEnv):
    """Base class of the native vector envs (see the module docstring)."""

    #: the task's single env
    single_env_cls: ClassVar[type[SimEnv]]
    #: column of ``sim.reward`` that is the Gymnasium reward (None: ``sim.reward`` is 1-D)
    reward_column: int | None = None

    def __init__(self, num_envs: int, scenario: str,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, **overrides: Any) -> None:
        # The single env validates the arguments and defines the spaces and the nominal model.
        check_keywords(type(self).__name__, overrides,
                       self.single_env_cls.scenarios.get(scenario),
                       ("num_envs", "scenario", "autoreset_mode", "render_mode"))
        template = self.single_env_cls(scenario=scenario, **overrides)
        self.scenario = template.scenario
        self.overrides = dict(template.overrides)
        self.nominal = template.nominal
        self.signals = template.physics.SIGNALS
        self.failures = template.physics.FAILURES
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
        self._started = False

    # -- what a task provides -------------------------------------------------------------------
    def _draw(self, rng: np.random.Generator) -> tuple[Any, int]:
        """Parameters and noise key of one episode, drawn as the single env's ``reset`` does."""
        return draw_episode(self.scenario, rng, self.overrides)

    def _episode_steps(self, params: Any) -> int:
        return int(params.max_steps)

    def _put_step_info(self, infos: dict[str, Any], live: np.ndarray) -> None:
        """Task-specific keys of a step's ``info`` for sub-envs ``live`` (a bool mask)."""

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
        infos: dict[str, Any] = {}
        self._reset_envs(idx)
        self._started = True
        self._put_signals(infos, None if len(idx) == self.num_envs else idx)
        self._put_reset_info(infos, idx)
        return self.sim.obs.copy(), infos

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
        pending = self._pending
        resetting = pending if mode is AutoresetMode.NEXT_STEP else None
        if mode is AutoresetMode.DISABLED and pending.any():
            raise ValueError(f"sub-envs {np.flatnonzero(pending).tolist()} have ended: reset them "
                             f"with reset(options={{'reset_mask': mask}}) (autoreset disabled)")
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
        infos: dict[str, Any] = {}
        ended = terminated | truncated
        if mode is AutoresetMode.SAME_STEP and ended.any():
            done = np.flatnonzero(ended)
            final_obs = np.full(n, None, dtype=object)
            for i in done:
                final_obs[i] = sim.obs[i].copy()
            infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
            final_info: dict[str, Any] = {}
            for c, name in enumerate(self.signals):
                put_info(final_info, name, done, sim.sig[done, c].tolist(), n)
            put_info(final_info, "clipped", done, clipped[done].tolist(), n)
            put_info(final_info, "n_clipped", done, self._n_clipped[done].tolist(), n)
            self._put_step_info(final_info, ended)
            term = np.flatnonzero(terminated)
            put_info(final_info, "failure", term,
                     [self.failures[c] for c in sim.failure[term]], n)
            infos["final_info"], infos["_final_info"] = final_info, ended.copy()
            self._reset_envs(done)
            reset_now = ended
            terminated_top = np.zeros(n, dtype=np.bool_)
        elif resetting is not None and resetting.any():
            reset_now = resetting.copy()
            self._reset_envs(np.flatnonzero(reset_now))
            rewards[reset_now] = 0.0
            terminated[reset_now] = truncated[reset_now] = False
            terminated_top = terminated
            self._pending = terminated | truncated
        else:
            reset_now = None
            terminated_top = terminated
            self._pending = ended
        if mode is AutoresetMode.SAME_STEP:
            self._pending = np.zeros(n, dtype=np.bool_)

        self._put_signals(infos)
        live = np.ones(n, dtype=np.bool_) if reset_now is None else ~reset_now
        clipped_info = clipped & live
        infos["clipped"], infos["_clipped"] = clipped_info, live
        infos["n_clipped"], infos["_n_clipped"] = np.where(live, self._n_clipped, 0), live.copy()
        self._put_step_info(infos, live)
        if terminated_top.any():
            term = np.flatnonzero(terminated_top)
            put_info(infos, "failure", term, [self.failures[c] for c in sim.failure[term]], n)
        if reset_now is not None:
            self._put_reset_info(infos, np.flatnonzero(reset_now))
        return sim.obs.copy(), rewards, terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode != "rgb_array":
            return None
        return tuple(self._render_row(i) for i in range(self.num_envs))

    def _render_row(self, i: int) -> np.ndarray:
        return self.single_env_cls.render_frame(self.sim.sig[i], self.params[i])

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

    def _put_signals(self, infos: dict[str, Any], idx: np.ndarray | None = None) -> None:
        """The true signals of every sub-env (of ``idx`` only, zeros elsewhere, if given).

        Each signal is a row of one ``(n_signals, num_envs)`` block, each mask a row of another:
        two allocations per step instead of two per signal.
        """
        sig = self.sim.sig
        n = self.num_envs
        if idx is None:
            values = np.ascontiguousarray(sig.T)
            masks = np.ones((len(self.signals), n), dtype=np.bool_)
        else:
            values = np.zeros((len(self.signals), n))
            values[:, idx] = sig[idx].T
            masks = np.zeros((len(self.signals), n), dtype=np.bool_)
            masks[:, idx] = True
        for c, name in enumerate(self.signals):
            infos[name], infos[f"_{name}"] = values[c], masks[c]

    def _put_reset_info(self, infos: dict[str, Any], idx: np.ndarray) -> None:
        """``params``, ``scenario`` and ``nominal`` of sub-envs ``idx``, in ``put_info``'s layout.

        Autoresets happen on many steps, so the numeric parameter fields are built as one block
        per dtype (a field is a column of its block) and the masks as one block.
        """
        n = self.num_envs
        if not hasattr(self, "_param_groups"):
            self._param_groups = [(dtype, [(name, f"_{name}") for name in names],
                                   operator.attrgetter(*names))
                                  for dtype, names in _field_groups(self.params[int(idx[0])])]
            self._n_param_fields = sum(len(names) for _, names, _ in self._param_groups)
            self._nominal_info = dataclasses.asdict(self.nominal)
        sub: dict[str, Any] = {}
        plist = [self.params[i] for i in idx]
        # (num_envs, n_fields) blocks: the rows of the reset sub-envs are all that is written,
        # and each field is a (strided) column view
        masks = np.zeros((n, self._n_param_fields), dtype=np.bool_)
        masks[idx] = True
        col = 0
        for dtype, names, get in self._param_groups:
            values = [get(p) for p in plist]
            if len(names) == 1:  # attrgetter of one name returns the value, not a tuple
                values = [(v,) for v in values]
            if dtype is object:
                for j, (name, _) in enumerate(names):
                    put_info(sub, name, idx, [v[j] for v in values], n)
                col += len(names)
                continue
            block = np.zeros((n, len(names)), dtype=dtype)
            block[idx] = values
            for j, (name, mask_name) in enumerate(names):
                sub[name], sub[mask_name] = block[:, j], masks[:, col]
                col += 1
        infos["params"] = sub
        mask = infos.get("_params", np.zeros(n, dtype=np.bool_))
        mask[idx] = True
        infos["_params"] = mask
        scenario = np.full(n, None, dtype=object)
        scenario[idx] = self.scenario.name
        infos["scenario"], infos["_scenario"] = scenario, mask.copy()
        nominal: dict[str, Any] = {}
        for name, value in self._nominal_info.items():  # the same for every sub-env
            if type(value) in (int, float, bool):
                arr = np.zeros(n, dtype=type(value))
                arr[idx] = value
                nominal[name], nominal[f"_{name}"] = arr, mask.copy()
            else:
                put_info(nominal, name, idx, [value] * len(idx), n)
        infos["nominal"], infos["_nominal"] = nominal, mask.copy()


def _field_groups(params: Any) -> list[tuple[Any, tuple[str, ...]]]:
    """Fields of a parameter dataclass grouped by the info array dtype ``put_info`` gives them."""
    groups: dict[Any, list[str]] = {}
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if type(value) in (int, float, bool) or isinstance(value, np.number):
            dtype = np.dtype(type(value))
        else:
            dtype = object
        groups.setdefault(dtype, []).append(f.name)
    return [(d, tuple(names)) for d, names in groups.items()]
