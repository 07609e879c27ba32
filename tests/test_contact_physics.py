"""Physics of the contact task against closed forms and convergence (paper Sec. 3.2, eq. 10)."""

import gymnasium as gym
import numpy as np
import pytest

from smc_gym import kernel
from smc_gym.agents.core.rollout import run_episode
from smc_gym.baselines import make_controller
from smc_gym.contact import physics as ph
from smc_gym.contact.params import ContactNominal, ContactParams
from smc_gym.contact.sim import ContactSim
from smc_gym.metrics import contact_sample_errors

FRICTIONLESS = dict(friction=False, disturbance=False, obstacle=False, param_variation=False)


def _rollout_const(action: float, steps: int, **kw) -> list[dict]:
    env = gym.make("smc_gym/Contact1D-v0", scenario="nominal", **kw)
    env.reset(seed=0)
    infos = []
    for _ in range(steps):
        infos.append(env.step(np.array([action], np.float32))[4])
    return infos


@pytest.mark.parametrize("sim_dt", [1e-4, 5e-5, 2e-4])
def test_free_motion_matches_closed_form(sim_dt):
    # Frictionless plant with constant u: x = a t^2 / 2, v = a t, a = kt0 u / m0. Velocity
    # Verlet is exact for a constant force, so only rounding separates the two.
    p = ContactParams()
    action = 1 / 64  # exact in float32
    a = p.kt0 * p.u_max * action / p.m0
    infos = _rollout_const(action, 500, sim_dt=sim_dt, **FRICTIONLESS)
    t = np.array([i["t"] for i in infos])
    x = np.array([i["x"] for i in infos])
    v = np.array([i["v"] for i in infos])
    np.testing.assert_allclose(v, a * t, rtol=1e-9)
    np.testing.assert_allclose(x, 0.5 * a * t**2, rtol=1e-9, atol=1e-15)
    assert x[-1] > 0.5  # it really moved


@pytest.mark.parametrize("scenario,sim_dt", [("paper-limit12", 1e-5), ("nominal-limit12", 1e-4)])
def test_halving_sim_dt_changes_2s_trajectory_below_1e4_m(scenario, sim_dt):
    a = run_episode("contact", "smc", scenario, 0, env_overrides={"sim_dt": sim_dt})
    b = run_episode("contact", "smc", scenario, 0, env_overrides={"sim_dt": sim_dt / 2})
    assert a.signals["t"][-1] == pytest.approx(2.0)
    assert np.max(np.abs(a.signals["x"] - b.signals["x"])) < 1e-4


def test_contact_force_is_never_negative():
    P = ph.pack_params(ContactParams())
    # Penetrating but separating fast: the spring-damper sum is negative, the wall cannot pull.
    assert ph.contact_force(P, 0.151, -5.0, 0.15, 0.0) == 0.0
    assert ph.contact_force(P, 0.149, 0.0, 0.15, 0.0) == 0.0
    assert ph.contact_force(P, 0.16, 0.0, 0.15, 0.0) == pytest.approx(10.0)
    traj = run_episode("contact", "relay", "paper-limit12", 0)  # violent contact transitions
    s = traj.signals
    assert (s["f_env"] >= 0).all()
    assert (s["f_env"][s["x"] <= s["x_env"]] == 0).all()
    assert (s["f_env"] > 0).mean() > 0.2  # the test did exercise contact


def test_stiction_holds_below_breakaway_and_slides_above():
    # Our reading of Sec. 3.2: at rest the mass sticks while |K_t u| < F_s = 15 N.
    kt0 = ContactParams().kt0
    no_dis = dict(disturbance=False, obstacle=False, param_variation=False)
    below = 14.0 / (kt0 * 100.0)
    infos = _rollout_const(below, 200, **no_dis)
    assert all(i["x"] == 0.0 and i["v"] == 0.0 for i in infos)
    above = 16.0 / (kt0 * 100.0)
    infos = _rollout_const(above, 200, **no_dis)
    assert infos[-1]["x"] > 0 and infos[-1]["v"] > 0


def test_sliding_friction_is_stribeck_plus_viscous():
    # The half kick the kernel runs, with the packed friction columns.
    p = ContactParams()
    P = ph.pack_params(p)
    m, dt = 0.1, 1e-6
    for v in (0.05, 0.5, 2.0):
        expected = (p.fric_coulomb + (p.fric_static - p.fric_coulomb) * np.exp(-5 * v)
                    + 0.5 * v)
        assert -(ph.kick(P, v, 0.0, dt / m) - v) * m / dt == pytest.approx(expected, rel=1e-6)
        assert -(ph.kick(P, -v, 0.0, dt / m) + v) * m / dt == pytest.approx(-expected, rel=1e-6)
    # friction stops a slow mass rather than reversing it within a kick
    assert ph.kick(P, 1e-6, 0.0, 1e-3 / m) == 0.0
    # at rest: stuck below the breakaway level, breaking away at F_s above it
    assert ph.kick(P, 0.0, 14.9, dt / m) == 0.0
    assert ph.kick(P, 0.0, 16.0, dt / m) == pytest.approx((16.0 - 15.0) * dt / m)


def test_switches_fold_into_the_packed_columns():
    # What mass_and_force (the kernel's every-force-but-friction) sees at t = 0, where
    # cos = 1 and sin = 0 for every phase (and the obstacle's phase is 0 by default).
    on = ph.pack_params(ContactParams(obstacle=False))
    off = ph.pack_params(ContactParams(obstacle=False, param_variation=False, disturbance=False))
    at_0 = (1.0, 1.0, 1.0, 0.0, 0.0, 1.0)  # c_m, c_kt, c_d1, s_d2, s_xe, c_xe
    m, f = ph.mass_and_force(on, 10.0, 0.0, 0.0, *at_0)
    assert m == pytest.approx(0.125)                 # 0.1 (1 + 0.25 cos 0)
    assert f == pytest.approx(0.768 * 10.0 - 30.0)   # 0.64 (1 + 0.2) u - 15 (1 + 1 + 0)
    m, f = ph.mass_and_force(off, 10.0, 0.0, 0.0, *at_0)
    assert (m, f) == (pytest.approx(0.1), pytest.approx(6.4))
    scaled = ph.pack_params(ContactParams(mass_scale=1.5, gain_scale=0.5))
    assert scaled[ph.M0] == pytest.approx(0.15) and scaled[ph.KT0] == pytest.approx(0.32)


def _quadrature(p: ContactParams, m_amp: float, u: float, t_end: float, n: int = 2_000_001):
    """x(t), v(t) of m(t) v' = K_t(t) u - F_dis(t) (no friction, no obstacle) by the
    trapezoid rule on a fine grid, with mass amplitude ``m_amp``."""
    from scipy.integrate import cumulative_trapezoid

    t = np.linspace(0.0, t_end, n)
    m = p.m0 * (1 + m_amp * np.cos(p.m_var_freq * t))
    kt = p.kt0 * (1 + p.kt_var_amp * np.cos(p.kt_var_freq * t))
    dis = p.dis_amp * (1 + np.cos(p.dis_w1 * t) + np.sin(p.dis_w2 * t))
    v = cumulative_trapezoid((kt * u - dis) / m, t, initial=0.0)
    return t, cumulative_trapezoid(v, t, initial=0.0), v


def test_doubling_the_packed_mass_amplitude_changes_the_trajectory_as_predicted():
    # The kernel's time-varying terms (rotated phases, mass, gain, disturbance) against a
    # quadrature of the same ODE, for the packed mass amplitude and for twice it.
    p = ContactParams(friction=False, obstacle=False)
    action = 15 / 64  # K_t u about the mean disturbance: the mass stays near the start
    t_end = 1.0
    runs = {}
    for factor in (1.0, 2.0):
        sim = ContactSim(1, p.control_dt, p.n_substeps, 0)
        sim.reset(np.zeros(1, dtype=np.int64), [p], np.array([1], dtype=np.uint64))
        sim.P[0, ph.M_AMP] *= factor
        sim.P[0, ph.X_LIMIT] = np.inf  # the disturbance swings the free mass by about 1 m
        rows = []
        for _ in range(int(round(t_end / p.control_dt))):
            sim.step(np.array([action]))
            assert sim.failure[0] == 0
            rows.append(sim.sig[0, [ph.S_T, ph.S_X, ph.S_V]].copy())
        t, x, v = np.array(rows).T
        tq, xq, vq = _quadrature(p, factor * p.m_var_amp, p.u_max * action, t_end)
        # Verlet's second-order error at sim_dt = 1e-4 s is 4e-6 m and 2e-5 m/s here (it falls
        # 100-fold at sim_dt = 1e-5 s); swapping the amplitudes would miss by 0.1 m
        np.testing.assert_allclose(x, np.interp(t, tq, xq), rtol=0, atol=1e-5)
        np.testing.assert_allclose(v, np.interp(t, tq, vq), rtol=0, atol=5e-5)
        runs[factor] = x
    assert np.max(np.abs(runs[2.0] - runs[1.0])) > 0.1


def test_counter_noise_is_standard_normal_and_keyed():
    draws = np.array([kernel.gauss(np.uint64(7), k, 0) for k in range(20000)])
    assert abs(draws.mean()) < 0.03 and abs(draws.std() - 1) < 0.03
    other = np.array([kernel.gauss(np.uint64(8), k, 0) for k in range(200)])
    assert not np.array_equal(draws[:200], other)
    assert kernel.gauss(np.uint64(7), 5, 1) == kernel.gauss(np.uint64(7), 5, 1)


def test_layouts_are_numbered_from_their_names():
    for layout in (ph.PARAMS, ph.STATE):
        kernel.check_columns(layout, vars(ph))
    assert ph.N_PARAMS == len(ph.PARAMS) and ph.pack_params(ContactParams()).shape == (ph.N_PARAMS,)
    with pytest.raises(RuntimeError, match="column B is 0, its place in the layout is 1"):
        kernel.check_columns(("A", "B"), {"A": 0, "B": 0})


# --- reward: the metric's per-sample errors, bounded per step -----------------------------------

def huber(q: float) -> float:
    """q^2 within one scale, linear beyond (the documented per-step cost shape)."""
    q = abs(q)
    return q * q if q <= 1.0 else 2.0 * q - 1.0


def _expected_cost(info: dict, p: ContactParams, da: float) -> float:
    """The step cost recomputed from the step's info signals (see ContactParams, reward)."""
    e_pos, exceed, deficit = contact_sample_errors(
        info["t"], info["x"], info["x_ref"], info["x_env"], info["f_env"], info["f_ref"],
        info["f_star"], p.obstacle)
    j = (p.w_track * huber(e_pos / p.track_scale)
         + p.w_force * huber((exceed + deficit) / p.force_scale) + p.w_rate * da**2)
    return min(j, p.step_cost_max)


def _smc_episode(scenario: str, seed: int, **kw):
    """SMC plus a random action now and then; yields (info, reward, da, env params) per step."""
    env = gym.make("smc_gym/Contact1D-v0", scenario=scenario, **kw)
    ctrl = make_controller("contact", "smc", env.unwrapped.nominal, 1)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    prev, done = 0.0, False
    while not done:
        a = ctrl.act(obs[None])[0] if rng.random() < 0.9 else rng.uniform(-1, 1, 1)
        a = np.clip(a, -1, 1).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        yield info, r, float(a[0]) - prev, env.unwrapped.params, term
        prev, done = float(a[0]), term or trunc


@pytest.mark.parametrize("scenario,kw", [
    ("nominal-limit12", {}),                  # deficit and exceedance under a limit
    ("nominal", {}),                          # overshoot past x_ref in contact, no limit
    ("randomized", {"track_scale": 1e-4}),    # sampled parameters; steps at the bound
])
def test_step_reward_is_the_bounded_metric_cost(scenario, kw):
    seen = {"e_pos": 0, "exceed": 0, "deficit": 0, "bounded": 0}
    for seed in (0, 1):
        for info, r, da, p, term in _smc_episode(scenario, seed, **kw):
            assert not term
            assert r == pytest.approx(-_expected_cost(info, p, da), rel=1e-12, abs=1e-300)
            e_pos, exceed, deficit = contact_sample_errors(
                info["t"], info["x"], info["x_ref"], info["x_env"], info["f_env"],
                info["f_ref"], info["f_star"], p.obstacle)
            seen["e_pos"] += e_pos != 0
            seen["exceed"] += exceed > 0
            seen["deficit"] += deficit > 0
            seen["bounded"] += r == -p.step_cost_max
    assert seen["e_pos"] > 100  # the test exercised every term
    if scenario == "nominal-limit12":
        assert seen["exceed"] > 0 and seen["deficit"] > 0
    if "track_scale" in kw:
        assert seen["bounded"] > 0


def test_f_star_is_the_reachable_force_target():
    # min(f_ref, k_env max(0, x_ref - x_env), max(0, K_t(t) u_max - F_dis(t) - F_c)), with the
    # true parameters: gain_scale and the time variation in K_t.
    n_limited = n_reach = 0
    for scenario in ("nominal-limit12", "randomized"):
        for info, _, _, p, _ in _smc_episode(scenario, 3, gain_scale=0.5):
            t = info["t"]
            kt = p.kt0 * p.gain_scale * (1 + p.kt_var_amp * np.cos(p.kt_var_freq * t))
            dis = p.dis_amp * (1 + np.cos(p.dis_w1 * t) + np.sin(p.dis_w2 * t))
            reach = max(0.0, kt * p.u_max - dis - p.fric_coulomb)
            want = min(info["f_ref"], p.env_stiffness * max(0.0, info["x_ref"] - info["x_env"]),
                       reach)
            assert np.isfinite(info["f_star"])
            assert info["f_star"] == pytest.approx(want, rel=1e-9, abs=1e-9)
            n_limited += want == info["f_ref"] and want > 0
            n_reach += want == reach and want > 0
    assert n_limited > 0 and n_reach > 0  # both caps were active somewhere


def test_failure_costs_the_worst_rest_of_the_episode():
    # Full thrust out of a small workspace: a failure at step k (counted after the step) is
    # -step_cost_max (2 max_steps - k + 1): more than the rest of the episode at the worst
    # bounded step cost could lose, and a return below any surviving episode's.
    env = gym.make("smc_gym/Contact1D-v0", scenario="nominal", x_limit=0.05, obstacle=False)
    env.reset(seed=0)
    p = env.unwrapped.params
    ret, k = 0.0, 0
    while True:
        _, r, term, trunc, info = env.step(np.ones(1, np.float32))
        k += 1
        assert not trunc
        if term:
            break
        ret += r
        assert -p.step_cost_max <= r <= 0
    assert env.unwrapped.failures[info["failure"]] == "left the workspace |x| > x_limit"
    assert r == -p.step_cost_max * (2 * p.max_steps - k + 1)
    assert ret + r < -p.step_cost_max * p.max_steps


def test_non_finite_state_freezes_at_the_last_finite_state_at_rest():
    p = ContactParams(obstacle=False)
    sim = ContactSim(1, p.control_dt, p.n_substeps, 0)
    sim.reset(np.zeros(1, dtype=np.int64), [p], np.array([1], dtype=np.uint64))
    for _ in range(50):
        sim.step(np.array([0.5]))
    last = dict(zip(ph.SIGNALS, sim.sig[0]))
    assert last["x"] != 0.0
    sim.P[0, ph.U_MAX] = np.inf  # an infinite actuator force
    sim.step(np.array([0.5]))
    assert ph.FAILURES[sim.failure[0]] == "non-finite state"
    assert sim.reward[0] == -p.step_cost_max * (2 * p.max_steps - 51 + 1)
    sig = dict(zip(ph.SIGNALS, sim.sig[0]))
    assert sig["x"] == last["x"] and sig["v"] == 0.0 and sig["u"] == 0.0
    assert np.all(np.isfinite(sim.state)) and np.all(np.isfinite(sim.obs))
    assert all(np.isfinite(v) for name, v in sig.items() if name != "f_ref")


@pytest.mark.parametrize("cols", [{"TRACK_SCALE": 1e-12}, {"FORCE_SCALE": 1e-12},
                                  {"TRACK_SCALE": 1e-300, "W_TRACK": 0.0}])
def test_reward_is_finite_and_bounded_whatever_the_scales(cols):
    # The parameter ranges keep the scales sensible; the kernel does not rely on them: the
    # scales are written into the packed parameters directly.
    p = ContactParams(force_limit=12.0)
    sim = ContactSim(1, p.control_dt, p.n_substeps, 0)
    sim.reset(np.zeros(1, dtype=np.int64), [p], np.array([1], dtype=np.uint64))
    for name, value in cols.items():
        sim.P[0, getattr(ph, name)] = value
    ctrl = make_controller("contact", "smc", ContactNominal.from_params(p), 1)
    rng = np.random.default_rng(0)
    rewards = []
    for _ in range(p.max_steps):
        a = np.clip(ctrl.act(sim.obs).reshape(1) + rng.normal(0, 0.3, 1), -1, 1)
        sim.step(a)
        rewards.append(sim.reward[0])
        assert sim.failure[0] == 0
    rewards = np.array(rewards)
    assert np.all(np.isfinite(rewards))
    assert np.all((rewards <= 0) & (rewards >= -p.step_cost_max))
    if cols.get("W_TRACK") == 0.0:  # a zero weight is no cost, not an overflowed one
        assert (rewards > -p.step_cost_max).all()
    else:
        assert (rewards == -p.step_cost_max).any()


# --- error channels of the observation ------------------------------------------------------------

@pytest.mark.parametrize("scenario,kw", [("nominal-limit12", {}), ("nominal", {}),
                                         ("randomized", {"delay_steps": 2})])
def test_error_channels_are_reference_minus_measurement(scenario, kw):
    idx = {name: i for i, (name, _) in enumerate(ph.OBS_FIELDS)}
    assert [name for name, _ in ph.OBS_FIELDS][-3:] == ["e_x", "e_v", "e_f"]  # appended
    env = gym.make("smc_gym/Contact1D-v0", scenario=scenario, **kw)
    ctrl = make_controller("contact", "smc", env.unwrapped.nominal, 1)
    obs, _ = env.reset(seed=2)
    rows = [obs]
    for _ in range(1000):
        obs, _, term, trunc, _ = env.step(ctrl.act(obs[None])[0].astype(np.float32))
        rows.append(obs)
        assert not (term or trunc)
    o = np.array(rows, dtype=np.float64)
    d = {name: o[:, idx[name]] * scale for name, scale in ph.OBS_FIELDS}
    limit = d["limit"] == 1.0
    np.testing.assert_allclose(d["e_x"], d["x_ref"] - d["x"], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(d["e_v"], d["v_ref"] - d["v"], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(d["e_f"][limit], (d["f_ref"] - d["f_env"])[limit], rtol=1e-6,
                               atol=1e-5)
    assert np.all(d["e_f"][~limit] == 0.0)
    if scenario.startswith("nominal"):
        assert limit.all() == (scenario == "nominal-limit12") and limit.any() == limit.all()
    assert np.all((o >= ph.OBS_LOW) & (o <= ph.OBS_HIGH)) and ph.OBS_LOW.shape == (ph.OBS_DIM,)
