"""The compiled core of every task's physics, and the batched simulator that runs it.

A task's physics module (``smc_gym.<task>.physics``) holds its model and two ``@njit`` kernels
with one signature for every task::

    reset(P, idx, state, k, key, buf, prev_action, control_dt, sig, obs)
    step(P, action, state, k, key, buf, prev_action, control_dt, n_sub, sig, obs, reward,
         failure)

``step`` advances every env of the batch by one control interval (``n_sub`` substeps with the
action held) and writes the true signals ``sig``, the observation ``obs``, the ``reward`` and
the ``failure`` code; :class:`BatchSim` owns those arrays. What the tasks share lives here:

* **layouts**: the columns of the parameter matrix ``P`` and of the state are numbered by
  :func:`check_columns` from a tuple of names, so a column added to the tuple cannot be
  misnumbered;
* **noise**: :func:`gauss`, a counter-based Gaussian (splitmix64 hash of a per-episode key, the
  step and the channel, then Box-Muller). The key is drawn from the env's ``np_random`` at
  reset, so noise is a pure function of the seed and the step, and a vector env reproduces
  single envs exactly;
* **friction**: :func:`karnopp_kick`, one velocity kick with Karnopp stick/slip friction;
* **the measurement channel**: a ring buffer of ``max_delay + 1`` measurements per env,
  :func:`delayed_slot` reads it ``delay`` steps late, and :func:`fill_past` makes the time
  before t = 0 read as the first measurement;
* **observations** are bounded to +-:data:`OBS_BOUND` by :func:`bound`;
* **rewards**: each reward is ``-min(cost, step_cost_max)`` (:func:`bounded`, with
  :func:`cost_term`, a weighted Huber term: square within one scale, linear beyond), and a
  failure step pays
  ``-step_cost_max (2 max_steps - k + 1)`` (:func:`failure_reward`): the worst return the rest
  of the episode could have earned plus that of a whole episode, so ending an episode early
  never pays and failing never returns more than surviving;
* **failures** (:data:`FAILURES`). A state that turns non-finite in a step is a failure with one
  rule for every task: the state is frozen where it was last finite (the start of the step), at
  rest, and a non-finite input is reported as 0, so every signal, observation and reward of the
  failure step is finite (``f_ref = +inf``, a limit that never binds, stays the one documented
  exception).
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType
from typing import Any, ClassVar

import numpy as np
from numba import njit

from smc_gym.params_base import check_batch_member

#: Scaled observations are clipped to +-OBS_BOUND (reached only by a diverging episode).
OBS_BOUND = 100.0

#: Failure codes written by the kernels (index into this tuple; 0 = none).
FAILURES = ("", "non-finite state", "left the workspace |x| > x_limit",
            "over-speed |v| > v_limit")
NO_FAILURE, NON_FINITE, LEFT_WORKSPACE, OVER_SPEED = range(len(FAILURES))


def check_columns(names: Sequence[str], namespace: dict[str, Any]) -> int:
    """Number of columns of a layout, after checking that the constant named ``names[j]`` in
    ``namespace`` (a module's ``globals()``) is ``j`` for every ``j``.

    A physics module lists its columns once as a tuple of names and unpacks
    ``range(len(names))`` into constants of those names; this check, run at import, fails
    loudly if the two ever disagree, so adding a column cannot misnumber the others.
    """
    for j, name in enumerate(names):
        if namespace.get(name) != j:
            raise RuntimeError(f"column {name} is {namespace.get(name)!r}, its place in the "
                               f"layout is {j}")
    if len(set(names)) != len(names):
        raise RuntimeError(f"duplicate column names in {names}")
    return len(names)


# --- observations, noise, friction, channel ---------------------------------------------------

@njit(cache=True)
def bound(y):
    return min(OBS_BOUND, max(-OBS_BOUND, y))


@njit(cache=True)
def _splitmix64(z):
    z = (z + np.uint64(0x9E3779B97F4A7C15))
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def gauss(key, step, channel):
    """Standard normal number that depends only on (key, step, channel); channel < 8."""
    base = _splitmix64(key ^ _splitmix64(np.uint64(step) * np.uint64(8) + np.uint64(channel)))
    u1 = ((base >> np.uint64(11)) + np.uint64(1)) * (1.0 / 9007199254740993.0)
    u2 = (_splitmix64(base) >> np.uint64(11)) * (1.0 / 9007199254740992.0)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


@njit(cache=True)
def karnopp_kick(on, f_c, f_s, f_hump, beta, b, v, f_app, h):
    """Velocity after a kick of ``h = dt / m`` under the applied force ``f_app`` with Karnopp
    stick/slip friction (``on`` = 0: no friction).

    At rest the mass sticks while ``|f_app| <= f_s`` (friction balances the applied force) and
    breaks away with friction at the static level ``f_s``. Sliding, friction is the Stribeck
    curve ``f_c + f_hump exp(-beta |v|)`` against the motion plus viscous ``b v``; ``f_hump = 0``
    is plain Coulomb friction (and skips the exponential, which is then exactly 0 times it). A
    kick that would reverse the motion ends at rest, so the stick test decides the next one.
    """
    if on == 0.0:
        return v + f_app * h
    if v == 0.0:
        if abs(f_app) <= f_s:
            return 0.0
        return (f_app - np.sign(f_app) * f_s) * h
    if v > 0.0:
        f_slide = f_c if f_hump == 0.0 else f_c + f_hump * np.exp(-beta * v)
        f_fric = f_slide + b * v
    else:
        f_slide = f_c if f_hump == 0.0 else f_c + f_hump * np.exp(beta * v)
        f_fric = -f_slide + b * v
    v_new = v + (f_app - f_fric) * h
    if v_new * v < 0.0:
        return 0.0
    return v_new


@njit(cache=True)
def delayed_slot(k, delay, depth):
    """Ring-buffer slot of the measurement taken ``delay`` steps before step ``k`` (step 0 for
    the steps before t = 0, whose slots :func:`fill_past` sets to the first measurement)."""
    d = int(delay)
    if d > k:
        d = k
    return (k - d) % depth


@njit(cache=True)
def fill_past(buf, i):
    """The past before t = 0 reads as the first measurement: copy slot 0 of env ``i`` to all."""
    for s in range(1, buf.shape[1]):
        for c in range(buf.shape[2]):
            buf[i, s, c] = buf[i, 0, c]


# --- rewards ----------------------------------------------------------------------------------

@njit(cache=True)
def cost_term(w, e, scale):
    """w huber(e / scale): (e/scale)^2 within one scale, 2 |e|/scale - 1 beyond; 0 for w = 0.

    The square rewards precision where good controllers are (a fraction of a scale); beyond one
    scale the cost grows linearly, so a policy far from its target still sees how far it is
    instead of sitting at the bound (a squared 30 cm error at a 1 cm scale is 900, far above
    any useful bound, and the gradient towards the reference would be lost). The two pieces
    meet with equal value and slope at one scale.
    """
    if w == 0.0:
        return 0.0
    q = abs(e) / scale
    return w * (q * q if q <= 1.0 else 2.0 * q - 1.0)


@njit(cache=True)
def bounded(j, cap):
    """min(j, cap), with a NaN cost (unreachable from validated parameters) counted as cap."""
    return j if j < cap else cap


@njit(cache=True)
def failure_reward(cap, max_steps, k):
    """-cap (2 N - k + 1) for a failure at step ``k`` (the counter after the step) of an episode
    of N = ``max_steps`` steps: this step and every step the episode still had, each at the
    worst bounded cost, plus one whole episode of them.

    The first part makes ending earlier never pay (failing at k instead of k' > k saves at most
    cap (k' - k) of step costs and pays exactly that much more); the second makes failing never
    return more than surviving, since a surviving episode returns at least -cap N and a failed
    one at most -cap (N + 1). ``smc_gym.metrics.failure_cost`` is its mirror in the cost."""
    return -cap * (2.0 * max_steps - min(k, max_steps) + 1.0)


@njit(cache=True)
def finite_or_zero(u):
    return u if np.isfinite(u) else 0.0


# --- the batched simulator --------------------------------------------------------------------

class BatchSim:
    """State and buffers of ``num_envs`` envs of one task that share ``control_dt`` and
    ``sim_dt``, stepped by the task's compiled kernels in one call for all of them.

    Shared by the single Gymnasium env (``num_envs == 1``), the PettingZoo env and the native
    vector env. It owns no randomness: parameters and noise keys are handed to :meth:`reset` by
    the env, which draws them from its ``np_random``. A task subclass names its physics module
    (with ``N_PARAMS``, ``N_STATE``, ``N_MEAS``, ``N_SIGNALS``, ``OBS_DIM``, ``ACT_DIM``,
    ``N_REWARDS`` and ``pack_params``) and its two kernels; the reset kernel sets the whole
    start state from the packed parameters.
    """

    physics: ClassVar[ModuleType]
    reset_kernel: ClassVar[Any]
    step_kernel: ClassVar[Any]

    def __init__(self, num_envs: int, control_dt: float, n_substeps: int, max_delay: int) -> None:
        ph = self.physics
        self.num_envs = num_envs
        self.control_dt = float(control_dt)
        self.n_substeps = int(n_substeps)
        self.max_delay = int(max_delay)
        per_env = (num_envs,) if ph.ACT_DIM == 1 else (num_envs, ph.ACT_DIM)
        self.P = np.zeros((num_envs, ph.N_PARAMS))
        self.state = np.zeros((num_envs, ph.N_STATE))
        self.k = np.zeros(num_envs, dtype=np.int64)
        self.key = np.zeros(num_envs, dtype=np.uint64)
        self.buf = np.zeros((num_envs, self.max_delay + 1, ph.N_MEAS))
        self.prev_action = np.zeros(per_env)
        self.sig = np.zeros((num_envs, ph.N_SIGNALS))
        self.obs = np.zeros((num_envs, ph.OBS_DIM), dtype=np.float32)
        self.reward = np.zeros((num_envs,) if ph.N_REWARDS == 1 else (num_envs, ph.N_REWARDS))
        self.failure = np.zeros(num_envs, dtype=np.int64)

    def reset(self, idx: np.ndarray, params: Sequence[Any], keys: np.ndarray) -> None:
        """Start new episodes in envs ``idx`` with the given parameters and noise keys."""
        idx = np.asarray(idx, dtype=np.int64)
        pack = self.physics.pack_params
        for j, i in enumerate(idx):
            p = params[j]
            check_batch_member(p, self.control_dt, self.n_substeps, self.max_delay)
            self.P[i] = pack(p)
        self.key[idx] = keys
        self.failure[idx] = 0
        self.reward[idx] = 0.0
        self.reset_kernel(self.P, idx, self.state, self.k, self.key, self.buf, self.prev_action,
                          self.control_dt, self.sig, self.obs)

    @classmethod
    def concatenate(cls, sims: Sequence[BatchSim]) -> BatchSim:
        """One simulator holding copies of the envs of ``sims`` (in order), as they are now.

        ``sims`` must be of one task and share ``control_dt`` and ``n_substeps``; the channel
        buffer takes the deepest ``max_delay``. Every row evolves as it would in its own
        simulator, bit for bit: rows never interact, and a deeper ring buffer reads the same
        measurements (a slot is read at most ``delay < depth`` steps after it was written).
        Only right after a reset (every slot of a row holding its first measurement, as
        :func:`fill_past` leaves it) can a row move to a deeper buffer; this is checked.
        """
        if not sims:
            raise ValueError("concatenate needs at least one simulator")
        first = sims[0]
        for s in sims:
            if type(s) is not type(first):
                raise ValueError(f"simulators of one task only, got {type(first).__name__} "
                                 f"and {type(s).__name__}")
            if (s.control_dt, s.n_substeps) != (first.control_dt, first.n_substeps):
                raise ValueError("simulators to concatenate must share control_dt and "
                                 f"n_substeps, got {(first.control_dt, first.n_substeps)} and "
                                 f"{(s.control_dt, s.n_substeps)}")
        max_delay = max(s.max_delay for s in sims)
        out = type(first)(sum(s.num_envs for s in sims), first.control_dt, first.n_substeps,
                          max_delay)
        rows = 0
        for s in sims:
            r = slice(rows, rows + s.num_envs)
            for name in ("P", "state", "k", "key", "prev_action", "sig", "obs", "reward",
                         "failure"):
                getattr(out, name)[r] = getattr(s, name)
            if s.max_delay == max_delay:
                out.buf[r] = s.buf
            else:
                if (s.k != 0).any() or not (s.buf == s.buf[:, :1]).all():
                    raise ValueError("a simulator with a shallower channel buffer can join a "
                                     "deeper one only right after a reset")
                out.buf[r] = s.buf[:, :1]
            rows += s.num_envs
        return out

    def step(self, action: np.ndarray, rows: int | None = None) -> None:
        """Advance all envs by one control interval; ``action`` in [-1, 1], shape ``(num_envs,)``
        for one actuator, ``(num_envs, ACT_DIM)`` for more. ``rows = n``: only the first ``n``
        envs (``action`` then has ``n`` rows); the others stay as they are."""
        if rows is None or rows == self.num_envs:
            self.step_kernel(self.P, action, self.state, self.k, self.key, self.buf,
                             self.prev_action, self.control_dt, self.n_substeps, self.sig,
                             self.obs, self.reward, self.failure)
            return
        n = int(rows)
        if not 0 <= n <= self.num_envs or len(action) != n:
            raise ValueError(f"rows must be in [0, {self.num_envs}] with one action per row, got "
                             f"rows={rows!r} and {len(action)} actions")
        # leading rows of C-ordered arrays: contiguous views, the kernel's own signature
        self.step_kernel(self.P[:n], action, self.state[:n], self.k[:n], self.key[:n],
                         self.buf[:n], self.prev_action[:n], self.control_dt, self.n_substeps,
                         self.sig[:n], self.obs[:n], self.reward[:n], self.failure[:n])
