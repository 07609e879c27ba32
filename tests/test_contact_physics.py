"""Physics of the contact task against closed forms and convergence (paper Sec. 3.2, eq. 10)."""

import gymnasium as gym
import numpy as np
import pytest

from agents.rollout import run_episode
from smc_gym.contact import physics as ph
from smc_gym.contact.params import ContactParams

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
    p = ContactParams()
    P = ph.pack_params(p)
    m, dt = 0.1, 1e-6
    for v in (0.05, 0.5, 2.0):
        dv = ph.friction_accel(P, m, v, 0.0, dt) - v
        expected = (p.fric_coulomb + (p.fric_static - p.fric_coulomb) * np.exp(-5 * v)
                    + 0.5 * v)
        assert -dv * m / dt == pytest.approx(expected, rel=1e-6)
    # friction stops a slow mass rather than reversing it within a substep
    assert ph.friction_accel(P, m, 1e-6, 0.0, 1e-3) == 0.0


def test_param_variation_switch():
    on = ph.pack_params(ContactParams())
    off = ph.pack_params(ContactParams(param_variation=False))
    ts = np.linspace(0, 1, 7)
    assert {ph.mass(off, t) for t in ts} == {0.1}
    assert {ph.gain(off, t) for t in ts} == {0.64}
    assert ph.mass(on, 0.0) == pytest.approx(0.125)  # 0.1 (1 + 0.25 cos 0)
    assert ph.gain(on, 0.0) == pytest.approx(0.768)  # 0.64 (1 + 0.2)
    assert ph.disturbance(on, 0.0) == pytest.approx(30.0)  # 15 (1 + 1 + 0)


def test_counter_noise_is_standard_normal_and_keyed():
    draws = np.array([ph.gauss(np.uint64(7), k, 0) for k in range(20000)])
    assert abs(draws.mean()) < 0.03 and abs(draws.std() - 1) < 0.03
    other = np.array([ph.gauss(np.uint64(8), k, 0) for k in range(200)])
    assert not np.array_equal(draws[:200], other)
    assert ph.gauss(np.uint64(7), 5, 1) == ph.gauss(np.uint64(7), 5, 1)
