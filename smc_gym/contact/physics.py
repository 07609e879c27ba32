"""Physics of the contact task (paper Sec. 3.2, eq. 10), batched over environments.

    x' = v
    m(t) v' = K_t(t) u - F_dis(t) - F_fric(v, ...) - f_env(x, v, t)

One compiled kernel, :func:`contact_step`, advances every environment of a batch by one control
interval (``n_sub`` substeps of ``sim_dt`` with ``u`` held) and writes the signals at the end of
the interval, the measurement (with noise and delay), the observation and the reward. The single
Gymnasium env is the ``num_envs == 1`` case of the same call, so the single and vector envs
cannot drift apart. What it shares with the other tasks (noise, friction kick, measurement
channel, bounds, reward rules, the non-finite-state rule) is in :mod:`smc_gym.kernel`.

Integration is velocity Verlet (half kick, drift, half kick) per substep: exact for a constant
force (free motion is the closed form to rounding), second order while the forces are smooth,
and symplectic, so the undamped contact spring gains no energy. With the default substeps,
halving ``sim_dt`` changes a 2 s closed-loop trajectory by less than 1e-4 m
(``tests/test_contact_physics.py``).

The time-varying terms are cosines and sines of w t::

    m(t)     = M0 (1 + M_AMP cos(M_W t))            K_t(t) = KT0 (1 + KT_AMP cos(KT_W t))
    F_dis(t) = DIS_AMP (1 + cos(DIS_W1 t) + sin(DIS_W2 t))
    x_env(t) = XE0 (1 + XE_AMP sin(XE_W t + XE_PHASE)),  v_env = x_env'

(the on/off switches and the true-parameter scales are folded into the columns of ``P`` by
:func:`pack_params`). Their phases are evaluated exactly once per step, at its end, where the
signals need them (``x_env``, ``f_star``); they are kept in the state, and the next step
advances them over its substeps by the rotation of w sim_dt (its cos and sin are columns of
``P``), which is exact up to a few ulps per interval and replaces six trig calls per substep
by 20 multiply-adds.

Friction is a Karnopp stick/slip model (our reading of the garbled Sec. 3.2 text, see
:class:`smc_gym.contact.params.ContactParams`): at rest the mass sticks while
``|K_t u - F_dis - f_env| < F_s``; in motion friction is the Stribeck curve plus viscous
friction; a half kick in which the velocity would change sign ends at rest, so the stick test
decides the next one (:func:`smc_gym.kernel.karnopp_kick`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from smc_gym.contact.params import REF_SHAPES, ContactParams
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
    karnopp_kick,
)
from smc_gym.metrics import contact_sample_errors

# Columns of the per-env parameter matrix ``P`` (float64, shape (num_envs, N_PARAMS)).
PARAMS = (
    "M0", "M_AMP", "M_W", "KT0", "KT_AMP", "KT_W", "DIS_AMP", "DIS_W1", "DIS_W2",
    "FRIC_ON", "F_C", "F_S", "F_HUMP", "F_STRIBECK", "F_VISC",
    "OBS_ON", "XE0", "XE_AMP", "XE_W", "XE_PHASE", "K_ENV", "B_ENV",
    "REF_SHAPE", "REF_AMP", "REF_W", "REF_PHASE", "F0", "FREF_AMP", "FREF_W",
    "U_MAX", "NOISE_X", "NOISE_V", "NOISE_F", "DELAY", "X_LIMIT", "MAX_STEPS", "X0", "V0",
    "W_TRACK", "TRACK_SCALE", "W_FORCE", "FORCE_SCALE", "W_RATE", "STEP_COST_MAX",
    # cos and sin of w sim_dt for the phases the substeps rotate (see ``contact_step``)
    "ROT_M_C", "ROT_M_S", "ROT_KT_C", "ROT_KT_S", "ROT_D1_C", "ROT_D1_S", "ROT_D2_C",
    "ROT_D2_S", "ROT_XE_C", "ROT_XE_S",
)
(M0, M_AMP, M_W, KT0, KT_AMP, KT_W, DIS_AMP, DIS_W1, DIS_W2,
 FRIC_ON, F_C, F_S, F_HUMP, F_STRIBECK, F_VISC,
 OBS_ON, XE0, XE_AMP, XE_W, XE_PHASE, K_ENV, B_ENV,
 REF_SHAPE, REF_AMP, REF_W, REF_PHASE, F0, FREF_AMP, FREF_W,
 U_MAX, NOISE_X, NOISE_V, NOISE_F, DELAY, X_LIMIT, MAX_STEPS, X0, V0,
 W_TRACK, TRACK_SCALE, W_FORCE, FORCE_SCALE, W_RATE, STEP_COST_MAX,
 ROT_M_C, ROT_M_S, ROT_KT_C, ROT_KT_S, ROT_D1_C, ROT_D1_S, ROT_D2_C,
 ROT_D2_S, ROT_XE_C, ROT_XE_S) = range(len(PARAMS))
N_PARAMS = check_columns(PARAMS, globals())

# Columns of the state matrix (float64, shape (num_envs, N_STATE)): position, velocity, and the
# cos and sin of the time-varying terms' phases at the current time k control_dt.
STATE = ("X", "V", "C_M", "S_M", "C_KT", "S_KT", "C_D1", "S_D1", "C_D2", "S_D2", "C_XE", "S_XE")
X, V, C_M, S_M, C_KT, S_KT, C_D1, S_D1, C_D2, S_D2, C_XE, S_XE = range(len(STATE))
N_STATE = check_columns(STATE, globals())

# Columns of the signal matrix (float64, shape (num_envs, N_SIGNALS)): the true physical
# signals of ``info`` at the end of a step. ``F_REF`` is +inf where no force limit is active:
# NaN would be the usual "not applicable", but NaN != NaN breaks every equality check on infos
# (gymnasium's determinism checker among them), and +inf is exactly a limit that never binds.
# ``F_STAR`` is the force that tracking would need, capped at the limit and at what the actuator
# can deliver, min(f_ref, k_env max(0, x_ref - x_env), max(0, K_t(t) u_max - F_dis(t) - F_c)),
# with the true parameters (F_c only with friction on); always finite. The scored force deficit
# of ``smc_gym.metrics.contact_sample_errors`` is measured against it.
SIGNALS = ("t", "x", "v", "x_ref", "v_ref", "x_env", "f_env", "f_ref", "f_star", "u")
S_T, S_X, S_V, S_XREF, S_VREF, S_XENV, S_FENV, S_FREF, S_FSTAR, S_U = range(len(SIGNALS))
N_SIGNALS = len(SIGNALS)

# Measurement channels of the delay buffer: what the sensors read at step k.
MEAS = ("x", "v", "f_env")
N_MEAS = len(MEAS)

# Observation layout (float32): name, scale. obs[i] = signal / scale.
OBS_FIELDS = (
    ("x", 0.5),        # measured position [m]
    ("v", 5.0),        # measured velocity [m/s]
    ("f_env", 100.0),  # measured contact force [N]
    ("x_ref", 0.5),    # position reference [m]
    ("v_ref", 5.0),    # velocity reference [m/s]
    ("f_ref", 100.0),  # force limit [N], 0 where no limit is active
    ("limit", 1.0),    # 1.0 when a force limit is active, else 0.0
    ("prev_action", 1.0),  # action of the previous step, in [-1, 1]
    # errors from the measurements, appended so that the channels above keep their indices
    ("e_x", 0.01),     # x_ref - x_meas [m]
    ("e_v", 0.1),      # v_ref - v_meas [m/s]
    ("e_f", 10.0),     # f_ref - f_meas [N], 0 where no limit is active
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


def pack_params(params: ContactParams) -> np.ndarray:
    """One row of ``P`` from a parameter set, with the on/off switches folded in."""
    p = params
    row = [0.0] * N_PARAMS  # a list, then one array: a quarter of the time
    row[M0] = p.m0 * p.mass_scale
    row[M_AMP] = p.m_var_amp if p.param_variation else 0.0
    row[M_W] = p.m_var_freq
    row[KT0] = p.kt0 * p.gain_scale
    row[KT_AMP] = p.kt_var_amp if p.param_variation else 0.0
    row[KT_W] = p.kt_var_freq
    row[DIS_AMP] = p.dis_amp if p.disturbance else 0.0
    row[DIS_W1], row[DIS_W2] = p.dis_w1, p.dis_w2
    row[FRIC_ON] = 1.0 if p.friction else 0.0
    row[F_C], row[F_S], row[F_STRIBECK], row[F_VISC] = (
        p.fric_coulomb, p.fric_static, p.fric_stribeck, p.fric_viscous)
    row[F_HUMP] = p.fric_static - p.fric_coulomb
    row[OBS_ON] = 1.0 if p.obstacle else 0.0
    row[XE0], row[XE_AMP], row[XE_W], row[XE_PHASE] = p.obs_x0, p.obs_amp, p.obs_freq, p.obs_phase
    row[K_ENV], row[B_ENV] = p.env_stiffness, p.env_damping
    row[REF_SHAPE] = REF_SHAPES.index(p.ref_shape)
    row[REF_AMP], row[REF_W], row[REF_PHASE] = p.ref_amp, p.ref_freq, p.ref_phase
    row[F0], row[FREF_AMP], row[FREF_W] = p.force_limit, p.fref_amp, p.fref_freq
    row[U_MAX] = p.u_max
    row[NOISE_X], row[NOISE_V], row[NOISE_F] = p.noise_x, p.noise_v, p.noise_f
    row[DELAY] = p.delay_steps
    row[X_LIMIT] = p.x_limit
    row[MAX_STEPS] = p.max_steps
    row[X0], row[V0] = p.x0, p.v0
    row[W_TRACK], row[TRACK_SCALE] = p.w_track, p.track_scale
    row[W_FORCE], row[FORCE_SCALE] = p.w_force, p.force_scale
    row[W_RATE], row[STEP_COST_MAX] = p.w_rate, p.step_cost_max
    sim_dt = p.control_dt / p.n_substeps  # the kernel's substep, to the bit
    for (c, s), w in (((ROT_M_C, ROT_M_S), p.m_var_freq), ((ROT_KT_C, ROT_KT_S), p.kt_var_freq),
                      ((ROT_D1_C, ROT_D1_S), p.dis_w1), ((ROT_D2_C, ROT_D2_S), p.dis_w2),
                      ((ROT_XE_C, ROT_XE_S), p.obs_freq)):
        row[c], row[s] = math.cos(w * sim_dt), math.sin(w * sim_dt)
    return np.array(row)


# --- the model (scalar, compiled) --------------------------------------------------------------

@njit(cache=True)
def contact_force(P, x, v, xe, ve):
    """f_env = k (x - x_env) + b (v - v_env) while x > x_env, never negative (no pulling)."""
    if P[OBS_ON] == 0.0 or x <= xe:
        return 0.0
    return max(0.0, P[K_ENV] * (x - xe) + P[B_ENV] * (v - ve))


@njit(cache=True)
def reference(P, t):
    """Position reference x_ref and its derivative v_ref."""
    A, w, ph = P[REF_AMP], P[REF_W], P[REF_PHASE]
    th = w * t + ph
    shape = int(P[REF_SHAPE])
    if shape == 0:  # sine, the paper's x_ref = 0.35 sin(2 pi t)
        return A * np.sin(th), A * w * np.cos(th)
    if shape == 1:  # multisine: a slow and a 3x faster component
        return (A * (0.7 * np.sin(th) + 0.3 * np.sin(3.0 * th)),
                A * w * (0.7 * np.cos(th) + 0.9 * np.cos(3.0 * th)))
    # smoothed square wave: steep transitions, flat tops
    k = 4.0
    s = np.tanh(k * np.sin(th))
    return A * s / np.tanh(k), A * k * w * np.cos(th) * (1.0 - s * s) / np.tanh(k)


@njit(cache=True)
def force_limit(P, t):
    """f_ref = F0 (1 + 0.25 sin(10 pi t)); +inf (a limit that never binds) when F0 == 0."""
    if P[F0] <= 0.0:
        return np.inf
    return P[F0] * (1.0 + P[FREF_AMP] * np.sin(P[FREF_W] * t))


@njit(cache=True)
def obstacle_motion(P, s_xe, c_xe):
    """x_env and v_env [m, m/s] from the sin and cos of the obstacle's phase."""
    return P[XE0] * (1.0 + P[XE_AMP] * s_xe), P[XE0] * P[XE_AMP] * P[XE_W] * c_xe


@njit(cache=True)
def mass_and_force(P, u, x, v, c_m, c_kt, c_d1, s_d2, s_xe, c_xe):
    """m(t) and K_t(t) u - F_dis(t) - f_env, everything but friction, from the cos/sin of the
    model's phases at t (module docstring)."""
    m = P[M0] * (1.0 + P[M_AMP] * c_m)
    kt = P[KT0] * (1.0 + P[KT_AMP] * c_kt)
    dis = P[DIS_AMP] * (1.0 + c_d1 + s_d2)
    xe, ve = obstacle_motion(P, s_xe, c_xe)
    return m, kt * u - dis - contact_force(P, x, v, xe, ve)


@njit(cache=True)
def kick(P, v, f_app, h):
    """One half kick of the Verlet substep with the task's friction (Stribeck plus viscous)."""
    return karnopp_kick(P[FRIC_ON], P[F_C], P[F_S], P[F_HUMP], P[F_STRIBECK], P[F_VISC], v,
                        f_app, h)


@njit(cache=True)
def _rotate(c, s, cd, sd):
    """(cos, sin) of angle + w sim_dt from those of the angle, with cd, sd = cos, sin(w sim_dt)."""
    return c * cd - s * sd, s * cd + c * sd


# --- signals, measurement, observation -----------------------------------------------------------

@njit(cache=True)
def _phases(P, i, t, state):
    """cos and sin of every rotated phase at time ``t``, exactly, into ``state[i]``."""
    state[i, C_M], state[i, S_M] = np.cos(P[M_W] * t), np.sin(P[M_W] * t)
    state[i, C_KT], state[i, S_KT] = np.cos(P[KT_W] * t), np.sin(P[KT_W] * t)
    state[i, C_D1], state[i, S_D1] = np.cos(P[DIS_W1] * t), np.sin(P[DIS_W1] * t)
    state[i, C_D2], state[i, S_D2] = np.cos(P[DIS_W2] * t), np.sin(P[DIS_W2] * t)
    ph_xe = P[XE_W] * t + P[XE_PHASE]
    state[i, C_XE], state[i, S_XE] = np.cos(ph_xe), np.sin(ph_xe)


@njit(cache=True)
def _signals(P, i, t, state, u, sig):
    """The true signals at time ``t`` from ``state[i]`` (position, velocity, exact phases)."""
    x, v = state[i, X], state[i, V]
    xr, vr = reference(P, t)
    xe, ve = obstacle_motion(P, state[i, S_XE], state[i, C_XE])
    f_ref = force_limit(P, t)
    kt = P[KT0] * (1.0 + P[KT_AMP] * state[i, C_KT])
    dis = P[DIS_AMP] * (1.0 + state[i, C_D1] + state[i, S_D2])
    f_reach = max(0.0, kt * P[U_MAX] - dis - P[F_C] * P[FRIC_ON])
    sig[i, S_T] = t
    sig[i, S_X] = x
    sig[i, S_V] = v
    sig[i, S_XREF] = xr
    sig[i, S_VREF] = vr
    sig[i, S_XENV] = xe
    sig[i, S_FENV] = contact_force(P, x, v, xe, ve)
    sig[i, S_FREF] = f_ref
    sig[i, S_FSTAR] = min(f_ref, P[K_ENV] * max(0.0, xr - xe), f_reach)
    sig[i, S_U] = u


@njit(cache=True)
def _measure_and_observe(P, i, k, sig, key, buf, prev_action, obs):
    """Write the noisy measurement into the delay buffer and the observation of env ``i``."""
    slot = k % buf.shape[1]
    buf[i, slot, 0] = sig[i, S_X] + P[NOISE_X] * gauss(key[i], k, 0)
    buf[i, slot, 1] = sig[i, S_V] + P[NOISE_V] * gauss(key[i], k, 1)
    buf[i, slot, 2] = max(0.0, sig[i, S_FENV] + P[NOISE_F] * gauss(key[i], k, 2))
    read = delayed_slot(k, P[DELAY], buf.shape[1])
    f_ref = sig[i, S_FREF]
    limit = np.isfinite(f_ref)
    x_meas, v_meas, f_meas = buf[i, read, 0], buf[i, read, 1], buf[i, read, 2]
    obs[i, 0] = bound(x_meas / X_SCALE)
    obs[i, 1] = bound(v_meas / V_SCALE)
    obs[i, 2] = bound(f_meas / F_SCALE)
    obs[i, 3] = bound(sig[i, S_XREF] / X_SCALE)
    obs[i, 4] = bound(sig[i, S_VREF] / V_SCALE)
    obs[i, 5] = bound(f_ref / F_SCALE) if limit else 0.0
    obs[i, 6] = 1.0 if limit else 0.0
    obs[i, 7] = prev_action[i]
    obs[i, 8] = bound((sig[i, S_XREF] - x_meas) / EX_SCALE)
    obs[i, 9] = bound((sig[i, S_VREF] - v_meas) / EV_SCALE)
    obs[i, 10] = bound((f_ref - f_meas) / EF_SCALE) if limit else 0.0


# --- the batched kernels -------------------------------------------------------------------------

@njit(cache=True)
def contact_reset(P, idx, state, k, key, buf, prev_action, control_dt, sig, obs):
    """Initialise envs ``idx`` (their rows of ``P`` packed): the state at x0, v0 at t = 0, its
    signals, the delay buffer and the first observation; ``k`` the step counters."""
    for j in range(idx.shape[0]):
        i = idx[j]
        k[i] = 0
        prev_action[i] = 0.0
        state[i, X], state[i, V] = P[i, X0], P[i, V0]
        _phases(P[i], i, 0.0, state)
        _signals(P[i], i, 0.0, state, 0.0, sig)
        _measure_and_observe(P[i], i, 0, sig, key, buf, prev_action, obs)
        fill_past(buf, i)


@njit(cache=True)
def contact_step(P, action, state, k, key, buf, prev_action, control_dt, n_sub,
                 sig, obs, reward, failure):
    """Advance every env by one control interval with ``u = u_max * action`` held.

    Writes the end-of-interval signals ``sig``, observation ``obs``, ``reward`` and ``failure``
    (index into :data:`FAILURES`, 0 = none). ``action`` must already be clipped to [-1, 1].

    Reward: the cost of the step, j = w_track (e_pos / track_scale)^2 + w_force ((exceed +
    deficit) / force_scale)^2 + w_rate (a_k - a_{k-1})^2 with the errors of
    :func:`smc_gym.metrics.contact_sample_errors` (the metric's own definition of a sample's
    score), bounded: r = -min(j, step_cost_max); on a failure step
    :func:`smc_gym.kernel.failure_reward`.
    """
    sim_dt = control_dt / n_sub
    half = 0.5 * sim_dt
    for i in range(P.shape[0]):
        p = P[i]
        u = p[U_MAX] * action[i]
        x_start = state[i, X]
        x, v = x_start, state[i, V]
        # The phases are exact at the start of the interval (computed at the end of the last
        # one); each substep advances them by the rotation of w sim_dt. Over n_sub substeps the
        # rotation drifts by a few ulps, and the next interval starts exact again.
        c_m, s_m = state[i, C_M], state[i, S_M]
        c_kt, s_kt = state[i, C_KT], state[i, S_KT]
        c_d1, s_d1 = state[i, C_D1], state[i, S_D1]
        c_d2, s_d2 = state[i, C_D2], state[i, S_D2]
        c_xe, s_xe = state[i, C_XE], state[i, S_XE]
        # velocity Verlet (kick-drift-kick): exact for a constant force, second order for smooth
        # forces, and symplectic for the contact spring; friction acts in each half kick.
        m, f_app = mass_and_force(p, u, x, v, c_m, c_kt, c_d1, s_d2, s_xe, c_xe)
        h = half / m
        for _ in range(n_sub):
            v = kick(p, v, f_app, h)
            x = x + v * sim_dt
            c_m, s_m = _rotate(c_m, s_m, p[ROT_M_C], p[ROT_M_S])
            c_kt, s_kt = _rotate(c_kt, s_kt, p[ROT_KT_C], p[ROT_KT_S])
            c_d1, s_d1 = _rotate(c_d1, s_d1, p[ROT_D1_C], p[ROT_D1_S])
            c_d2, s_d2 = _rotate(c_d2, s_d2, p[ROT_D2_C], p[ROT_D2_S])
            c_xe, s_xe = _rotate(c_xe, s_xe, p[ROT_XE_C], p[ROT_XE_S])
            m, f_app = mass_and_force(p, u, x, v, c_m, c_kt, c_d1, s_d2, s_xe, c_xe)
            h = half / m  # the second half kick of this substep and the first of the next
            v = kick(p, v, f_app, h)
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
        _phases(p, i, t, state)
        _signals(p, i, t, state, u, sig)

        if code != NO_FAILURE:
            reward[i] = failure_reward(p[STEP_COST_MAX], p[MAX_STEPS], k[i])
        else:
            e_pos, exceed, deficit = contact_sample_errors(
                t, sig[i, S_X], sig[i, S_XREF], sig[i, S_XENV], sig[i, S_FENV], sig[i, S_FREF],
                sig[i, S_FSTAR], p[OBS_ON] != 0.0)
            da = action[i] - prev_action[i]
            j_cost = (cost_term(p[W_TRACK], e_pos, p[TRACK_SCALE])
                      + cost_term(p[W_FORCE], exceed + deficit, p[FORCE_SCALE])
                      + p[W_RATE] * da * da)
            reward[i] = -bounded(j_cost, p[STEP_COST_MAX])
        prev_action[i] = action[i]
        _measure_and_observe(p, i, k[i], sig, key, buf, prev_action, obs)
