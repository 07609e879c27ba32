"""Physics of the piezo task (paper Sec. 3.2, Figs. 4-5), batched over environments.

A PZT stack driven by a current-limited amplifier presses a load cell
(:mod:`smc_gym.piezo.params` gives every constant and its source)::

    V' = (V_cmd - V) / tau_amp,  |V'| <= i_max / C_p        (amplifier, V in [v_min, v_max])
    H  = p0 V + sum_i w_i F_{r_i}[V]                          (Prandtl-Ishlinskii hysteresis)
    z_j' = (c_creep H - z_j) / tau_j,  z = sum_j z_j           (creep, tau_j = tau_c 10^j)
    m x'' + b x' + k x = k d_eff (H + z) - f_env
    f_env = k_load (x - x_load) + b_load x'  while x > x_load (the signal: never negative)

with the play operator ``F_r[V](t) = max(V - r, min(V + r, F_r(t^-)))``. An episode starts at
rest with the amplifier at the command of action 0 held until everything settled
(:func:`start_state`). The command is ``V_cmd = v_mid + v_half * action``, the action
in [-1, 1] mapped linearly onto the amplifier's output range [v_min, v_max] and held over the
control interval.

Integration, per substep of h = sim_dt (:func:`piezo_step`):

1. the amplifier's first-order lag is exact (``V_cmd + (V - V_cmd) exp(-h / tau_amp)``) and
   its step is then limited to the slew rate times h;
2. the plays are updated at the new V: a PI operator is rate-independent, so this is exact at
   every substep end whatever the path in between;
3. the creep element is exact for H held over the substep;
4. the mechanics are linear in each contact mode (free; in contact with the load cell's
   spring-damper), so their transition over h is a matrix exponential, computed once per
   episode in :func:`pack_params` for both modes: stable for any h, whatever the 12 kHz
   resonance, and exact for an input ``k d_eff (H + z)`` that ramps linearly between its values
   at the substep's ends (the equilibrium then ramps too, and the deviation from it, shifted by
   damping / stiffness times the slope, obeys the homogeneous equation). A substep that crosses
   the load-cell surface is split at the crossing (located by linear interpolation) and
   finished in the other mode.

The stack's resonance (12 kHz unloaded, ~19 kHz against the load cell) is above both control
rates, so the substeps are there for the amplifier lag (2 kHz) and the contact switching,
not for stability. With the defaults (20 substeps of 50 us at 1 kHz control, 10 of 10 us at
10 kHz) the kernel agrees with an adaptive Runge-Kutta solution of the same ODE to a few
nanometres (``tests/test_piezo_physics.py``).

Sensing (DS1103, 16-bit ADCs): position and force are read with Gaussian noise
(:func:`smc_gym.kernel.gauss`) and quantised to their LSB; the force reading is clipped at 0;
the velocity is the backward difference of the measured positions over one control interval;
all three are delayed ``delay_steps`` control steps (:func:`smc_gym.kernel.delayed_slot`).

Scoring reuses the contact task's definition of a sample's errors
(:func:`smc_gym.metrics.contact_sample_errors`): the load cell is the obstacle, at rest at
``x_env = x_load``; ``f_ref`` the force reference, a limit (Sec. 3.2: "transitions from position
tracking to force tracking and vice versa"); ``f_star`` the force tracking would need,
``min(f_ref, k_load max(0, x_ref - x_load), f_reach)`` with ``f_reach`` the force the stack
can press at v_max (series springs, true parameters).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from smc_gym.kernel import FAILURES as FAILURES  # the env reads the failure names here
from smc_gym.kernel import (
    LEFT_WORKSPACE,
    NO_FAILURE,
    NON_FINITE,
    OBS_BOUND,
    bound,
    bounded,
    check_columns,
    cost_term,
    delayed_slot,
    failure_reward,
    fill_past,
    finite_or_zero,
    gauss,
)
from smc_gym.metrics import contact_sample_errors
from smc_gym.piezo.params import N_CREEP, N_PLAY, N_TONE, PiezoParams, hysteresis_of
from smc_gym.piezo.params import pi_operator as pi_operator  # re-exported by the package

# Columns of the per-env parameter matrix ``P`` (float64, shape (num_envs, N_PARAMS)): the
# named ones, then the N_PLAY play thresholds (from column HYST_R) and weights (HYST_W), the
# N_CREEP creep decays (CREEP_A) and the N_TONE tones of x_ref (TONE_A, TONE_W, TONE_P).
PARAMS = (
    "K", "M", "B", "D_EFF", "V_MIN", "V_MAX", "V_MID", "V_HALF", "AMP_A", "SLEW",
    "HYST_P0", "CREEP",
    "LOAD_ON", "X_LOAD", "K_LOAD", "B_LOAD", "K_SERIES",
    "PF11", "PF12", "PF21", "PF22", "PC11", "PC12", "PC21", "PC22",
    "REF_OFFSET", "F0", "F_REACH",
    "NOISE_X", "NOISE_F", "QUANT_X", "QUANT_F", "DELAY", "X_LIMIT", "MAX_STEPS",
    "W_TRACK", "TRACK_SCALE", "W_FORCE", "FORCE_SCALE", "W_RATE", "STEP_COST_MAX",
)
(K, M, B, D_EFF, V_MIN, V_MAX, V_MID, V_HALF, AMP_A, SLEW,
 HYST_P0, CREEP,
 LOAD_ON, X_LOAD, K_LOAD, B_LOAD, K_SERIES,
 PF11, PF12, PF21, PF22, PC11, PC12, PC21, PC22,
 REF_OFFSET, F0, F_REACH,
 NOISE_X, NOISE_F, QUANT_X, QUANT_F, DELAY, X_LIMIT, MAX_STEPS,
 W_TRACK, TRACK_SCALE, W_FORCE, FORCE_SCALE, W_RATE, STEP_COST_MAX) = range(len(PARAMS))
HYST_R = check_columns(PARAMS, globals())
HYST_W = HYST_R + N_PLAY
CREEP_A = HYST_W + N_PLAY       # per creep element: exp(-h / tau_j)
TONE_A = CREEP_A + N_CREEP      # per tone of x_ref: amplitude, angular frequency, phase
TONE_W = TONE_A + N_TONE
TONE_P = TONE_W + N_TONE
N_PARAMS = TONE_P + N_TONE

# Columns of the state matrix (float64, shape (num_envs, N_STATE)): position, velocity,
# amplifier output, the input k d_eff (H + z) / k = d_eff (H + z) at the current time, the last
# measured position (for the velocity estimate), then the N_PLAY play outputs and the N_CREEP
# creep elements' states (z = their sum).
STATE = ("X", "V", "VOLT", "XF", "XM_PREV")
X, V, VOLT, XF, XM_PREV = range(len(STATE))
PLAYS = check_columns(STATE, globals())
CREEPS = PLAYS + N_PLAY
N_STATE = CREEPS + N_CREEP

# Columns of the signal matrix: the true signals of ``info`` at the end of a step. ``x_env``
# is the load-cell surface, ``f_ref`` the force reference (+inf where none is active), ``u``
# the amplifier command V_cmd [V], ``v_stack`` the amplifier output (stack voltage) [V].
SIGNALS = ("t", "x", "v", "x_ref", "v_ref", "x_env", "f_env", "f_ref", "f_star", "u",
           "v_stack")
(S_T, S_X, S_V, S_XREF, S_VREF, S_XENV, S_FENV, S_FREF, S_FSTAR, S_U,
 S_VSTACK) = range(len(SIGNALS))
N_SIGNALS = len(SIGNALS)

# Measurement channels of the delay buffer: what the DS1103 reads at step k.
MEAS = ("x", "v", "f_env")
N_MEAS = len(MEAS)

# Observation layout (float32): name, scale; obs[i] = signal / scale. The names and order are
# the contact task's (``smc_gym.contact.physics.OBS_FIELDS``), at the piezo's scales, so the
# same controllers read both by name.
OBS_FIELDS = (
    ("x", 50e-6),      # measured position [m]
    ("v", 1e-3),       # velocity: backward difference of measured positions [m/s]
    ("f_env", 50.0),   # measured load-cell force [N]
    ("x_ref", 50e-6),  # position reference [m]
    ("v_ref", 1e-3),   # velocity reference [m/s]
    ("f_ref", 50.0),   # force reference [N], 0 where none is active
    ("limit", 1.0),    # 1.0 when a force reference is active, else 0.0
    ("prev_action", 1.0),  # action of the previous step, in [-1, 1]
    ("e_x", 1e-6),     # x_ref - x_meas [m]
    ("e_v", 1e-4),     # v_ref - v_meas [m/s]
    ("e_f", 5.0),      # f_ref - f_meas [N], 0 where none is active
)
OBS_DIM = len(OBS_FIELDS)
OBS_SCALE = np.array([s for _, s in OBS_FIELDS])
X_SCALE, V_SCALE, F_SCALE = OBS_SCALE[0], OBS_SCALE[1], OBS_SCALE[2]
EX_SCALE, EV_SCALE, EF_SCALE = OBS_SCALE[8], OBS_SCALE[9], OBS_SCALE[10]
OBS_LOW = np.array([-OBS_BOUND] * 6 + [0.0, -1.0] + [-OBS_BOUND] * 3, dtype=np.float32)
OBS_HIGH = np.array([OBS_BOUND] * 6 + [1.0, 1.0] + [OBS_BOUND] * 3, dtype=np.float32)

#: Actuators and rewards per env.
ACT_DIM = 1
N_REWARDS = 1


# --- the Prandtl-Ishlinskii operator (plain NumPy; pi_operator is in params) ---------------------

def pi_inverse(p0: float, r: np.ndarray, w: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The inverse of a PI operator, again a PI operator (Kuhnen's closed form).

    With ``a = (p0, w_1, ..., w_n)`` at thresholds ``(0, r_1, ..., r_n)`` and partial sums
    ``A_j = a_0 + ... + a_j`` (all > 0), the inverse has thresholds ``r'_j = sum_{i<=j} a_i (r_j
    - r_i)``, weights ``a'_0 = 1 / a_0`` and ``a'_j = -a_j / (A_j A_{j-1})``. Both operators
    start from the virgin state (plays at 0), where ``H^-1[H[V]] = V`` holds exactly.
    """
    a = np.concatenate(([p0], np.asarray(w, dtype=np.float64)))
    rr = np.concatenate(([0.0], np.asarray(r, dtype=np.float64)))
    A = np.cumsum(a)
    if not (A > 0).all():
        raise ValueError("PI operator not invertible: a partial sum of its weights is <= 0")
    r_inv = np.array([np.sum(a[:j + 1] * (rr[j] - rr[:j + 1])) for j in range(1, len(a))])
    w_inv = -a[1:] / (A[1:] * A[:-1])
    return 1.0 / a[0], r_inv, w_inv


def pi_apply(p0: float, r: np.ndarray, w: np.ndarray, u: np.ndarray,
             y0: np.ndarray | None = None) -> np.ndarray:
    """The PI operator applied to the input sequence ``u`` (plays from ``y0``, default the
    virgin state 0): ``p0 u_k + sum_i w_i y_i(k)``, ``y_i(k) = max(u_k - r_i, min(u_k + r_i,
    y_i(k-1)))``."""
    r, w = np.asarray(r, dtype=np.float64), np.asarray(w, dtype=np.float64)
    y = np.zeros_like(r) if y0 is None else np.array(y0, dtype=np.float64)
    out = np.empty(len(u))
    for k, uk in enumerate(np.asarray(u, dtype=np.float64)):
        y = np.maximum(uk - r, np.minimum(uk + r, y))
        out[k] = p0 * uk + float(np.dot(w, y))
    return out


# --- per-episode constants ------------------------------------------------------------------------

def mechanics_matrices(k: float, m: float, b: float, k_load: float, b_load: float, h: float
                       ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Transition matrices over h of (x - x_eq, v), free and in contact (module docstring)."""
    return transition(k / m, b / m, h), transition((k + k_load) / m, (b + b_load) / m, h)


def pack_params(params: PiezoParams) -> np.ndarray:
    """One row of ``P`` from a parameter set: true values (scales applied), per-episode
    constants of the integrator, the PI operator's thresholds and weights."""
    p = params
    row = np.zeros(N_PARAMS)
    h = p.control_dt / p.n_substeps  # the kernel's substep, to the bit
    k = p.stiffness * p.stiffness_scale
    m = p.mass
    b = 2.0 * p.zeta * math.sqrt(p.stiffness * m)
    row[K], row[M], row[B], row[D_EFF] = k, m, b, p.d_eff * p.gain_scale
    row[V_MIN], row[V_MAX], row[V_MID], row[V_HALF] = p.v_min, p.v_max, p.v_mid, p.v_half
    row[AMP_A] = math.exp(-h * 2.0 * math.pi * p.amp_bw)
    row[SLEW] = p.i_max / p.capacitance * h
    p0, r, w = hysteresis_of(p)
    row[HYST_P0] = p0
    row[HYST_R:HYST_R + N_PLAY] = r
    row[HYST_W:HYST_W + N_PLAY] = w
    row[CREEP] = p.creep
    for j in range(N_CREEP):
        row[CREEP_A + j] = math.exp(-h / (p.creep_tau * 10.0 ** j))
    row[LOAD_ON] = 1.0 if p.load_cell else 0.0
    row[X_LOAD], row[K_LOAD], row[B_LOAD] = p.x_load, p.k_load, p.b_load
    row[K_SERIES] = k * p.k_load / (k + p.k_load)
    free, contact = mechanics_matrices(k, m, b, p.k_load, p.b_load, h)
    row[PF11], row[PF12], row[PF21], row[PF22] = free
    row[PC11], row[PC12], row[PC21], row[PC22] = contact
    row[REF_OFFSET] = p.ref_offset
    for j, (amp, w, ph) in enumerate(p.tones):
        row[TONE_A + j], row[TONE_W + j], row[TONE_P + j] = amp, w, ph
    row[F0] = p.force_limit
    row[F_REACH] = row[K_SERIES] * max(0.0, row[D_EFF] * p.v_max - p.x_load)
    row[NOISE_X], row[NOISE_F], row[QUANT_X], row[QUANT_F] = (
        p.noise_x, p.noise_f, p.quant_x, p.quant_f)
    row[DELAY], row[X_LIMIT], row[MAX_STEPS] = p.delay_steps, p.x_limit, p.max_steps
    row[W_TRACK], row[TRACK_SCALE] = p.w_track, p.track_scale
    row[W_FORCE], row[FORCE_SCALE] = p.w_force, p.force_scale
    row[W_RATE], row[STEP_COST_MAX] = p.w_rate, p.step_cost_max
    return row


# --- the model (scalar, compiled) --------------------------------------------------------------

@njit(cache=True)
def load_force(P, x, v):
    """f_env = k_load (x - x_load) + b_load v while x > x_load, never negative (no pulling)."""
    if P[LOAD_ON] == 0.0 or x <= P[X_LOAD]:
        return 0.0
    return max(0.0, P[K_LOAD] * (x - P[X_LOAD]) + P[B_LOAD] * v)


@njit(cache=True)
def reference(P, t):
    """x_ref = offset + sum_k A_k cos(w_k t + phase_k) and its derivative."""
    x, v = P[REF_OFFSET], 0.0
    for j in range(N_TONE):
        th = P[TONE_W + j] * t + P[TONE_P + j]
        x += P[TONE_A + j] * np.cos(th)
        v -= P[TONE_A + j] * P[TONE_W + j] * np.sin(th)
    return x, v


@njit(cache=True)
def force_limit(P):
    """The force reference F_r; +inf (a limit that never binds) when F0 == 0."""
    return P[F0] if P[F0] > 0.0 else np.inf


@njit(cache=True)
def plays_update(P, state, i, volt):
    """Update the plays of env ``i`` to the input ``volt``; returns H = p0 V + sum w_i y_i."""
    h = P[HYST_P0] * volt
    for j in range(N_PLAY):
        r = P[HYST_R + j]
        y = state[i, PLAYS + j]
        lo = volt - r
        hi = volt + r
        if y < lo:
            y = lo
        elif y > hi:
            y = hi
        state[i, PLAYS + j] = y
        h += P[HYST_W + j] * y
    return h


@njit(cache=True)
def creep_update(P, state, i, hyst):
    """Advance the creep elements of env ``i`` over one substep with H held (exact), returning
    z = their sum: z_j' = (c_creep H - z_j) / tau_j."""
    z = 0.0
    for j in range(N_CREEP):
        target = P[CREEP] * hyst
        zj = target + (state[i, CREEPS + j] - target) * P[CREEP_A + j]
        state[i, CREEPS + j] = zj
        z += zj
    return z


@njit(cache=True)
def _mechanics(P, touching, x, v, xin0, xin1, dt, f11, f12, f21, f22):
    """(x, v) after ``dt`` in one contact mode, exactly, with the input ``d_eff (H + z)``
    ramping linearly from ``xin0`` to ``xin1`` and ``f`` the mode's transition matrix over dt.

    The equilibrium x_eq(t) (the input, or its series combination with the load cell) ramps
    with slope s; e = x - x_eq(t) + (b / k) s and its derivative then obey the homogeneous
    equation, whose solution over dt is the transition matrix."""
    if touching:
        k_tot = P[K] + P[K_LOAD]
        g = P[K] / k_tot
        x0 = g * xin0 + (1.0 - g) * P[X_LOAD]
        x1 = g * xin1 + (1.0 - g) * P[X_LOAD]
        lag = (P[B] + P[B_LOAD]) / k_tot
    else:
        x0, x1, lag = xin0, xin1, P[B] / P[K]
    sl = (x1 - x0) / dt
    off = lag * sl
    e, de = x - x0 + off, v - sl
    return x1 - off + f11 * e + f12 * de, sl + f21 * e + f22 * de


@njit(cache=True)
def transition(w2, c, dt):
    """exp(A dt) of A = [[0, 1], [-w2, -c]] (w2 = k / m > 0, c = b / m >= 0) in closed form,
    ``exp(-c dt / 2) [cos(wd dt) I + sin(wd dt) / wd (A + c / 2 I)]`` with wd^2 = w2 - c^2 / 4,
    cosh and sinh when overdamped (written as sums of exponentials that cannot overflow)."""
    disc = 0.25 * c * c - w2
    if disc < 0.0:
        wd = np.sqrt(-disc)
        e = np.exp(-0.5 * c * dt)
        ec, es = e * np.cos(wd * dt), e * np.sin(wd * dt) / wd
    elif disc > 0.0:
        sd = np.sqrt(disc)
        slow = np.exp((sd - 0.5 * c) * dt)   # sd < c / 2: both exponents are negative
        fast = np.exp((-sd - 0.5 * c) * dt)
        ec, es = 0.5 * (slow + fast), 0.5 * (slow - fast) / sd
    else:
        e = np.exp(-0.5 * c * dt)
        ec, es = e, e * dt
    return (ec + 0.5 * c * es, es, -w2 * es, ec - 0.5 * c * es)


@njit(cache=True)
def _transition(P, touching, dt):
    """The transition matrix of one contact mode over ``dt``, for the split substeps at a
    contact change."""
    if touching:
        return transition((P[K] + P[K_LOAD]) / P[M], (P[B] + P[B_LOAD]) / P[M], dt)
    return transition(P[K] / P[M], P[B] / P[M], dt)


@njit(cache=True)
def quantise(y, q):
    return q * np.round(y / q) if q > 0.0 else y


# --- signals, measurement, observation ---------------------------------------------------------

@njit(cache=True)
def _signals(P, i, t, state, u, sig):
    x, v = state[i, X], state[i, V]
    xr, vr = reference(P, t)
    f_ref = force_limit(P)
    sig[i, S_T] = t
    sig[i, S_X] = x
    sig[i, S_V] = v
    sig[i, S_XREF] = xr
    sig[i, S_VREF] = vr
    sig[i, S_XENV] = P[X_LOAD]
    sig[i, S_FENV] = load_force(P, x, v)
    sig[i, S_FREF] = f_ref
    sig[i, S_FSTAR] = min(f_ref, P[K_LOAD] * max(0.0, xr - P[X_LOAD]), P[F_REACH])
    sig[i, S_U] = u
    sig[i, S_VSTACK] = state[i, VOLT]


@njit(cache=True)
def _measure_and_observe(P, i, k, control_dt, state, sig, key, buf, prev_action, obs):
    """Measure (noise, quantisation, velocity by backward difference) into the delay buffer and
    write the observation of env ``i``."""
    slot = k % buf.shape[1]
    x_meas = quantise(sig[i, S_X] + P[NOISE_X] * gauss(key[i], k, 0), P[QUANT_X])
    f_meas = max(0.0, quantise(sig[i, S_FENV] + P[NOISE_F] * gauss(key[i], k, 2), P[QUANT_F]))
    v_meas = 0.0 if k == 0 else (x_meas - state[i, XM_PREV]) / control_dt
    state[i, XM_PREV] = x_meas
    buf[i, slot, 0] = x_meas
    buf[i, slot, 1] = v_meas
    buf[i, slot, 2] = f_meas
    read = delayed_slot(k, P[DELAY], buf.shape[1])
    f_ref = sig[i, S_FREF]
    limit = np.isfinite(f_ref)
    x_m, v_m, f_m = buf[i, read, 0], buf[i, read, 1], buf[i, read, 2]
    obs[i, 0] = bound(x_m / X_SCALE)
    obs[i, 1] = bound(v_m / V_SCALE)
    obs[i, 2] = bound(f_m / F_SCALE)
    obs[i, 3] = bound(sig[i, S_XREF] / X_SCALE)
    obs[i, 4] = bound(sig[i, S_VREF] / V_SCALE)
    obs[i, 5] = bound(f_ref / F_SCALE) if limit else 0.0
    obs[i, 6] = 1.0 if limit else 0.0
    obs[i, 7] = prev_action[i]
    obs[i, 8] = bound((sig[i, S_XREF] - x_m) / EX_SCALE)
    obs[i, 9] = bound((sig[i, S_VREF] - v_m) / EV_SCALE)
    obs[i, 10] = bound((f_ref - f_m) / EF_SCALE) if limit else 0.0


# --- the batched kernels -------------------------------------------------------------------------

@njit(cache=True)
def start_state(P, state, i):
    """The start of an episode in row ``i`` of ``state``: the amplifier at the command of
    action 0 (v_mid) long enough for everything to settle. The plays are on the virgin
    ascending branch from 0 V to v_mid, every creep element has settled (z_j = c_creep H), and
    the stack is at rest at its static equilibrium, against the load cell if it reaches it."""
    for c in range(N_STATE):
        state[i, c] = 0.0
    volt = P[V_MID]
    hyst = plays_update(P, state, i, volt)
    for j in range(N_CREEP):
        state[i, CREEPS + j] = P[CREEP] * hyst
    xf = P[D_EFF] * (hyst + N_CREEP * P[CREEP] * hyst)
    x = xf
    if P[LOAD_ON] != 0.0 and x > P[X_LOAD]:
        x = (P[K] * xf + P[K_LOAD] * P[X_LOAD]) / (P[K] + P[K_LOAD])
    state[i, X], state[i, VOLT], state[i, XF] = x, volt, xf


@njit(cache=True)
def piezo_reset(P, idx, state, k, key, buf, prev_action, control_dt, sig, obs):
    """Initialise envs ``idx`` (:func:`start_state`), their signals at t = 0, the delay buffer
    and the first observation."""
    for j in range(idx.shape[0]):
        i = idx[j]
        k[i] = 0
        prev_action[i] = 0.0
        start_state(P[i], state, i)
        _signals(P[i], i, 0.0, state, P[i, V_MID], sig)
        _measure_and_observe(P[i], i, 0, control_dt, state, sig, key, buf, prev_action, obs)
        fill_past(buf, i)


@njit(cache=True)
def piezo_step(P, action, state, k, key, buf, prev_action, control_dt, n_sub,
               sig, obs, reward, failure):
    """Advance every env by one control interval with ``V_cmd = v_mid + v_half * action`` held
    (module docstring for the integration). Writes the end-of-interval signals, observation,
    ``reward`` and ``failure``; ``action`` must already be clipped to [-1, 1].

    Reward: as the contact task's, j = w_track H(e_pos / track_scale) + w_force H((exceed +
    deficit) / force_scale) + w_rate (a_k - a_{k-1})^2 with the errors of
    :func:`smc_gym.metrics.contact_sample_errors`, r = -min(j, step_cost_max); on a failure step
    :func:`smc_gym.kernel.failure_reward`.
    """
    sim_dt = control_dt / n_sub
    for i in range(P.shape[0]):
        p = P[i]
        u = p[V_MID] + p[V_HALF] * action[i]
        x_start = state[i, X]
        x, v = x_start, state[i, V]
        volt, xf = state[i, VOLT], state[i, XF]
        for _ in range(n_sub):
            # amplifier: exact first-order lag, slew-rate limited, within its output range
            dv = (u - volt) * (1.0 - p[AMP_A])
            if dv > p[SLEW]:
                dv = p[SLEW]
            elif dv < -p[SLEW]:
                dv = -p[SLEW]
            volt = min(p[V_MAX], max(p[V_MIN], volt + dv))
            hyst = plays_update(p, state, i, volt)
            z = creep_update(p, state, i, hyst)
            xf_new = p[D_EFF] * (hyst + z)
            # mechanics: exact for the input ramping from xf to xf_new (see _mechanics), in the
            # mode at the substep's start; a substep that crosses the load-cell surface is
            # split at the crossing (linear interpolation of x) and finished in the other mode
            touching = p[LOAD_ON] != 0.0 and x > p[X_LOAD]
            if touching:
                x_new, v_new = _mechanics(p, True, x, v, xf, xf_new, sim_dt,
                                          p[PC11], p[PC12], p[PC21], p[PC22])
            else:
                x_new, v_new = _mechanics(p, False, x, v, xf, xf_new, sim_dt,
                                          p[PF11], p[PF12], p[PF21], p[PF22])
            if p[LOAD_ON] != 0.0 and (x_new > p[X_LOAD]) != touching:
                frac = min(0.999, max(0.001, (p[X_LOAD] - x) / (x_new - x)))
                xf_mid = xf + frac * (xf_new - xf)
                f11, f12, f21, f22 = _transition(p, touching, frac * sim_dt)
                x, v = _mechanics(p, touching, x, v, xf, xf_mid, frac * sim_dt,
                                  f11, f12, f21, f22)
                f11, f12, f21, f22 = _transition(p, not touching, (1.0 - frac) * sim_dt)
                x, v = _mechanics(p, not touching, x, v, xf_mid, xf_new, (1.0 - frac) * sim_dt,
                                  f11, f12, f21, f22)
            else:
                x, v = x_new, v_new
            xf = xf_new
        k[i] += 1
        t = k[i] * control_dt

        code = NO_FAILURE
        if not (np.isfinite(x) and np.isfinite(v)):
            code = NON_FINITE
            x, v = x_start, 0.0  # frozen where it was last finite, at rest (smc_gym.kernel)
            u = finite_or_zero(u)
        elif abs(x) > p[X_LIMIT]:
            code = LEFT_WORKSPACE
        failure[i] = code
        state[i, X], state[i, V] = x, v
        state[i, VOLT], state[i, XF] = volt, xf
        _signals(p, i, t, state, u, sig)

        if code != NO_FAILURE:
            reward[i] = failure_reward(p[STEP_COST_MAX], p[MAX_STEPS], k[i])
        else:
            e_pos, exceed, deficit = contact_sample_errors(
                t, sig[i, S_X], sig[i, S_XREF], sig[i, S_XENV], sig[i, S_FENV], sig[i, S_FREF],
                sig[i, S_FSTAR], p[LOAD_ON] != 0.0)
            da = action[i] - prev_action[i]
            j_cost = (cost_term(p[W_TRACK], e_pos, p[TRACK_SCALE])
                      + cost_term(p[W_FORCE], exceed + deficit, p[FORCE_SCALE])
                      + p[W_RATE] * da * da)
            reward[i] = -bounded(j_cost, p[STEP_COST_MAX])
        prev_action[i] = action[i]
        _measure_and_observe(p, i, k[i], control_dt, state, sig, key, buf, prev_action, obs)
