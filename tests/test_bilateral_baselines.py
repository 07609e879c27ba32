"""Bilateral controllers: eq. 16-18 algebra, the measured SMC targets, halves, comparisons."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import smc_gym  # noqa: F401
from agents.rollout import run_episode
from baselines import CONTROLLERS, make_controller
from baselines.bilateral import (
    TUNED,
    BilateralSMC,
    SMCSide,
    make_side_controller,
)
from smc_gym.bilateral import SIDE_OBS_DIM, BilateralNominal
from smc_gym.config import ConfigError

#: README / issue 3 targets, measured at control_dt = 1 ms.
TARGET = 0.05


def nominal() -> BilateralNominal:
    return gym.make("smc_gym/Bilateral1D-v0").unwrapped.nominal


@pytest.mark.parametrize("alpha,beta", [(1.0, 1.0), (2.0, 0.5), (0.5, 3.0)])
def test_eq18_inverts_the_eq17_projection(alpha, beta):
    # f_x = Q_x (f_m/m_m - alpha f_s/m_s), f_F = Q_m (f_m/m_m + beta f_s/m_s)  (eq. 17)
    m_m, m_s, Q_x, Q_m = 0.8, 1.1, 1.0, 300.0
    rng = np.random.default_rng(0)
    f_x, f_F = rng.normal(size=2) * 100
    f_m = m_m / (alpha + beta) * (beta / Q_x * f_x + alpha / Q_m * f_F)   # eq. 18
    f_s = m_s / (alpha + beta) * (f_F / Q_m - f_x / Q_x)
    assert Q_x * (f_m / m_m - alpha * f_s / m_s) == pytest.approx(f_x)
    assert Q_m * (f_m / m_m + beta * f_s / m_s) == pytest.approx(f_F)
    # the force channel alone moves (x_m, x_s) along (alpha, 1): zeta_x is untouched
    fm_F = m_m / (alpha + beta) * alpha / Q_m
    fs_F = m_s / (alpha + beta) / Q_m
    assert fm_F / m_m - alpha * fs_F / m_s == pytest.approx(0.0)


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
    assert m["force_nrmse"] is None  # no contact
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
    obs = np.random.default_rng(0).normal(size=(2, 18)).astype(np.float32)
    obs[:, [6, 7, 15, 16]] = 1.0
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


@pytest.mark.parametrize("name", ["force-reflect", "zero", "dob", "smc"])
def test_every_controller_returns_actions_in_range(name):
    traj = run_episode("bilateral", name, "randomized", 2)
    u_m, u_s = traj.signals["u_m"], traj.signals["u_s"]
    f = traj.meta["params"]
    assert np.all(np.abs(u_m) <= f["f_max_m"] + 1e-9) and np.all(np.abs(u_s) <= f["f_max_s"])
