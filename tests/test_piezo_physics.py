"""Physics of the piezo task against an independent solution of the same ODE, static checks
(free stroke, blocking force, hysteresis loop width) and the Prandtl-Ishlinskii operator's
properties."""

import math

import gymnasium as gym
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from smc_gym.agents.core.rollout import run_episode
from smc_gym.config import ConfigError
from smc_gym.piezo import physics as ph
from smc_gym.piezo.params import (
    N_CREEP,
    PiezoParams,
    hysteresis_of,
    loop_width,
    pi_operator,
)
from smc_gym.piezo.physics import pi_apply, pi_inverse

QUIET = dict(noise_x=0.0, noise_f=0.0, quant_x=0.0, quant_f=0.0)


def _volts_to_action(p: PiezoParams, volts: float) -> np.ndarray:
    return np.array([(volts - p.v_mid) / p.v_half], dtype=np.float32)


def _hold(env, action, steps):
    info = None
    for _ in range(steps):
        info = env.step(action)[4]
    return info


def _branches(env, legs, steps):
    """The stack's (v_stack, x) along each leg of voltages, each held ``steps`` control steps."""
    p = env.unwrapped.params
    return [np.array([(i["v_stack"], i["x"]) for i in
                      (_hold(env, _volts_to_action(p, v), steps) for v in leg)]) for leg in legs]


# --- an independent solution: scipy's adaptive Runge-Kutta of the ODE of smc_gym.piezo.physics ---

def _plays(y, volt, r):
    """Play outputs from ``y`` after a monotone move to ``volt`` (exact for a monotone input)."""
    return np.maximum(volt - r, np.minimum(volt + r, y))


def reference_solution(p: PiezoParams, actions: np.ndarray):
    """x and f_env at the end of each control interval, by ``solve_ivp`` (DOP853, tight
    tolerances) of the documented ODE with the hysteresis evaluated here, in closed form.

    Within a control interval the command is constant, so the amplifier's output V(t) is
    monotone (a first-order approach, slew-limited) and every play is ``clamp(y_start, V - r,
    V + r)`` of its value at the interval's start: the PI operator exactly, with no
    discretisation. The contact force is the documented max(0, k_l (x - x_l) + b_l x')."""
    p0, r, w = hysteresis_of(p)
    k = p.stiffness * p.stiffness_scale
    m = p.stiffness / (2 * math.pi * p.f_res) ** 2
    b = 2 * p.zeta * math.sqrt(p.stiffness * m)
    d = p.stroke / p.v_max * p.gain_scale
    tau = 1 / (2 * math.pi * p.amp_bw)
    slew = p.i_max / p.capacitance
    # the start: settled at v_mid on the virgin ascending branch
    volt = p.v_mid
    y = _plays(np.zeros_like(r), volt, r)
    hyst = p0 * volt + w @ y
    taus = p.creep_tau * 10.0 ** np.arange(N_CREEP)
    zs = np.full(N_CREEP, p.creep * hyst)
    xf = d * (hyst + zs.sum())
    touching = p.load_cell and xf > p.x_load
    x = (k * xf + p.k_load * p.x_load) / (k + p.k_load) if touching else xf
    state = np.concatenate([[volt, x, 0.0], zs])
    xs, fs = [], []
    for a in actions:
        u = p.v_mid + p.v_half * float(a)
        y0 = y.copy()

        def rhs(_t, s, u=u, y0=y0):
            V, x, v, zs = s[0], s[1], s[2], s[3:]
            dV = min(slew, max(-slew, (u - V) / tau))
            H = p0 * V + w @ _plays(y0, V, r)
            f = (max(0.0, p.k_load * (x - p.x_load) + p.b_load * v)
                 if p.load_cell and x > p.x_load else 0.0)
            return [dV, v, (k * d * (H + zs.sum()) - b * v - k * x - f) / m,
                    *((p.creep * H - zs) / taus)]

        sol = solve_ivp(rhs, (0.0, p.control_dt), state, method="DOP853", rtol=1e-10,
                        atol=[1e-9, 1e-14, 1e-10] + [1e-9] * N_CREEP, max_step=2e-6)
        state = sol.y[:, -1]
        y = _plays(y0, state[0], r)
        xs.append(state[1])
        v = state[2]
        fs.append(max(0.0, p.k_load * (state[1] - p.x_load) + p.b_load * v)
                  if p.load_cell and state[1] > p.x_load else 0.0)
    return np.array(xs), np.array(fs)


@pytest.mark.parametrize("scenario,sim_dt", [("nominal", None), ("paper", None),
                                             ("nominal", 1e-5)])
def test_kernel_matches_an_adaptive_runge_kutta_of_the_same_ode(scenario, sim_dt):
    env_kw = dict(QUIET, **({} if sim_dt is None else {"sim_dt": sim_dt}))
    env = gym.make("smc_gym/Piezo1D-v0", scenario=scenario, **env_kw)
    env.reset(seed=0)
    p = env.unwrapped.params
    rng = np.random.default_rng(0)
    # steps across the whole range: in and out of contact, reversals of the hysteresis, slew
    n = 25 if p.control_dt == 1e-3 else 60
    actions = rng.uniform(-0.5, 0.2, n).astype(np.float32)
    xs, fs = [], []
    for a in actions:
        info = env.step(np.array([a]))[4]
        xs.append(info["x"])
        fs.append(info["f_env"])
    x_ref, f_ref = reference_solution(p, actions)
    assert (f_ref > 0).any() and (f_ref == 0).any()  # both contact modes were visited
    err_x = np.max(np.abs(np.array(xs) - x_ref))
    err_f = np.max(np.abs(np.array(fs) - f_ref))
    print(f"{scenario} sim_dt={p.sim_dt}: max |x - x_ivp| = {err_x * 1e9:.3f} nm, "
          f"max |f - f_ivp| = {err_f:.4f} N over {n} steps")
    assert err_x < 5e-9
    assert err_f < 0.1


# --- static checks against the data sheet ------------------------------------------------------

def test_free_stroke_at_150_volts_is_60_micrometres():
    # the virgin ascending curve ends at H(v_max) = v_max: x = stroke exactly (creep off)
    env = gym.make("smc_gym/Piezo1D-v0", load_cell=False, creep=0.0, **QUIET)
    env.reset(seed=0)
    p = env.unwrapped.params
    info = _hold(env, _volts_to_action(p, 150.0), 100)
    assert info["v_stack"] == pytest.approx(150.0)
    assert info["x"] == pytest.approx(60e-6, rel=1e-6)


@pytest.mark.parametrize("gamma", [0.01, 0.02])
def test_creep_grows_by_gamma_per_decade_of_time(gamma):
    """PI's tutorial: after a step, dL(t) = dL(0.1 s) (1 + gamma lg(t / 0.1 s)). A step from
    the settled 60 V to 150 V, free stack: the relative growth per decade from 0.1 s to 10 s is
    gamma within 0.15 decade (three elements a decade apart give 0.99 decade at 1 s and 1.9 at
    10 s, where the slowest is not settled: measured 1.87 with gamma 0.02)."""
    env = gym.make("smc_gym/Piezo1D-v0", load_cell=False, creep=gamma, time_limit=11.0,
                   **QUIET)
    x0 = env.reset(seed=0)[1]["x"]
    p = env.unwrapped.params
    a = _volts_to_action(p, 150.0)
    xs, t = {}, 0
    for mark in (100, 1000, 3000, 10_000):  # steps of 1 ms: 0.1, 1, 3, 10 s
        info = _hold(env, a, mark - t)
        xs[mark], t = info["x"], mark
    d01 = xs[100] - x0
    for mark, decades in ((1000, 1.0), (3000, math.log10(30)), (10_000, 2.0)):
        growth = ((xs[mark] - x0) / d01 - 1.0) / gamma
        assert growth == pytest.approx(decades, abs=0.15), mark


def test_blocking_force_against_a_rigid_wall_is_800_newtons():
    # a wall at the stack's rest position, as stiff as the ranges allow (1e10 N/m, 750 times the
    # stack): the force at 150 V is stiffness * stroke, reduced by the wall's compliance only
    env = gym.make("smc_gym/Piezo1D-v0", x_load=1e-12, k_load=1e10, creep=0.0, **QUIET)
    env.reset(seed=0)
    p = env.unwrapped.params
    info = _hold(env, _volts_to_action(p, 150.0), 100)
    k_series = p.stiffness * p.k_load / (p.stiffness + p.k_load)
    assert p.f_block == pytest.approx(800.0)
    assert info["f_env"] == pytest.approx(k_series * 60e-6, rel=1e-6)
    assert info["f_env"] == pytest.approx(800.0, rel=2e-3)


def test_resonance_and_mass_follow_from_stiffness():
    p = PiezoParams()
    assert p.stiffness == pytest.approx(800 / 60e-6)
    assert math.sqrt(p.stiffness / p.mass) / (2 * math.pi) == pytest.approx(p.f_res)
    assert 1e-3 < p.mass < 5e-3  # grams: a fraction of a 5 mm x 60 mm PZT column


@pytest.mark.parametrize("width", [0.0, 0.08, 0.12, 0.2])
def test_major_loop_width_is_hyst_width_of_the_stroke(width):
    # quasi-static ramps 0 -> 150 -> 0 -> 150 V (every play saturates at the reversals): the
    # major loop's width at 75 V, measured on the stack, is hyst_width of the stroke
    env = gym.make("smc_gym/Piezo1D-v0", load_cell=False, creep=0.0, hyst_width=width,
                   hyst_small=0.02 if width else 0.0, time_limit=10.0, **QUIET)
    env.reset(seed=0)
    p = env.unwrapped.params
    legs = [np.linspace(60, 0, 200), np.linspace(0, 150, 600), np.linspace(150, 0, 600),
            np.linspace(0, 150, 600)]
    branch = _branches(env, legs, 2)
    down, up = branch[2], branch[3]
    x_down = np.interp(75.0, down[::-1, 0], down[::-1, 1])
    x_up = np.interp(75.0, up[:, 0], up[:, 1])
    assert (x_down - x_up) / p.stroke == pytest.approx(width, abs=2e-3)
    if width:
        # the loop closes: the top and bottom of the major loop are the same on every pass
        assert branch[1][-1, 1] == pytest.approx(branch[3][-1, 1], abs=1e-10)


@pytest.mark.parametrize("small", [0.01, 0.02, 0.03])
def test_a_small_loop_on_the_stack_is_hyst_small_of_its_swing(small):
    # quasi-static cycles of 3 V peak to peak about 60 V (the 2 % loop hyst_small is defined on,
    # anywhere in the range: the operator is rate-independent and translation-invariant once
    # every engaged play has reversed): the stack's own loop
    env = gym.make("smc_gym/Piezo1D-v0", load_cell=False, creep=0.0, hyst_small=small,
                   time_limit=10.0, **QUIET)
    env.reset(seed=0)
    legs = [np.linspace(60, 58.5, 60), np.linspace(58.5, 61.5, 120), np.linspace(61.5, 58.5, 120),
            np.linspace(58.5, 61.5, 120)]
    branch = _branches(env, legs, 3)
    down, up = branch[2], branch[3]
    x_down = np.interp(60.0, down[::-1, 0], down[::-1, 1])
    x_up = np.interp(60.0, up[:, 0], up[:, 1])
    swing = up[:, 1].max() - up[:, 1].min()
    assert (x_down - x_up) / swing == pytest.approx(small, rel=0.05)


def test_hysteresis_grows_with_the_loop_as_the_tutorial_says():
    """From the small-signal 2 % to the large-signal 12 %, monotonically in the amplitude (the
    closed form of ``loop_width`` is the operator's own loop, checked by ``pi_apply``)."""
    p0, r, w = pi_operator(0.12, 0.02, 150.0)
    amps = np.array([0.5, 1.5, 3.0, 10.0, 30.0, 75.0])
    rel = np.array([loop_width(p0, r, w, a) for a in amps])
    assert (np.diff(rel) > 0).all()
    assert rel[1] == pytest.approx(0.02) and 0.10 < rel[-1] < 0.15
    for amp in (0.3, 4.0, 25.0):
        t = np.linspace(0, 6 * np.pi, 6001)
        u = 75.0 - amp * np.cos(t)
        y = pi_apply(p0, r, w, np.concatenate([np.linspace(0, 75.0 - amp, 100), u]))[100:]
        uc, yc = u[4000:], y[4000:]
        gap = np.interp(75.0, uc[1000:][::-1], yc[1000:][::-1]) - np.interp(75.0, uc[:1001],
                                                                            yc[:1001])
        assert gap / (yc.max() - yc.min()) == pytest.approx(loop_width(p0, r, w, amp), rel=1e-3)


# --- the Prandtl-Ishlinskii operator ------------------------------------------------------------

@pytest.mark.parametrize("width,small", [(0.12, 0.02), (0.16, 0.01), (0.25, 0.05), (0.04, 0.03)])
def test_pi_inverse_composes_to_the_identity(width, small):
    p0, r, w = pi_operator(width, small, 150.0)
    assert p0 > 0 and (w >= 0).all()
    rng = np.random.default_rng(1)
    # a random walk with reversals of every size, inside and beyond the thresholds
    v = np.cumsum(rng.normal(0, 4.0, 3000)) % 180.0 - 30.0
    ip0, ir, iw = pi_inverse(p0, r, w)
    assert (np.diff(ir) > 0).all()
    np.testing.assert_allclose(pi_apply(ip0, ir, iw, pi_apply(p0, r, w, v)), v, atol=1e-9)
    np.testing.assert_allclose(pi_apply(p0, r, w, pi_apply(ip0, ir, iw, v)), v, atol=1e-9)


def test_pi_operator_properties():
    p0, r, w = pi_operator(0.0, 0.0, 150.0)
    assert p0 == 1.0 and not w.any()  # no hysteresis: H[V] = V
    p0, r, w = pi_operator(0.12, 0.02, 150.0)
    up = pi_apply(p0, r, w, np.linspace(0, 150, 301))
    assert up[-1] == pytest.approx(150.0)  # the virgin curve ends at v_max: stroke at 150 V
    assert (np.diff(up) > 0).all()  # monotone, hence invertible
    # rate independence: the output at the same input points does not depend on the sampling
    fine = pi_apply(p0, r, w, np.linspace(0, 150, 3001))[::10]
    np.testing.assert_allclose(fine, up, atol=1e-12)
    # every scenario's hysteresis keeps a positive slope after reversal (validated at p0 >= 0.05)
    from smc_gym.piezo.scenarios import SCENARIOS

    for sc in SCENARIOS:
        if "hyst_width" in sc.ranges:
            wr, sr = sc.ranges["hyst_width"], sc.ranges["hyst_small"]
            for width in (wr.low, wr.high):
                for small in (sr.low, sr.high):  # every corner has non-negative weights
                    p0, _, w = pi_operator(width, small, 150.0)
                    assert p0 > 0.1 and (w >= 0).all()
    with pytest.raises(ConfigError, match=r"hyst_small = 0.005 is below .* accepted: "
                                          r"hyst_small >= 0.0146"):
        PiezoParams(hyst_width=0.2, hyst_small=0.005)
    with pytest.raises(ValueError, match="p0 = -0.010 < 0.05"):  # beyond the fields' ranges
        pi_operator(0.25, 0.3, 150.0)


def test_kernel_hysteresis_is_the_pi_operator():
    # each command held for 5 ms, so the stack settles: the free displacement is then d_eff
    # times the PI operator of the stack voltages at the step ends (within a step the voltage
    # moves monotonically, so the plays depend only on its end value), creep off
    env = gym.make("smc_gym/Piezo1D-v0", load_cell=False, creep=0.0, **QUIET)
    env.reset(seed=0)
    p = env.unwrapped.params
    p0, r, w = hysteresis_of(p)
    rng = np.random.default_rng(2)
    volts, xs = [0.0, p.v_mid], []
    for _ in range(100):
        a = np.array([rng.uniform(-1, 1)], np.float32)
        for _ in range(5):
            info = env.step(a)[4]
            volts.append(info["v_stack"])
        xs.append(info["x"])
    x_static = p.d_eff * pi_apply(p0, r, w, np.array(volts))[6::5]
    np.testing.assert_allclose(xs, x_static, atol=1e-11)


# --- convergence -----------------------------------------------------------------------------

@pytest.mark.parametrize("scenario,sim_dt", [("nominal", 5e-5), ("paper", 1e-5)])
def test_halving_sim_dt_changes_a_closed_loop_trajectory_below_a_nanometre(scenario, sim_dt):
    # without quantisation: a closed loop on 3 nm LSBs amplifies any change to an LSB
    env = dict(QUIET, time_limit=2.0)
    a = run_episode("piezo", "smc", scenario, 0, {**env, "sim_dt": sim_dt})
    b = run_episode("piezo", "smc", scenario, 0, {**env, "sim_dt": sim_dt / 2})
    assert a.signals["t"][-1] == pytest.approx(2.0)
    assert np.max(np.abs(a.signals["x"] - b.signals["x"])) < 1e-9
    assert np.max(np.abs(a.signals["f_env"] - b.signals["f_env"])) < 0.05


def test_load_force_is_never_negative():
    P = ph.pack_params(PiezoParams())
    assert ph.load_force(P, 19.6e-6, -1.0) == 0.0  # separating fast: the cell cannot pull
    assert ph.load_force(P, 19.4e-6, 0.0) == 0.0
    assert ph.load_force(P, 20.5e-6, 0.0) == pytest.approx(20.0)


@pytest.mark.parametrize("w2,c,dt", [(5.7e9, 1.5e4, 5e-5), (5.7e9, 0.0, 1e-5),
                                     (1.6e13, 1.26e8, 5e-5), (4.0, 4.0, 0.3), (1e4, 300.0, 1e-3)])
def test_transition_matrix_is_the_matrix_exponential(w2, c, dt):
    # under-, over- and critically damped, and an overdamped case whose cosh alone overflows
    from scipy.linalg import expm

    want = expm(np.array([[0.0, 1.0], [-w2, -c]]) * dt)
    got = np.array(ph.transition(w2, c, dt)).reshape(2, 2)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


@pytest.mark.parametrize("extreme", [dict(zeta=10.0, f_res=1e6), dict(zeta=0.0),
                                     dict(f_res=100.0, sim_dt=1e-3)])
def test_extreme_mechanics_stay_finite(extreme):
    env = gym.make("smc_gym/Piezo1D-v0", time_limit=0.2, **extreme)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        obs, r, term, _, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        assert np.isfinite(obs).all() and np.isfinite(r) and not term
