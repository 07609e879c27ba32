"""Contact smc_gym.baselines: the measured SMC figures, the sign derivation, batching, relay
chatter."""

import numpy as np
import pytest

from smc_gym.agents.core.rollout import run_episode
from smc_gym.baselines import CONTROLLERS, make_controller
from smc_gym.baselines.contact import PAPER, TUNED, ContactSMC
from smc_gym.config import ConfigError
from smc_gym.contact import ContactNominal
from smc_gym.contact.physics import OBS_DIM
from smc_gym.metrics import onset_window_mask

NOMINAL = ContactNominal(m0=0.1, kt0=0.64, u_max=100.0, control_dt=1e-4)


@pytest.mark.parametrize("scenario", ["paper", "paper-limit40", "paper-limit12"])
def test_strong_preset_meets_the_readme_figures(scenario):
    m = run_episode("contact", "smc", scenario, 0).metrics()
    assert m["failed"] == 0
    assert m["track_rmse"] <= 2e-3
    if scenario != "paper":
        assert m["force_exceed_rms"] <= 2.0


def test_paper_constants_track_in_the_paper_scenario():
    m = run_episode("contact", "smc-paper", "paper", 0).metrics()
    assert m["failed"] == 0 and m["track_rmse"] <= 2e-3


def test_printed_one_minus_DT_factor_diverges_and_ours_converges():
    # With sigma = reference - actual the paper's printed (1 - D T) makes the D term push sigma
    # away from zero: the loop leaves the workspace (or ends far off the reference).
    printed = run_episode("contact", "smc-paper", "paper", 0,
                          controller_overrides={"paper_sign": True}).metrics()
    ours = run_episode("contact", "smc-paper", "paper", 0).metrics()
    assert printed["failed"] == 1 or printed["track_rmse"] > 100 * ours["track_rmse"]


def test_compliance_alpha_makes_a_virtual_spring():
    # In sliding mode C (x_ref - x) = alpha f_env: the mass acts as a spring of C / alpha N/m
    # against the obstacle (Sec. 3.1 case (i)).
    alpha = 0.25
    s = run_episode("contact", "smc", "paper", 0,
                    controller_overrides={"alpha": alpha}).signals
    steady = ((s["f_env"] > 0) & ~onset_window_mask(s["t"], s["f_env"], 0.05)
              & (np.abs(s["u"]) < 99.0))
    assert steady.mean() > 0.1
    predicted = TUNED.C / alpha * (s["x_ref"] - s["x"])
    err = np.abs(predicted[steady] - s["f_env"][steady])
    assert np.median(err) < 0.1 * np.mean(s["f_env"][steady])


def test_eta_follows_the_nominal_model_in_the_tuned_preset():
    smc = ContactSMC(NOMINAL, 1, TUNED)
    assert smc.eta == pytest.approx(TUNED.lam * 0.1 / (1e-4 * 0.64))
    assert ContactSMC(NOMINAL, 1, PAPER).eta == 120.0


@pytest.mark.parametrize("name", list(CONTROLLERS["contact"]))
def test_batched_controller_equals_single_controllers(name, rng):
    batch = make_controller("contact", name, NOMINAL, num_envs=3)
    singles = [make_controller("contact", name, NOMINAL, num_envs=1) for _ in range(3)]
    for _ in range(20):
        obs = rng.normal(0, 0.3, (3, OBS_DIM)).astype(np.float32)
        obs[:, 6] = [0.0, 1.0, 1.0]
        a = batch.act(obs)
        b = np.concatenate([s.act(obs[i:i + 1]) for i, s in enumerate(singles)])
        np.testing.assert_array_equal(a, b)
        assert a.shape == (3, 1) and np.all(np.abs(a) <= 1)
    batch.reset(np.array([True, False, False]))
    singles[0].reset()
    obs = rng.normal(0, 0.3, (3, OBS_DIM)).astype(np.float32)
    np.testing.assert_array_equal(
        batch.act(obs), np.concatenate([s.act(obs[i:i + 1]) for i, s in enumerate(singles)]))


def test_relay_chatters_and_smc_does_not():
    relay = run_episode("contact", "relay", "paper", 0).metrics()
    smc = run_episode("contact", "smc", "paper", 0).metrics()
    assert relay["u_hf"] > 0.3 and smc["u_hf"] < 0.05
    assert relay["u_tv"] > 100 * smc["u_tv"]


def test_unknown_controller_and_field():
    with pytest.raises(ConfigError, match="accepted: smc, smc-delay, smc-paper"):
        make_controller("contact", "lqr", NOMINAL)
    with pytest.raises(ConfigError, match="unknown smc controller field 'etaa'"):
        make_controller("contact", "smc", NOMINAL, etaa=1.0)
