"""Physics of the bilateral task: the kernel against hand-derived behaviour."""

from __future__ import annotations

import numpy as np
import pytest

from smc_gym.bilateral import physics as ph
from smc_gym.bilateral.params import PULLEY_RADIUS, BilateralNominal, BilateralParams
from smc_gym.bilateral.scenarios import SCENARIOS
from smc_gym.bilateral.sim import BilateralSim

#: index of each field in one side's observation, and the offset of the slave's side
F = {name: i for i, (name, _) in enumerate(ph.SIDE_OBS_FIELDS)}
S = ph.SIDE_OBS_DIM


def run(params: BilateralParams, action=(0.0, 0.0), steps: int | None = None, key: int = 7):
    sim = BilateralSim(1, params.control_dt, params.n_substeps, params.delay_steps)
    sim.reset(np.zeros(1, dtype=np.int64), [params], np.array([key], dtype=np.uint64))
    a = np.array([action], dtype=np.float64)
    rows, obs = [sim.sig[0].copy()], [sim.obs[0].copy()]
    for _ in range(steps or params.max_steps):
        sim.step(a)
        rows.append(sim.sig[0].copy())
        obs.append(sim.obs[0].copy())
    return np.array(rows), np.array(obs), sim


def test_bench_constants_follow_sec_3_4():
    p = BilateralParams()
    assert p.m_m0 == pytest.approx(831e-7 / PULLEY_RADIUS**2)      # J / r^2 = 0.831 kg
    assert p.f_max_m == pytest.approx(0.085 * 10.0 / PULLEY_RADIUS)  # K_T i_max / r = 85 N
    assert p.enc_res == pytest.approx(2 * np.pi * PULLEY_RADIUS / 40_000)
    assert p.control_dt == 1e-3


def test_free_slave_accelerates_as_newton_says():
    p = BilateralParams(friction=False, wall=False, enc_res=0.0, noise_f=0.0)
    sig, _, _ = run(p, action=(0.0, 0.1), steps=100)
    t = sig[:, ph.S_T]
    a = 0.1 * p.f_max_s / p.m_s0
    np.testing.assert_allclose(sig[:, ph.S_VS], a * t, rtol=1e-9, atol=1e-12)
    # semi-implicit Euler: x is a t^2 / 2 to first order in sim_dt
    np.testing.assert_allclose(sig[-1, ph.S_XS], 0.5 * a * t[-1] ** 2, rtol=1e-3)


def test_operator_force_includes_hand_mass():
    # Master pushed by its motor with the operator at rest (x_d = 0 until op_start): the hand
    # is dragged along, so f_h = -k_h x_m - b_h v_m - m_h a_m.
    p = BilateralParams(friction=False, wall=False, enc_res=0.0, noise_f=0.0, op_start=10.0,
                        time_limit=20.0)
    sig, _, _ = run(p, action=(0.05, 0.0), steps=20)
    x, v = sig[-1, ph.S_XM], sig[-1, ph.S_VM]
    f_m = 0.05 * p.f_max_m
    a = (f_m - p.k_h * x - p.b_h * v) / (p.m_m0 + p.m_h)
    assert sig[-1, ph.S_FH] == pytest.approx(-p.k_h * x - p.b_h * v - p.m_h * a, rel=1e-3)


def test_wall_pushes_never_pulls():
    p = SCENARIOS.get("sponge").base({"friction": False, "noise_f": 0.0})
    assert ph.wall_force(ph.pack_params(p), p.x_w - 1e-3, 1.0) == 0.0
    assert ph.wall_force(ph.pack_params(p), p.x_w + 1e-3, 0.0) == pytest.approx(p.k_e * 1e-3)
    assert ph.wall_force(ph.pack_params(p), p.x_w + 1e-6, -10.0) == 0.0  # leaving fast


def test_steel_holds_the_slave_at_the_wall():
    p = SCENARIOS.get("steel").base({"noise_f": 0.0})
    sig, _, _ = run(p, action=(0.0, 0.2), steps=3000)  # 17 N; bounces die out in ~2 s
    assert sig[-1, ph.S_XS] == pytest.approx(p.x_w + 0.2 * p.f_max_s / p.k_e, abs=2e-6)
    assert sig[-1, ph.S_FE] == pytest.approx(0.2 * p.f_max_s - p.fric_c_s, abs=0.6)


def test_friction_sticks_below_breakaway():
    p = BilateralParams(wall=False, op_start=10.0, time_limit=20.0)
    below = 0.9 * p.fric_breakaway * p.fric_c_s / p.f_max_s
    sig, _, _ = run(p, action=(0.0, below), steps=50)
    assert np.all(sig[:, ph.S_XS] == 0.0)
    sig, _, _ = run(p, action=(0.0, 1.2 * p.fric_breakaway * p.fric_c_s / p.f_max_s), steps=50)
    assert sig[-1, ph.S_XS] > 0.0


def test_encoder_quantises_and_velocity_is_backward_difference():
    p = BilateralParams(wall=False, noise_f=0.0)
    sig, obs, _ = run(p, action=(0.0, 0.05), steps=50)
    x_meas = obs[:, S + F['x_own']] * 0.1  # slave's own position
    counts = x_meas / p.enc_res
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-3)  # float32 observation
    assert np.max(np.abs(x_meas - sig[:, ph.S_XS])) <= 0.5 * p.enc_res + 1e-8
    v_meas = obs[1:, S + F['v_own']]
    np.testing.assert_allclose(v_meas, np.diff(x_meas) / p.control_dt, rtol=1e-4, atol=1e-5)


def test_channel_delay_each_way():
    p = BilateralParams(wall=False, noise_f=0.0, delay_steps=3)
    sig, obs, _ = run(p, action=(0.02, 0.04), steps=40)
    x_m_own = obs[:, F["x_own"]]                # master's own x
    x_m_at_slave = obs[:, S + F["x_remote"]]    # master's x as the slave receives it
    x_s_own, x_s_at_master = obs[:, S + F["x_own"]], obs[:, F["x_remote"]]
    np.testing.assert_array_equal(x_m_at_slave[3:], x_m_own[:-3])
    np.testing.assert_array_equal(x_s_at_master[3:], x_s_own[:-3])
    assert np.all(x_m_at_slave[:4] == x_m_own[0])  # before t = 0 reads as the first sample


def test_operator_motion_moves_in_holds_withdraws():
    p = BilateralParams()
    P = ph.pack_params(p)
    t0, t1 = p.op_start, p.op_start + p.op_move
    t2, t3 = t1 + p.op_press, t1 + p.op_press + p.op_hold
    assert ph.operator_motion(P, 0.0) == (0.0, 0.0)
    assert ph.operator_motion(P, t1)[0] == pytest.approx(p.alpha * p.x_w)
    assert ph.operator_motion(P, 0.5 * (t2 + t3)) == (pytest.approx(p.x_hold), 0.0)
    assert ph.operator_motion(P, t3 + p.op_press + p.op_move + 0.01)[0] == pytest.approx(0.0)
    ts = np.linspace(0, p.time_limit, 3001)
    xs = np.array([ph.operator_motion(P, t)[0] for t in ts])
    vs = np.array([ph.operator_motion(P, t)[1] for t in ts])
    np.testing.assert_allclose(np.gradient(xs, ts), vs, atol=2e-3)  # v_d is x_d'
    assert t0 < t2


@pytest.mark.parametrize("shape", ["tap", "press_sine"])
def test_other_operator_shapes_are_consistent(shape):
    p = BilateralParams(op_shape=shape)
    P = ph.pack_params(p)
    ts = np.linspace(0, p.time_limit, 4001)
    xs = np.array([ph.operator_motion(P, t)[0] for t in ts])
    vs = np.array([ph.operator_motion(P, t)[1] for t in ts])
    np.testing.assert_allclose(np.gradient(xs, ts), vs, atol=5e-3)
    assert xs.max() > p.x_contact


def test_halving_sim_dt_changes_little():
    base = SCENARIOS.get("sponge").base({"noise_f": 0.0, "enc_res": 0.0, "time_limit": 1.5})
    fine = SCENARIOS.get("sponge").base({"noise_f": 0.0, "enc_res": 0.0, "time_limit": 1.5,
                                         "sim_dt": 5e-6})
    a, _, _ = run(base, action=(0.0, 0.0))
    b, _, _ = run(fine, action=(0.0, 0.0))
    assert np.max(np.abs(a[:, ph.S_XM] - b[:, ph.S_XM])) < 1e-4


def test_non_finite_state_freezes_at_the_last_finite_state_at_rest():
    p = BilateralParams(wall=False)
    sim = BilateralSim(1, p.control_dt, p.n_substeps, 0)
    sim.reset(np.zeros(1, dtype=np.int64), [p], np.array([1], dtype=np.uint64))
    for _ in range(30):
        sim.step(np.array([[0.05, 0.05]]))
    last = sim.sig[0].copy()
    assert last[ph.S_XS] != 0.0
    sim.P[0, ph.FMAX_S] = np.inf  # an infinite actuator force
    sim.step(np.array([[0.0, 0.5]]))
    assert ph.FAILURES[sim.failure[0]] == "non-finite state"
    assert np.all(np.isfinite(sim.sig)) and np.all(np.isfinite(sim.obs))
    assert sim.sig[0, ph.S_XM] == last[ph.S_XM] and sim.sig[0, ph.S_XS] == last[ph.S_XS]
    assert sim.sig[0, ph.S_VM] == sim.sig[0, ph.S_VS] == sim.sig[0, ph.S_US] == 0.0
    np.testing.assert_array_equal(sim.reward[0], -p.step_cost_max * (2 * p.max_steps - 31 + 1))


def test_sliding_friction_is_coulomb_plus_viscous():
    # The kicks the kernel runs, with the packed friction columns of each motor.
    p = BilateralParams(fric_c_m=0.3, fric_b_m=0.7)
    P = ph.pack_params(p)
    h = 1e-6
    for v in (0.01, 0.5):
        assert -(ph.kick_master(P, v, 0.0, h) - v) / h == pytest.approx(0.3 + 0.7 * v)
        assert -(ph.kick_master(P, -v, 0.0, h) + v) / h == pytest.approx(-0.3 - 0.7 * v)
        assert -(ph.kick_slave(P, v, 0.0, h) - v) / h == pytest.approx(
            p.fric_c_s + p.fric_b_s * v)
    breakaway = p.fric_breakaway * p.fric_c_m
    assert ph.kick_master(P, 0.0, 0.99 * breakaway, h) == 0.0
    assert ph.kick_master(P, 0.0, 2 * breakaway, h) == pytest.approx(breakaway * h)


def test_layouts_are_numbered_from_their_names():
    from smc_gym import kernel

    for layout in (ph.PARAMS, ph.STATE):
        kernel.check_columns(layout, vars(ph))
    assert ph.pack_params(BilateralParams()).shape == (ph.N_PARAMS,)
    P = ph.pack_params(BilateralParams(alpha=2.0, beta=0.5))
    assert (P[ph.ALPHA], P[ph.BETA], P[ph.X_CONTACT]) == (2.0, 0.5, 2.0 * 0.04)


# --- rewards: bounded per-step costs, failures cost the worst rest of the episode --------------

def huber(q: float) -> float:
    """q^2 within one scale, linear beyond (the documented per-step cost shape)."""
    q = abs(q)
    return q * q if q <= 1.0 else 2.0 * q - 1.0


def _costs(sig: np.ndarray, p: BilateralParams, da_m: float, da_s: float) -> np.ndarray:
    """(gym, master, slave) costs recomputed from one row of signals, each bounded."""
    pos_norm, force_norm = p.norms
    j_pos = p.w_pos * huber((sig[ph.S_XM] - p.alpha * sig[ph.S_XS]) / (p.pos_tol * pos_norm))
    j_force = p.w_force * huber((sig[ph.S_FH] - p.beta * sig[ph.S_FE])
                                / (p.force_tol * force_norm))
    rate_m, rate_s = p.w_rate * da_m**2, p.w_rate * da_s**2
    j = np.array([j_pos + j_force + rate_m + rate_s, j_force + p.w_shared * j_pos + rate_m,
                  j_pos + p.w_shared * j_force + rate_s])
    return np.minimum(j, p.step_cost_max)


@pytest.mark.parametrize("scenario,kw", [("sponge", {}), ("steel", {}),
                                         ("randomized", {"pos_tol": 1e-4})])
def test_step_rewards_are_the_bounded_costs(scenario, kw):
    from smc_gym.baselines import make_controller

    p = SCENARIOS.get(scenario).base(kw)
    sim = BilateralSim(1, p.control_dt, p.n_substeps, p.delay_steps)
    sim.reset(np.zeros(1, dtype=np.int64), [p], np.array([3], dtype=np.uint64))
    ctrl = make_controller("bilateral", "smc", BilateralNominal.from_params(p), 1)
    rng = np.random.default_rng(0)
    prev = np.zeros(2)
    n_bounded = 0
    for _ in range(p.max_steps):
        a = ctrl.act(sim.obs).reshape(2)
        if rng.random() < 0.1:
            a = rng.uniform(-1, 1, 2)
        a = np.clip(a, -1, 1)
        sim.step(a[None])
        assert sim.failure[0] == 0
        want = _costs(sim.sig[0], p, a[0] - prev[0], a[1] - prev[1])
        np.testing.assert_allclose(sim.reward[0, [ph.R_GYM, ph.R_MASTER, ph.R_SLAVE]], -want,
                                   rtol=1e-12, atol=1e-300)
        n_bounded += (want == p.step_cost_max).any()
        prev = a
    if "pos_tol" in kw:
        assert n_bounded > 0


def test_failure_costs_the_worst_rest_of_the_episode():
    p = BilateralParams(wall=False, x_limit=0.02, op_start=10.0, time_limit=20.0)
    sim = BilateralSim(1, p.control_dt, p.n_substeps, 0)
    sim.reset(np.zeros(1, dtype=np.int64), [p], np.array([1], dtype=np.uint64))
    k = 0
    while k < p.max_steps:
        sim.step(np.array([[0.0, 0.5]]))
        k += 1
        if sim.failure[0]:
            break
        assert np.all((sim.reward[0] <= 0) & (sim.reward[0] >= -p.step_cost_max))
    assert ph.FAILURES[sim.failure[0]] == "left the workspace |x| > x_limit"
    np.testing.assert_array_equal(sim.reward[0], -p.step_cost_max * (2 * p.max_steps - k + 1))


@pytest.mark.parametrize("cols", [{"POS_SCALE": 1e-12}, {"FORCE_SCALE": 1e-12},
                                  {"POS_SCALE": 1e-300, "W_POS": 0.0}])
def test_rewards_are_finite_and_bounded_whatever_the_scales(cols):
    # Written into the packed parameters: the field ranges would refuse these scales.
    p = SCENARIOS.get("sponge").base({"time_limit": 1.5})
    sim = BilateralSim(1, p.control_dt, p.n_substeps, 0)
    sim.reset(np.zeros(1, dtype=np.int64), [p], np.array([1], dtype=np.uint64))
    for name, value in cols.items():
        sim.P[0, getattr(ph, name)] = value
    rng = np.random.default_rng(0)
    rewards = []
    for _ in range(p.max_steps):
        sim.step(rng.uniform(-0.05, 0.05, (1, 2)))
        assert sim.failure[0] == 0
        rewards.append(sim.reward[0].copy())
    rewards = np.array(rewards)
    assert np.all(np.isfinite(rewards))
    assert np.all((rewards <= 0) & (rewards >= -p.step_cost_max))
    if "W_POS" not in cols:
        assert (rewards == -p.step_cost_max).any()


# --- error channels of the observation ------------------------------------------------------------

@pytest.mark.parametrize("delay", [0, 3])
def test_error_channels_are_the_transparency_errors_each_side_measures(delay):
    # Master: own x_m, f_h and the slave's delayed x_s, f_e; slave: the master's delayed x_m,
    # f_h and its own x_s, f_e. Same formula on both sides: e_pos = x_m - alpha x_s,
    # e_force = f_h - beta f_e.
    p = SCENARIOS.get("sponge").base({"alpha": 1.5, "beta": 0.5, "delay_steps": delay})
    _, obs, _ = run(p, action=(0.05, 0.1), steps=1500)
    sides = {"master": obs[:, :S], "slave": obs[:, S:]}
    d = {side: {name: o[:, F[name]].astype(np.float64) * scale
                for name, scale in ph.SIDE_OBS_FIELDS} for side, o in sides.items()}
    m, s = d["master"], d["slave"]
    pairs = {"master": ((m["x_own"], m["x_remote"]), (m["f_own"], m["f_remote"])),
             "slave": ((s["x_remote"], s["x_own"]), (s["f_remote"], s["f_own"]))}
    for side, ((x_m, x_s), (f_h, f_e)) in pairs.items():
        np.testing.assert_allclose(d[side]["e_pos"], x_m - p.alpha * x_s, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(d[side]["e_force"], f_h - p.beta * f_e, rtol=1e-6, atol=1e-5)
    assert np.abs(m["f_own"]).max() > 1.0 and np.abs(m["e_pos"]).max() > 1e-3  # not trivial
    if delay:
        assert not np.array_equal(m["e_pos"], s["e_pos"])  # each side sees its own picture
    low, high = ph.OBS_LOW, ph.OBS_HIGH
    assert low.shape == high.shape == (2 * S,) and np.all((obs >= low) & (obs <= high))
