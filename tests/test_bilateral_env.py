"""``smc_gym/Bilateral1D-v0``: Gymnasium contracts."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import smc_gym  # noqa: F401  (registers the envs)
from smc_gym.bilateral import SCENARIOS, decode_observation
from smc_gym.bilateral import physics as ph
from smc_gym.bilateral.physics import SIGNALS
from smc_gym.config import ConfigError


def rollout(env, seed, steps=300, action_seed=0):
    rng = np.random.default_rng(action_seed)
    obs, info = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-0.2, 0.2, 2).astype(np.float32))
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out), np.array(rewards), info


def test_make_and_spaces():
    env = gym.make("smc_gym/Bilateral1D-v0")
    assert env.action_space.shape == (2,) and env.observation_space.shape == (ph.OBS_DIM,)
    assert env.observation_space.dtype == np.float32
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (ph.OBS_DIM,)
    assert set(SIGNALS) <= set(info)
    assert env.unwrapped.params is not None and env.unwrapped.nominal is not None


@pytest.mark.parametrize("scenario", ["sponge", "heldout"])
def test_gymnasium_env_checker(scenario):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make("smc_gym/Bilateral1D-v0", scenario=scenario).unwrapped,
                  skip_render_check=False)


def test_sb3_env_checker():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make("smc_gym/Bilateral1D-v0", scenario="steel").unwrapped, warn=True)


@pytest.mark.parametrize("scenario", ["steel", "randomized", "heldout"])
def test_same_seed_same_trajectory_bit_for_bit(scenario):
    a = rollout(gym.make("smc_gym/Bilateral1D-v0", scenario=scenario), seed=3)
    b = rollout(gym.make("smc_gym/Bilateral1D-v0", scenario=scenario), seed=3)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    c = rollout(gym.make("smc_gym/Bilateral1D-v0", scenario=scenario), seed=4)
    assert not np.array_equal(a[0], c[0])


def test_reset_samples_params():
    env = gym.make("smc_gym/Bilateral1D-v0", scenario="randomized")
    env.reset(seed=1)
    p1 = env.unwrapped.params
    env.reset(seed=2)
    p2 = env.unwrapped.params
    assert p1.k_e != p2.k_e
    assert p1.alpha in (0.5, 1.0, 2.0)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_raises(bad):
    env = gym.make("smc_gym/Bilateral1D-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0.0, bad], dtype=np.float32))


def test_wrong_action_shape_raises():
    env = gym.make("smc_gym/Bilateral1D-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))


def test_out_of_range_action_is_clipped_and_counted():
    env = gym.make("smc_gym/Bilateral1D-v0").unwrapped
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([3.0, -0.5]))
    assert info["clipped"] and info["n_clipped"] == 1
    assert info["u_m"] == pytest.approx(env.params.f_max_m)
    assert info["u_s"] == pytest.approx(-0.5 * env.params.f_max_s)


def test_divergence_terminates_with_failure():
    env = gym.make("smc_gym/Bilateral1D-v0", scenario="free").unwrapped
    env.reset(seed=0)
    for _ in range(2000):
        obs, r, term, trunc, info = env.step(np.array([0.0, 1.0], dtype=np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(r)
        if term:
            break
    assert term and not trunc
    assert env.failures[info["failure"]].startswith(("over-speed", "left the workspace"))
    assert r < -50  # the failure penalty


def test_time_limit_truncates():
    env = gym.make("smc_gym/Bilateral1D-v0", scenario="sponge", time_limit=0.05).unwrapped
    env.reset(seed=0)
    for _ in range(50):
        _, _, term, trunc, _ = env.step(np.zeros(2, dtype=np.float32))
    assert trunc and not term


def test_observation_decodes_to_si():
    env = gym.make("smc_gym/Bilateral1D-v0", scenario="sponge", noise_f=0.0,
                   alpha=2.0, beta=0.5).unwrapped
    env.reset(seed=0)
    for _ in range(400):
        obs, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    d = decode_observation(obs)
    assert d["master"]["x_own"] == pytest.approx(info["x_m"], abs=2e-6)
    assert d["master"]["x_remote"] == pytest.approx(info["x_s"], abs=2e-6)
    assert d["slave"]["f_remote"] == pytest.approx(info["f_h"], abs=1e-5)
    assert d["master"]["alpha"] == 2.0 and d["slave"]["beta"] == 0.5


def test_bad_override_is_a_one_line_config_error():
    with pytest.raises(ConfigError, match="unexpected keyword argument 'k_ee'.*did you mean"):
        gym.make("smc_gym/Bilateral1D-v0", k_ee=1.0)
    with pytest.raises(ConfigError, match="op_shape must be one of"):
        gym.make("smc_gym/Bilateral1D-v0", op_shape="wiggle")
    with pytest.raises(ConfigError, match="unknown bilateral scenario 'wood'; accepted: free"):
        gym.make("smc_gym/Bilateral1D-v0", scenario="wood")


def test_scenarios_listed_and_range_table():
    assert {"free", "sponge", "steel", "randomized", "heldout"} <= set(SCENARIOS.names())
    from smc_gym.scenarios import range_table

    table = range_table([SCENARIOS.get("randomized"), SCENARIOS.get("heldout")])
    assert "`k_e`" in table and "`delay_steps`" in table


def test_heldout_has_effects_absent_from_training():
    from smc_gym.bilateral.scenarios import HELDOUT, RANDOMIZED

    assert "delay_steps" in HELDOUT and "delay_steps" not in RANDOMIZED
    assert "op_shape" in HELDOUT and "op_shape" not in RANDOMIZED
    assert HELDOUT["k_e"].high > RANDOMIZED["k_e"].high


def test_render_rgb_array():
    env = gym.make("smc_gym/Bilateral1D-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (160, 400, 3) and frame.dtype == np.uint8
