"""``smc_gym/Contact1D-v0``: a 1-DOF mass tracking a reference against a moving obstacle."""

from __future__ import annotations

import dataclasses
from math import isfinite
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from smc_gym.contact import physics as ph
from smc_gym.contact.params import ContactNominal, ContactParams
from smc_gym.contact.scenarios import SCENARIOS
from smc_gym.contact.sim import ContactSim
from smc_gym.scenarios import Scenario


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


class Contact1DEnv(gym.Env):
    """Track a position reference with a 1-DOF mass that hits a moving obstacle.

    ## Description
    The plant of Sec. 3.2 (eq. 10) of Šabanović, "SMC Framework in Motion Control Systems":

        x' = v,    m(t) v' = K_t(t) u - F_dis(t) - F_fric - f_env

    with m(t) = 0.1 (1 + 0.25 cos 64.28 t) kg, K_t(t) = 0.64 (1 + 0.2 cos 128.28 t) N/unit,
    F_dis = 15 (1 + cos 4 pi t + sin 12 pi t) N, stiction/Stribeck friction (see
    :class:`~smc_gym.contact.params.ContactParams` for the reading of the paper's garbled text)
    and |u| <= 100. The mass tracks x_ref = 0.35 sin(2 pi t) m and runs into an obstacle at
    x_env = 0.15 (1 + 0.3 sin 8 pi t) m, which pushes back with
    f_env = max(0, 1000 (x - x_env) + 5 (v - v_env)) N while x > x_env. In force-limit scenarios
    the contact force should stay below f_ref = F0 (1 + 0.25 sin 10 pi t) N.

    ## Action space
    ``Box(-1, 1, (1,), float32)``; u = u_max * action, held over the control interval. Actions
    outside [-1, 1] are clipped and counted (``info["n_clipped"]``); a non-finite action raises
    ``ValueError``.

    ## Observation space
    ``Box(8,)`` float32, each entry a signal divided by its scale, measured entries clipped to
    +-100 (reached only by a diverging episode):

    | idx | name | signal | scale |
    |---|---|---|---|
    | 0 | x | measured position (noise, delay) | 0.5 m |
    | 1 | v | measured velocity (noise, delay) | 5 m/s |
    | 2 | f_env | measured contact force (noise, delay, >= 0) | 100 N |
    | 3 | x_ref | position reference | 0.5 m |
    | 4 | v_ref | velocity reference | 5 m/s |
    | 5 | f_ref | force limit, 0 where none is active | 100 N |
    | 6 | limit | 1 when a force limit is active | 1 |
    | 7 | prev_action | action of the previous step | 1 |

    ``smc_gym.contact.decode_observation`` turns an observation back into SI signals.

    ## Rewards
    Per step, with e = x_ref - x and the weights of ``ContactParams`` (all configurable):
    ``-w_track (e / track_scale)^2`` out of contact, ``-w_force (max(0, f_env - f_ref) /
    force_scale)^2`` in contact while a limit is active, ``-w_rate (a_k - a_{k-1})^2`` always,
    and ``-failure_penalty`` on a failure. Defaults: 1, 0.01 m, 1, 10 N, 0.01, 100.

    ## Starting state
    x = x0 = 0 m, v = v0 = 0 m/s at t = 0 with the scenario's parameters sampled from
    ``np_random``; they are in ``info["params"]`` of ``reset``.

    ## Episode end
    Truncated at ``time_limit`` (2 s). Terminated on a failure (non-finite state or |x| >
    ``x_limit`` = 2 m), with ``info["failure"]`` saying why.

    ## Info
    Every step: the true signals ``t, x, v, x_ref, v_ref, x_env, f_env, f_ref, u`` (SI;
    ``f_ref`` is +inf where no limit is active), ``clipped`` (this action was clipped) and
    ``n_clipped``. Reset: the same signals plus ``params`` (every field of the episode's
    ``ContactParams``), ``scenario`` and ``nominal`` (what a controller may know).

    ## Arguments
    ``gym.make("smc_gym/Contact1D-v0", scenario="nominal", **overrides)``: ``scenario`` is one of
    ``smc_gym.contact.SCENARIOS.names()``; any ``ContactParams`` field can be overridden by
    keyword, which pins it (it is then not sampled).

    ## Version history
    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, scenario: str = "nominal", render_mode: str | None = None,
                 **overrides: Any) -> None:
        self.scenario: Scenario[ContactParams] = SCENARIOS.get(scenario)
        self.overrides = dict(overrides)
        self.params: ContactParams = self.scenario.base(self.overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or "
                             f"None, got {render_mode!r}")
        self.render_mode = render_mode
        self.nominal = ContactNominal.from_params(self.params)
        self.sim = ContactSim(1, self.params.control_dt, self.params.n_substeps,
                              int(self.scenario.max_of("delay_steps", self.overrides)))
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = spaces.Box(ph.OBS_LOW, ph.OBS_HIGH, dtype=np.float32)
        self._action = np.zeros(1)
        self._zero = np.zeros(1, dtype=np.int64)
        self._n_clipped = 0
        self._max_steps = self.params.max_steps

    # -- Gymnasium API --------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.params = self.scenario.sample(self.np_random, self.overrides)
        key = self.np_random.integers(0, 2**63 - 1, size=1).astype(np.uint64)
        self.sim.reset(self._zero, [self.params], key)
        self._n_clipped = 0
        self._max_steps = self.params.max_steps
        info = self._signals()
        info.update(params=dataclasses.asdict(self.params), scenario=self.scenario.name,
                    nominal=dataclasses.asdict(self.nominal))
        return self.sim.obs[0].copy(), info

    def step(self, action):
        (a,), clipped = action_values(action, (1,))
        if clipped:
            self._n_clipped += 1
        self._action[0] = a
        self.sim.step(self._action)
        info = self._signals()
        info["clipped"] = clipped
        info["n_clipped"] = self._n_clipped
        code = int(self.sim.failure[0])
        terminated = code != 0
        if terminated:
            info["failure"] = ph.FAILURES[code]
        truncated = not terminated and int(self.sim.k[0]) >= self._max_steps
        return self.sim.obs[0].copy(), float(self.sim.reward[0]), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return render_frame(self.sim.sig[0])

    # -- helpers --------------------------------------------------------------------------------
    def _signals(self) -> dict[str, float]:
        row = self.sim.sig[0].tolist()
        return dict(zip(ph.SIGNALS, row))


def render_frame(sig: np.ndarray, width: int = 400, height: int = 120) -> np.ndarray:
    """RGB frame: the mass (blue), the obstacle (grey) and the reference (green tick)."""
    img = np.full((height, width, 3), 255, dtype=np.uint8)
    lo, hi = -0.5, 0.5

    def col(pos: float) -> int:
        return int(np.clip((pos - lo) / (hi - lo) * (width - 1), 0, width - 1))

    img[height // 2 + 20:height // 2 + 22, :] = 0  # ground
    img[20:height // 2 + 20, col(sig[ph.S_XENV]):] = (170, 170, 170)
    c = col(sig[ph.S_X])
    img[height // 2 - 10:height // 2 + 20, max(0, c - 8):c + 1] = (40, 90, 200)
    r = col(sig[ph.S_XREF])
    img[height // 2 + 22:height // 2 + 34, max(0, r - 1):r + 2] = (30, 160, 60)
    return img
