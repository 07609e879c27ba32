"""Bilateral controllers: eq. 16-18 algebra, the measured SMC targets, halves, comparisons."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import smc_gym  # noqa: F401
from smc_gym.agents.core.rollout import run_episode
from smc_gym.baselines import CONTROLLERS, make_controller
from smc_gym.baselines.bilateral import (
    TUNED,
    BilateralSMC,
    SMCSide,
    make_side_controller,
)
from smc_gym.bilateral import SIDE_OBS_DIM, SIDE_OBS_FIELDS, SIDE_OBS_SCALE, BilateralNominal
from smc_gym.config import ConfigError

#: README / issue 3 targets, measured at control_dt = 1 ms.
TARGET = 0.05


def nominal() -> BilateralNominal:
    return gym.make("smc_gym/Bilateral1D-v0").unwrapped.nominal


def _side_obs(sig: dict[str, float], side: str) -> np.ndarray:
    """One side's scaled observation (layout of ``SIDE_OBS_FIELDS``) from true signals."""
    own, rem = (("x_m", "v_m", "f_h"), ("x_s", "v_s", "f_e")) if side == "master" else \
        (("x_s", "v_s", "f_e"), ("x_m", "v_m", "f_h"))
    value = {"x_own": sig[own[0]], "v_own": sig[own[1]], "f_own": sig[own[2]],
             "x_remote": sig[rem[0]], "v_remote": sig[rem[1]], "f_remote": sig[rem[2]],
             "alpha": sig["alpha"], "beta": sig["beta"], "prev_action": 0.0,
             "e_pos": sig["x_m"] - sig["alpha"] * sig["x_s"],
             "e_force": sig["f_h"] - sig["beta"] * sig["f_e"]}
    raw = [value[name] for name, _ in SIDE_OBS_FIELDS]  # a new field must be added above
    return (np.array(raw) / SIDE_OBS_SCALE).astype(np.float32)[None, :]


@pytest.mark.parametrize("alpha,beta", [(1.0, 1.0), (2.0, 0.5), (0.5, 3.0)])
def test_smc_halves_apply_eq18_to_the_eq6_channel_increments(alpha, beta):
    # Run the two halves for two samples and check that the force increments they apply map back
    # through eq. 17, f_x = Q_x (f_m/m_m - alpha f_s/m_s) and f_F = Q_m (f_m/m_m + beta f_s/m_s),
    # to the eq. 6 increments of the two channels, computed here from the manifolds of eq. 16.
    nom = nominal()
    p = TUNED
    T = nom.control_dt
    master, slave = (SMCSide(nom, side, 1, p) for side in ("master", "slave"))
    steps = [dict(x_m=0.010, v_m=0.02, f_h=1.0, x_s=0.009, v_s=0.01, f_e=0.5),
             dict(x_m=0.011, v_m=0.03, f_h=1.2, x_s=0.0095, v_s=0.02, f_e=0.4)]
    forces, sigmas = [], []
    for sig in steps:
        sig.update(alpha=alpha, beta=beta)
        f_m = master.act(_side_obs(sig, "master"))[0, 0] * nom.f_max_m
        f_s = slave.act(_side_obs(sig, "slave"))[0, 0] * nom.f_max_s
        forces.append((f_m, f_s))
        sigmas.append((p.Q_x * (sig["v_m"] - alpha * sig["v_s"])
                       + p.C_x * (sig["x_m"] - alpha * sig["x_s"]),
                       sig["f_h"] - beta * sig["f_e"]))
    (sx0, sf0), (sx1, sf1) = sigmas
    d_fx = -(p.lam_x / T) * ((1 + p.D_x * T) * sx1 - sx0)
    d_fF = (p.lam_F / T) * ((1 + p.D_F * T) * sf1 - sf0)
    d_fm, d_fs = forces[1][0] - forces[0][0], forces[1][1] - forces[0][1]
    assert abs(d_fm) > 1e-3 and abs(d_fs) > 1e-3 and max(map(abs, forces[1])) < 80  # no clipping
    m_m, m_s = nom.m_m0 + p.m_h_hat, nom.m_s0
    Q_m = master.q_m(np.array(alpha), np.array(beta))
    assert p.Q_x * (d_fm / m_m - alpha * d_fs / m_s) == pytest.approx(d_fx, rel=1e-5)
    assert Q_m * (d_fm / m_m + beta * d_fs / m_s) == pytest.approx(d_fF, rel=1e-5)


@pytest.mark.parametrize("scenario", ["sponge", "steel"])
@pytest.mark.parametrize("seed", [0, 1])
def test_smc_meets_the_transparency_targets(scenario, seed):
    m = run_episode("bilateral", "smc", scenario, seed).metrics()
    assert m["failed"] == 0.0
    assert m["pos_nrmse"] < TARGET
    assert m["force_nrmse"] < TARGET
    assert m["sat_frac_m"] == 0.0 and m["sat_frac_s"] == 0.0


def test_smc_is_transparent_in_free_motion():
    m = run_episode("bilateral", "smc", "free", 0).metrics()
    assert m["contact_frac"] == 0.0 and m["force_rmse"] == 0.0  # no contact
    assert m["force_nrmse"] < 0.05  # what the operator feels, over the nominal 10 N
    assert m["pos_nrmse"] < 0.01
    assert m["free_force_rms"] < 0.5  # N felt by the operator, zero-control floor is higher
    assert m["free_force_rms"] < run_episode("bilateral", "zero", "free", 0).metrics()[
        "free_force_rms"]


def test_untuned_eq6_goes_unstable_on_steel_only():
    soft = run_episode("bilateral", "smc-deadbeat", "sponge", 0).metrics()
    hard = run_episode("bilateral", "smc-deadbeat", "steel", 0).metrics()
    assert soft["force_nrmse"] < TARGET
    assert hard["force_nrmse"] > 0.5          # sustained contact chatter
    assert hard["passivity_min"] < -0.1       # the loop pumps energy into the operator


def test_opposite_force_channel_sign_is_unstable():
    # Consequence of our reading sigma_F' = -f_F + d_F: the other sign must not work.
    m = run_episode("bilateral", "smc", "sponge", 0,
                    controller_overrides={"lam_F": -TUNED.lam_F}).metrics()
    assert m["failed"] == 1.0 or m["free_force_rms"] > 10.0


def test_dob_comparison_is_stable_and_worse_on_force():
    for scenario in ("sponge", "steel"):
        dob = run_episode("bilateral", "dob", scenario, 0).metrics()
        smc = run_episode("bilateral", "smc", scenario, 0).metrics()
        assert dob["failed"] == 0.0 and dob["force_nrmse"] < 0.2 and dob["pos_nrmse"] < 0.01
        assert smc["cost"] < dob["cost"]


def test_two_halves_are_the_full_smc():
    env = gym.make("smc_gym/Bilateral1D-v0", scenario="randomized").unwrapped
    full = BilateralSMC(env.nominal, 1, TUNED)
    master = make_side_controller("smc", "master", env.nominal)
    slave = make_side_controller("smc", "slave", env.nominal)
    obs, _ = env.reset(seed=5)
    for _ in range(300):
        a = full.act(obs[None])[0]
        a_m = master.act(obs[None, :SIDE_OBS_DIM])[0]
        a_s = slave.act(obs[None, SIDE_OBS_DIM:])[0]
        np.testing.assert_array_equal(a, np.concatenate([a_m, a_s]))
        obs, *_ = env.step(a.astype(np.float32))


def test_split_returns_the_halves():
    full = make_controller("bilateral", "smc", nominal())
    m, s = full.split()
    assert isinstance(m, SMCSide) and m.side == "master" and s.side == "slave"


def test_batched_act_matches_single():
    nom = nominal()
    env = gym.make("smc_gym/Bilateral1D-v0", scenario="steel").unwrapped
    obs, _ = env.reset(seed=0)
    rows = []
    for _ in range(50):
        rows.append(obs)
        obs, *_ = env.step(np.array([0.01, 0.02], dtype=np.float32))
    batch = np.array(rows)
    many = make_controller("bilateral", "smc", nom, num_envs=len(rows))
    out = many.act(batch)
    for i, o in enumerate(rows):
        one = make_controller("bilateral", "smc", nom)
        np.testing.assert_array_equal(one.act(o[None])[0], out[i])


def test_reset_mask_forgets_only_masked_envs():
    ctrl = make_controller("bilateral", "smc", nominal(), num_envs=2)
    obs = np.random.default_rng(0).normal(size=(2, 2 * SIDE_OBS_DIM)).astype(np.float32)
    names = [name for name, _ in SIDE_OBS_FIELDS]
    for col in (names.index("alpha"), names.index("beta")):
        obs[:, [col, SIDE_OBS_DIM + col]] = 1.0
    ctrl.act(obs)
    before = ctrl.master.f.copy()
    ctrl.reset(np.array([True, False]))
    assert ctrl.master.f[0] == 0.0 and ctrl.master.f[1] == before[1]


def test_registry_and_errors():
    assert {"smc", "smc-deadbeat", "dob", "force-reflect", "zero"} <= set(CONTROLLERS["bilateral"])
    with pytest.raises(ConfigError, match="unknown bilateral controller 'smcc'"):
        make_controller("bilateral", "smcc", nominal())
    with pytest.raises(ConfigError, match="unknown smc controller field 'Cx'"):
        make_controller("bilateral", "smc", nominal(), Cx=1.0)
    with pytest.raises(ValueError, match="side must be one of master, slave"):
        make_side_controller("smc", "left", nominal())


@pytest.mark.parametrize("name", sorted(CONTROLLERS["bilateral"]))
@pytest.mark.parametrize("scenario", ["steel", "heldout"])
def test_every_controller_emits_actions_in_range(name, scenario):
    # The controller's own output, not the env's u_m/u_s: the env clips and counts, so checking
    # the applied force would pass for a controller that emits 5.0.
    n = 8
    venv = gym.make_vec("smc_gym/Bilateral1D-v0", num_envs=n, scenario=scenario,
                        autoreset_mode="SameStep")
    ctrl = make_controller("bilateral", name, venv.unwrapped.nominal, num_envs=n)
    obs, _ = venv.reset(seed=list(range(100, 100 + n)))
    ctrl.reset()
    ended = np.zeros(n, dtype=bool)
    worst = 0.0
    while not ended.all():
        a = np.asarray(ctrl.act(obs))
        assert a.shape == (n, 2), a.shape
        assert np.isfinite(a).all(), a
        worst = max(worst, float(np.abs(a[~ended]).max()))
        assert worst <= 1.0, f"{name} emitted |a| = {worst} > 1 on {scenario}"
        obs, _, terminated, truncated, info = venv.step(a.astype(np.float32))
        assert not info["clipped"][~ended].any()  # the env agrees: it clipped nothing
        done = terminated | truncated
        ctrl.reset(done)
        ended |= done
    venv.close()
