"""Gymnasium API contracts of smc_gym/Contact1D-v0."""

import dataclasses
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from smc_gym.config import ConfigError
from smc_gym.contact import decode_observation

ENV_ID = "smc_gym/Contact1D-v0"
SIGNALS = ("t", "x", "v", "x_ref", "v_ref", "x_env", "f_env", "f_ref", "u")


@pytest.mark.parametrize("scenario", ["nominal", "paper-limit12", "randomized", "heldout"])
def test_gymnasium_checker_passes_without_warnings(scenario):
    env = gym.make(ENV_ID, scenario=scenario)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)


def test_sb3_checker_passes_without_warnings():
    env = gym.make(ENV_ID, scenario="randomized")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env, warn=True)


def _trajectory(seed, scenario="randomized", steps=300, **kw):
    env = gym.make(ENV_ID, scenario=scenario, **kw)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(99)
    out = [obs.tobytes()]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        out.append((obs.tobytes(), r, term, trunc, tuple(info[k] for k in SIGNALS)))
        if term or trunc:  # a finished episode refuses steps: the next one from the same rng
            obs, info = env.reset()
            out.append(obs.tobytes())
    return out


def test_same_seed_same_trajectory_bit_for_bit():
    a, b = _trajectory(7), _trajectory(7)
    assert a == b


def test_different_seeds_different_parameters_and_noise():
    env = gym.make(ENV_ID, scenario="randomized")
    env.reset(seed=0)
    p0 = env.unwrapped.params
    env.reset(seed=1)
    p1 = env.unwrapped.params
    for name in ("mass_scale", "gain_scale", "dis_amp", "env_stiffness", "obs_phase"):
        assert getattr(p0, name) != getattr(p1, name)
    assert _trajectory(0) != _trajectory(1)


def test_reset_info_has_signals_and_parameters_are_attributes():
    env = gym.make(ENV_ID, scenario="randomized")
    _, info = env.reset(seed=3)
    assert set(SIGNALS) <= set(info)
    base = env.unwrapped
    assert 0.8 <= base.params.mass_scale <= 1.2
    assert dataclasses.asdict(base.nominal) == {"m0": 0.1, "kt0": 0.64, "u_max": 100.0,
                                                "control_dt": 1e-3}
    assert base.scenario.name == "randomized"


def test_keyword_override_pins_a_sampled_field():
    env = gym.make(ENV_ID, scenario="randomized", mass_scale=1.1, force_limit=12)
    for seed in range(3):
        env.reset(seed=seed)
        p = env.unwrapped.params
        assert p.mass_scale == 1.1 and p.force_limit == 12.0


def test_bad_override_is_a_one_line_error():
    with pytest.raises(ConfigError, match="unexpected keyword argument 'mass_scal'.*mass_scale"):
        gym.make(ENV_ID, mass_scal=1.0)
    with pytest.raises(ConfigError, match="expected float"):
        gym.make(ENV_ID, m0="heavy")
    with pytest.raises(ConfigError, match="integer multiple of sim_dt"):
        gym.make(ENV_ID, sim_dt=3e-4)
    with pytest.raises(ConfigError, match="unknown contact scenario 'nope'"):
        gym.make(ENV_ID, scenario="nope")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_raises(bad):
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.array([bad], np.float32))


def test_wrong_action_shape_raises():
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(1,\)"):
        env.step(np.zeros(3, np.float32))


def test_out_of_range_action_is_clipped_and_counted():
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([3.0], np.float32))
    assert info["clipped"] and info["n_clipped"] == 1 and info["u"] == 100.0
    _, _, _, _, info = env.step(np.array([0.5], np.float32))
    assert not info["clipped"] and info["n_clipped"] == 1 and info["u"] == 50.0
    _, _, _, _, info = env.step(np.array([-7.0], np.float32))
    assert info["n_clipped"] == 2 and info["u"] == -100.0


def test_time_limit_truncates():
    env = gym.make(ENV_ID, time_limit=0.05)
    env.reset(seed=0)
    n, done = 0, False
    while not done:
        _, _, term, trunc, info = env.step(np.zeros(1, np.float32))
        n += 1
        done = term or trunc
    assert trunc and not term and n == 50 and info["t"] == pytest.approx(0.05)


def test_divergence_terminates_with_failure():
    env = gym.make(ENV_ID, x_limit=0.05)
    env.reset(seed=0)
    for _ in range(2000):
        obs, r, term, trunc, info = env.step(np.array([-1.0], np.float32))
        if term:
            break
    assert term and not trunc
    assert "workspace" in env.unwrapped.failures[info["failure"]]
    assert np.isfinite(obs).all() and np.isfinite(r) and r <= -100


def test_non_finite_state_terminates_with_finite_outputs():
    env = gym.make(ENV_ID, friction=False)
    env.reset(seed=0)
    env.unwrapped.sim.state[0, 1] = np.inf  # no in-range parameters diverge in one step
    obs, r, term, _, info = env.step(np.ones(1, np.float32))
    assert term and env.unwrapped.failures[info["failure"]] == "non-finite state"
    assert np.isfinite(obs).all() and np.isfinite(r)
    assert all(np.isfinite(info[k]) for k in SIGNALS if k != "f_ref")


def test_f_ref_inf_without_limit_and_flag_in_observation():
    env = gym.make(ENV_ID, scenario="nominal")
    obs, info = env.reset(seed=0)
    assert info["f_ref"] == np.inf
    d = decode_observation(obs)
    assert d["limit"] == 0.0 and d["f_ref"] == 0.0
    env = gym.make(ENV_ID, scenario="nominal-limit12")
    obs, info = env.reset(seed=0)
    d = decode_observation(obs)
    assert d["limit"] == 1.0 and d["f_ref"] == pytest.approx(info["f_ref"], rel=1e-6)


def test_observation_decodes_to_info_signals_without_noise():
    env = gym.make(ENV_ID, scenario="paper-limit40")
    env.reset(seed=0)
    for _ in range(1500):
        obs, _, _, _, info = env.step(np.array([0.6], np.float32))
    d = decode_observation(obs)
    for k in ("x", "v", "f_env", "x_ref", "v_ref", "f_ref"):
        assert d[k] == pytest.approx(info[k], rel=1e-6, abs=1e-7)
    assert d["prev_action"] == pytest.approx(0.6)
    assert info["f_env"] > 0  # the comparison covered contact


def test_measurement_delay_and_noise():
    env = gym.make(ENV_ID, delay_steps=2)
    env.reset(seed=0)
    xs, obs_x = [], []
    for _ in range(10):
        obs, _, _, _, info = env.step(np.array([1.0], np.float32))
        xs.append(info["x"])
        obs_x.append(decode_observation(obs)["x"])
    np.testing.assert_allclose(obs_x[2:], xs[:-2], rtol=1e-6)
    env = gym.make(ENV_ID, noise_x=1e-3)
    env.reset(seed=0)
    errs = []
    for _ in range(500):
        obs, _, term, trunc, info = env.step(np.zeros(1, np.float32))
        errs.append(decode_observation(obs)["x"] - info["x"])
        if term or trunc:
            env.reset()
    assert 0.8e-3 < np.std(errs) < 1.2e-3


def test_reward_penalises_tracking_error_and_action_rate():
    from smc_gym.baselines import make_controller

    env = gym.make(ENV_ID, scenario="nominal", obstacle=False)
    obs, _ = env.reset(seed=0)
    _, r0, _, _, _ = env.step(np.zeros(1, np.float32))
    _, r1, _, _, _ = env.step(np.ones(1, np.float32))
    assert r0 == 0.0 and r1 == pytest.approx(-0.01)  # start-up transient: only the rate term
    smc = make_controller("contact", "smc", env.unwrapped.nominal)
    while True:
        a = smc.act(obs[None])[0].astype(np.float32)
        obs, r, _, _, info = env.step(a)
        if info["t"] >= 0.3:
            break
    prev = a
    a = np.clip(prev + 0.5, -1, 1).astype(np.float32)
    _, r, _, _, info = env.step(a)
    e = abs(info["x_ref"] - info["x"]) / 0.01
    huber = e * e if e <= 1 else 2 * e - 1
    assert r == pytest.approx(-(huber + 0.01 * float(a[0] - prev[0]) ** 2), rel=1e-9)


def test_render_rgb_array():
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (120, 400, 3)
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) >= 3
