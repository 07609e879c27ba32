"""Physics of the bilateral task (paper Sec. 3.4), batched over environments.

Master (operator side) and slave (environment side), both 1-DOF motors on a linear axis
(see :mod:`smc_gym.bilateral.params` for units and the sign convention)::

    (m_m + m_h) x_m'' = f_m - F_fric,m(x_m') + k_h (x_d - x_m) + b_h (x_d' - x_m')
    f_h = k_h (x_d - x_m) + b_h (x_d' - x_m') - m_h x_m''        (force on the handle)
    m_s x_s'' = f_s - F_fric,s(x_s') - f_e
    f_e = max(0, k_e (x_s - x_w) + b_e x_s')  while x_s > x_w, else 0

The hand mass moves with the handle, so it adds to the master's inertia; ``f_h`` is what a
force sensor between hand and handle reads. f_m = f_max_m a_m, f_s = f_max_s a_s are held over
the control interval (zero-order hold), as the bench's 1 ms control output.

One compiled kernel, :func:`bilateral_step`, advances every env of a batch by one control
interval (``n_sub`` substeps of ``sim_dt``) and writes the true signals, the measurements, both
sides' observations and the rewards. The Gymnasium env, the PettingZoo env and the vector env
are all views of the same call.

Integration is semi-implicit Euler (``v += a dt; x += v dt``), with the default sim_dt = 10 us
giving omega dt ~ 0.011 for the steel wall (omega = sqrt(k_e / m_s) ~ 1100 rad/s; stable below
2): halving sim_dt on ``steel`` changes force_nrmse by about 1e-4.

Friction is the Karnopp stick/slip model of the contact task
(:func:`smc_gym.kernel.karnopp_kick`, without the Stribeck hump): a motor at rest sticks while
the net applied force is below the breakaway level; in motion it is Coulomb plus viscous; a
substep in which the velocity would change sign ends at rest.

Sensing (Sec. 3.4: 10 000 ppr encoders, 100 us measurement, 1 ms control):

* positions are encoder counts: x_meas = enc_res round(x / enc_res);
* velocities are the backward difference of the quantised positions over one control
  interval (what a 1 ms controller computes from its encoder), so they lag by half a step;
* forces f_h and f_e are read by force sensors with Gaussian noise ``noise_f`` (counter-based,
  :func:`smc_gym.kernel.gauss`, so noise depends only on the seed and the step);
  f_e_meas is clipped at 0 (the wall only pushes);
* each side's measurement reaches the other side ``delay_steps`` control steps later.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from smc_gym.bilateral.params import OP_SHAPES, BilateralParams
from smc_gym.kernel import FAILURES as FAILURES  # the env reads the failure names here
from smc_gym.kernel import (
    LEFT_WORKSPACE,
    NO_FAILURE,
    NON_FINITE,
    OBS_BOUND,
    OVER_SPEED,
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

# Columns of the per-env parameter matrix ``P`` (float64, shape (num_envs, N_PARAMS)).
PARAMS = (
    "M_M", "M_S", "FMAX_M", "FMAX_S",
    "FRIC_ON", "FC_M", "FS_M", "FB_M", "FC_S", "FS_S", "FB_S",
    "M_H", "B_H", "K_H",
    "OP_SHAPE", "X_CONTACT", "X_HOLD", "OP_START", "OP_MOVE", "OP_PRESS", "OP_HOLD",
    "OP_PERIOD", "OP_SINE_AMP", "OP_SINE_W",
    "WALL_ON", "X_W", "K_E", "B_E", "ALPHA", "BETA", "ENC_RES", "NOISE_F", "DELAY",
    "X_LIMIT", "V_LIMIT", "MAX_STEPS",
    "W_POS", "POS_SCALE", "W_FORCE", "FORCE_SCALE", "W_RATE", "W_SHARED", "STEP_COST_MAX",
)
(M_M, M_S, FMAX_M, FMAX_S,
 FRIC_ON, FC_M, FS_M, FB_M, FC_S, FS_S, FB_S,
 M_H, B_H, K_H,
 OP_SHAPE, X_CONTACT, X_HOLD, OP_START, OP_MOVE, OP_PRESS, OP_HOLD,
 OP_PERIOD, OP_SINE_AMP, OP_SINE_W,
 WALL_ON, X_W, K_E, B_E, ALPHA, BETA, ENC_RES, NOISE_F, DELAY,
 X_LIMIT, V_LIMIT, MAX_STEPS,
 W_POS, POS_SCALE, W_FORCE, FORCE_SCALE, W_RATE, W_SHARED, STEP_COST_MAX) = range(len(PARAMS))
N_PARAMS = check_columns(PARAMS, globals())

# Columns of the state matrix (float64, shape (num_envs, N_STATE)): positions and velocities,
# the master's acceleration over the last substep (the hand-mass term of f_h) and the previous
# encoder readings (for the backward-difference velocities).
STATE = ("X_MC", "V_MC", "X_SC", "V_SC", "A_MC", "XQ_M_PREV", "XQ_S_PREV")
X_MC, V_MC, X_SC, V_SC, A_MC, XQ_M_PREV, XQ_S_PREV = range(len(STATE))
N_STATE = check_columns(STATE, globals())

# Columns of the signal matrix: the true physical signals of ``info`` at the end of a step.
SIGNALS = ("t", "x_m", "v_m", "x_s", "v_s", "x_d", "f_h", "f_e", "u_m", "u_s")
S_T, S_XM, S_VM, S_XS, S_VS, S_XD, S_FH, S_FE, S_UM, S_US = range(len(SIGNALS))
N_SIGNALS = len(SIGNALS)

# Measurement buffer channels (what each side's sensors read at step k).
MEAS = ("x_m", "v_m", "f_h", "x_s", "v_s", "f_e")
N_MEAS = len(MEAS)

# Observation of one side (float32): name, scale. obs[i] = signal / scale. "own" is this
# side's fresh measurement, "remote" the other side's as delivered by the channel.
SIDE_OBS_FIELDS = (
    ("x_own", 0.1),        # own encoder position [m]
    ("v_own", 1.0),        # own velocity (backward difference) [m/s]
    ("f_own", 10.0),       # own force sensor: f_h on the master, f_e on the slave [N]
    ("x_remote", 0.1),     # other side's position, delayed [m]
    ("v_remote", 1.0),     # other side's velocity, delayed [m/s]
    ("f_remote", 10.0),    # other side's force, delayed [N]
    ("alpha", 1.0),        # position scaling
    ("beta", 1.0),         # force scaling
    ("prev_action", 1.0),  # this side's action of the previous step, in [-1, 1]
    # transparency errors from what this side measures (own fresh, remote delayed), the same
    # formula on both sides so that one shared policy can act for either; appended so that the
    # channels above keep their indices
    ("e_pos", 0.01),       # x_m - alpha x_s [m]
    ("e_force", 1.0),      # f_h - beta f_e [N]
)
SIDE_OBS_DIM = len(SIDE_OBS_FIELDS)
SIDE_OBS_SCALE = np.array([s for _, s in SIDE_OBS_FIELDS])
X_SCALE, V_SCALE, F_SCALE = SIDE_OBS_SCALE[0], SIDE_OBS_SCALE[1], SIDE_OBS_SCALE[2]
EPOS_SCALE, EFORCE_SCALE = SIDE_OBS_SCALE[9], SIDE_OBS_SCALE[10]
#: The single-agent observation is the master's side followed by the slave's side.
OBS_DIM = 2 * SIDE_OBS_DIM
SIDE_OBS_LOW = np.array([-OBS_BOUND] * 6 + [0.0, 0.0, -1.0] + [-OBS_BOUND] * 2,
                        dtype=np.float32)
SIDE_OBS_HIGH = np.array([OBS_BOUND] * 8 + [1.0] + [OBS_BOUND] * 2, dtype=np.float32)
OBS_LOW = np.concatenate([SIDE_OBS_LOW, SIDE_OBS_LOW])
OBS_HIGH = np.concatenate([SIDE_OBS_HIGH, SIDE_OBS_HIGH])

# Reward columns: single-agent (Gymnasium), master agent, slave agent (PettingZoo).
REWARDS = ("gym", "master", "slave")
R_GYM, R_MASTER, R_SLAVE = range(len(REWARDS))
N_REWARDS = len(REWARDS)
#: Actuators per env: master, slave.
ACT_DIM = 2


def pack_params(params: BilateralParams) -> np.ndarray:
    """One row of ``P`` from a parameter set, with the on/off switches folded in."""
    p = params
    row = [0.0] * N_PARAMS  # a list, then one array: a quarter of the time
    row[M_M], row[M_S] = p.m_m0 * p.mass_scale_m, p.m_s0 * p.mass_scale_s
    row[FMAX_M], row[FMAX_S] = p.f_max_m, p.f_max_s
    row[FRIC_ON] = 1.0 if p.friction else 0.0
    row[FC_M], row[FS_M], row[FB_M] = p.fric_c_m, p.fric_breakaway * p.fric_c_m, p.fric_b_m
    row[FC_S], row[FS_S], row[FB_S] = p.fric_c_s, p.fric_breakaway * p.fric_c_s, p.fric_b_s
    row[M_H], row[B_H], row[K_H] = p.m_h, p.b_h, p.k_h
    row[OP_SHAPE] = OP_SHAPES.index(p.op_shape)
    row[X_HOLD], row[OP_START], row[OP_MOVE], row[OP_HOLD] = (
        p.x_hold, p.op_start, p.op_move, p.op_hold)
    row[OP_PERIOD], row[OP_SINE_AMP], row[OP_SINE_W] = p.op_period, p.op_sine_amp, p.op_sine_freq
    row[X_CONTACT], row[OP_PRESS] = p.x_contact, p.op_press
    row[WALL_ON] = 1.0 if p.wall else 0.0
    row[X_W], row[K_E], row[B_E] = p.x_w, p.k_e, p.b_e
    row[ALPHA], row[BETA] = p.alpha, p.beta
    row[ENC_RES], row[NOISE_F], row[DELAY] = p.enc_res, p.noise_f, p.delay_steps
    row[X_LIMIT], row[V_LIMIT] = p.x_limit, p.v_limit
    pos_norm, force_norm = p.norms
    # the Huber scales of the reward: a share of the episode's fixed normalisers, the same the
    # metrics divide by, so the reward weighs the two errors as the cost does
    row[W_POS], row[POS_SCALE], row[W_FORCE], row[FORCE_SCALE] = (
        p.w_pos, p.pos_tol * pos_norm, p.w_force, p.force_tol * force_norm)
    row[W_RATE], row[W_SHARED], row[STEP_COST_MAX] = p.w_rate, p.w_shared, p.step_cost_max
    row[MAX_STEPS] = p.max_steps
    return np.array(row)


# --- model pieces (scalar, compiled) ---------------------------------------------------------

@njit(cache=True)
def _smoothstep(tau):
    """s(tau) = 3 tau^2 - 2 tau^3 on [0, 1] and ds/dtau; zero slope at both ends."""
    if tau <= 0.0:
        return 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0
    return tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau)


@njit(cache=True)
def operator_motion(P, t):
    """Intended master motion x_d(t) [m] and its derivative x_d'(t) [m/s]."""
    A = P[X_HOLD]
    t0 = P[OP_START]
    shape = int(P[OP_SHAPE])
    if shape == 1:  # tap: raised-cosine taps
        if t < t0:
            return 0.0, 0.0
        w = 2.0 * np.pi / P[OP_PERIOD]
        return 0.5 * A * (1.0 - np.cos(w * (t - t0))), 0.5 * A * w * np.sin(w * (t - t0))
    # ramp_hold / press_sine: approach, press, hold, release, withdraw
    xc = P[X_CONTACT]
    tm, tp, th = P[OP_MOVE], P[OP_PRESS], P[OP_HOLD]
    t1 = t0 + tm
    t2 = t1 + tp
    t3 = t2 + th
    t4 = t3 + tp
    if t < t1:
        s, ds = _smoothstep((t - t0) / tm)
        return xc * s, xc * ds / tm
    if t < t2:
        s, ds = _smoothstep((t - t1) / tp)
        return xc + (A - xc) * s, (A - xc) * ds / tp
    if t < t3:
        x, v = A, 0.0
        if shape == 2 and th > 0.0:  # press_sine: modulation windowed to vanish at both ends
            tau = t - t2
            w, c = P[OP_SINE_W], np.pi / th
            x += P[OP_SINE_AMP] * np.sin(w * tau) * np.sin(c * tau)
            v += P[OP_SINE_AMP] * (w * np.cos(w * tau) * np.sin(c * tau)
                                   + c * np.sin(w * tau) * np.cos(c * tau))
        return x, v
    if t < t4:
        s, ds = _smoothstep((t - t3) / tp)
        return A - (A - xc) * s, -(A - xc) * ds / tp
    s, ds = _smoothstep((t - t4) / tm)
    return xc * (1.0 - s), -xc * ds / tm


@njit(cache=True)
def wall_force(P, x_s, v_s):
    """f_e = max(0, k_e (x_s - x_w) + b_e v_s) while x_s > x_w: the wall pushes, never pulls."""
    if P[WALL_ON] == 0.0 or x_s <= P[X_W]:
        return 0.0
    return max(0.0, P[K_E] * (x_s - P[X_W]) + P[B_E] * v_s)


@njit(cache=True)
def kick_master(P, v, f_app, h):
    """One substep's kick of the master (``h = sim_dt / (m_m + m_h)``), Coulomb plus viscous."""
    return karnopp_kick(P[FRIC_ON], P[FC_M], P[FS_M], 0.0, 0.0, P[FB_M], v, f_app, h)


@njit(cache=True)
def kick_slave(P, v, f_app, h):
    """One substep's kick of the slave (``h = sim_dt / m_s``), Coulomb plus viscous."""
    return karnopp_kick(P[FRIC_ON], P[FC_S], P[FS_S], 0.0, 0.0, P[FB_S], v, f_app, h)


@njit(cache=True)
def _quantise(P, x):
    res = P[ENC_RES]
    return res * np.floor(x / res + 0.5) if res > 0.0 else x


@njit(cache=True)
def _signals(P, i, t, state, u_m, u_s, sig):
    x_m, v_m, x_s, v_s = state[i, X_MC], state[i, V_MC], state[i, X_SC], state[i, V_SC]
    xd, vd = operator_motion(P, t)
    sig[i, S_T] = t
    sig[i, S_XM] = x_m
    sig[i, S_VM] = v_m
    sig[i, S_XS] = x_s
    sig[i, S_VS] = v_s
    sig[i, S_XD] = xd
    sig[i, S_FH] = P[K_H] * (xd - x_m) + P[B_H] * (vd - v_m) - P[M_H] * state[i, A_MC]
    sig[i, S_FE] = wall_force(P, x_s, v_s)
    sig[i, S_UM] = u_m
    sig[i, S_US] = u_s


@njit(cache=True)
def _measure_and_observe(P, i, k, control_dt, sig, state, key, buf, prev_action, obs):
    """Measure both sides at step ``k``, store in the channel buffer, write both observations."""
    slot = k % buf.shape[1]
    xq_m = _quantise(P, sig[i, S_XM])
    xq_s = _quantise(P, sig[i, S_XS])
    buf[i, slot, 0] = xq_m
    buf[i, slot, 1] = (xq_m - state[i, XQ_M_PREV]) / control_dt
    buf[i, slot, 2] = sig[i, S_FH] + P[NOISE_F] * gauss(key[i], k, 0)
    buf[i, slot, 3] = xq_s
    buf[i, slot, 4] = (xq_s - state[i, XQ_S_PREV]) / control_dt
    buf[i, slot, 5] = max(0.0, sig[i, S_FE] + P[NOISE_F] * gauss(key[i], k, 1))
    state[i, XQ_M_PREV] = xq_m
    state[i, XQ_S_PREV] = xq_s
    read = delayed_slot(k, P[DELAY], buf.shape[1])
    n = obs.shape[1] // 2
    for side in range(2):
        own = 3 * side
        rem = 3 * (1 - side)
        o = n * side
        # the master's (x, f) and the slave's as this side has them: own fresh, remote delayed
        at_m = slot if side == 0 else read
        at_s = read if side == 0 else slot
        obs[i, o + 0] = bound(buf[i, slot, own + 0] / X_SCALE)
        obs[i, o + 1] = bound(buf[i, slot, own + 1] / V_SCALE)
        obs[i, o + 2] = bound(buf[i, slot, own + 2] / F_SCALE)
        obs[i, o + 3] = bound(buf[i, read, rem + 0] / X_SCALE)
        obs[i, o + 4] = bound(buf[i, read, rem + 1] / V_SCALE)
        obs[i, o + 5] = bound(buf[i, read, rem + 2] / F_SCALE)
        obs[i, o + 6] = P[ALPHA]
        obs[i, o + 7] = P[BETA]
        obs[i, o + 8] = prev_action[i, side]
        obs[i, o + 9] = bound((buf[i, at_m, 0] - P[ALPHA] * buf[i, at_s, 3]) / EPOS_SCALE)
        obs[i, o + 10] = bound((buf[i, at_m, 2] - P[BETA] * buf[i, at_s, 5]) / EFORCE_SCALE)


@njit(cache=True)
def bilateral_reset(P, idx, state, k, key, buf, prev_action, control_dt, sig, obs):
    """Initialise envs ``idx`` (their rows of ``P`` packed): both devices at rest at x = 0 at
    t = 0, the signals, the channel buffer and the first observations."""
    for j in range(idx.shape[0]):
        i = idx[j]
        k[i] = 0
        prev_action[i, 0] = 0.0
        prev_action[i, 1] = 0.0
        state[i, X_MC] = state[i, V_MC] = state[i, X_SC] = state[i, V_SC] = 0.0
        state[i, A_MC] = 0.0
        # at rest before t = 0: the previous encoder reading equals the first one (v_meas = 0)
        state[i, XQ_M_PREV] = _quantise(P[i], state[i, X_MC])
        state[i, XQ_S_PREV] = _quantise(P[i], state[i, X_SC])
        _signals(P[i], i, 0.0, state, 0.0, 0.0, sig)
        _measure_and_observe(P[i], i, 0, control_dt, sig, state, key, buf, prev_action, obs)
        fill_past(buf, i)


@njit(cache=True)
def bilateral_step(P, action, state, k, key, buf, prev_action, control_dt, n_sub,
                   sig, obs, reward, failure):
    """Advance every env by one control interval with (f_m, f_s) = f_max * action held.

    ``action`` (num_envs, 2) must already be clipped to [-1, 1]. Writes the end-of-interval
    signals ``sig``, observations ``obs`` (num_envs, OBS_DIM), ``reward`` (num_envs, 3) and
    ``failure`` (index into :data:`FAILURES`, 0 = none).
    """
    sim_dt = control_dt / n_sub
    for i in range(P.shape[0]):
        p = P[i]
        u_m = p[FMAX_M] * action[i, 0]
        u_s = p[FMAX_S] * action[i, 1]
        x_m_start, x_s_start = state[i, X_MC], state[i, X_SC]
        x_m, v_m, x_s, v_s = x_m_start, state[i, V_MC], x_s_start, state[i, V_SC]
        v_m_prev = v_m
        # the masses are constant over an episode: one division each per step, not per substep
        h_m = sim_dt / (p[M_M] + p[M_H])
        h_s = sim_dt / p[M_S]
        t0 = k[i] * control_dt
        for s in range(n_sub):
            t = t0 + s * sim_dt
            xd, vd = operator_motion(p, t)
            f_app_m = u_m + p[K_H] * (xd - x_m) + p[B_H] * (vd - v_m)
            v_m_prev = v_m
            v_m = kick_master(p, v_m, f_app_m, h_m)
            x_m = x_m + v_m * sim_dt
            f_app_s = u_s - wall_force(p, x_s, v_s)
            v_s = kick_slave(p, v_s, f_app_s, h_s)
            x_s = x_s + v_s * sim_dt
        a_m = (v_m - v_m_prev) / sim_dt  # the hand-mass force of f_h uses the last substep's
        k[i] += 1
        code = NO_FAILURE
        if not (np.isfinite(x_m) and np.isfinite(v_m) and np.isfinite(x_s)
                and np.isfinite(v_s) and np.isfinite(a_m)):
            code = NON_FINITE
            # frozen where it was last finite, at rest (smc_gym.kernel)
            x_m, x_s = x_m_start, x_s_start
            v_m = v_s = a_m = 0.0
            u_m = finite_or_zero(u_m)
            u_s = finite_or_zero(u_s)
        elif abs(x_m) > p[X_LIMIT] or abs(x_s) > p[X_LIMIT]:
            code = LEFT_WORKSPACE
        elif abs(v_m) > p[V_LIMIT] or abs(v_s) > p[V_LIMIT]:
            code = OVER_SPEED
        failure[i] = code
        state[i, X_MC], state[i, V_MC], state[i, X_SC], state[i, V_SC] = x_m, v_m, x_s, v_s
        state[i, A_MC] = a_m
        _signals(p, i, k[i] * control_dt, state, u_m, u_s, sig)

        # rewards (weights in BilateralParams): each the step's cost bounded by step_cost_max;
        # a failure costs at least the worst return the rest of the episode could have earned
        cap = p[STEP_COST_MAX]
        if code != NO_FAILURE:
            fail = failure_reward(cap, p[MAX_STEPS], k[i])
            reward[i, R_GYM] = reward[i, R_MASTER] = reward[i, R_SLAVE] = fail
        else:
            j_pos = cost_term(p[W_POS], sig[i, S_XM] - p[ALPHA] * sig[i, S_XS], p[POS_SCALE])
            j_force = cost_term(p[W_FORCE], sig[i, S_FH] - p[BETA] * sig[i, S_FE],
                                p[FORCE_SCALE])
            da_m = action[i, 0] - prev_action[i, 0]
            da_s = action[i, 1] - prev_action[i, 1]
            rate_m = p[W_RATE] * da_m * da_m
            rate_s = p[W_RATE] * da_s * da_s
            reward[i, R_GYM] = -bounded(j_pos + j_force + rate_m + rate_s, cap)
            reward[i, R_MASTER] = -bounded(j_force + p[W_SHARED] * j_pos + rate_m, cap)
            reward[i, R_SLAVE] = -bounded(j_pos + p[W_SHARED] * j_force + rate_s, cap)
        prev_action[i, 0] = action[i, 0]
        prev_action[i, 1] = action[i, 1]
        _measure_and_observe(p, i, k[i], control_dt, sig, state, key, buf, prev_action, obs)
