"""Gymnasium API contracts of smc_gym/Piezo1D-v0 and its native vector env: the checkers, seeds,
the fixed flat info keys, Python's wording for an unknown keyword, actions, failures, the
observation layout, delay, the vector env against SyncVectorEnv, sub-env attributes."""

import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from test_vector_env import assert_same

from smc_gym.config import ConfigError
from smc_gym.contact.physics import OBS_FIELDS as CONTACT_OBS_FIELDS
from smc_gym.piezo import OBS_FIELDS, decode_observation
from smc_gym.piezo import physics as ph
from smc_gym.piezo.vector_env import Piezo1DVectorEnv

ENV_ID = "smc_gym/Piezo1D-v0"
QUIET = dict(noise_x=0.0, noise_f=0.0, quant_x=0.0, quant_f=0.0)
#: short episodes and a narrow workspace: random actions end several episodes of each kind
SHORT = dict(time_limit=0.03, x_limit=32e-6)


@pytest.mark.parametrize("scenario", ["nominal", "paper", "randomized", "heldout"])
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


def _trajectory(seed, scenario="heldout", steps=300, **kw):
    env = gym.make(ENV_ID, scenario=scenario, **kw)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(99)
    out = [obs.tobytes(), tuple(info.values())]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        out.append((obs.tobytes(), r, term, trunc, tuple(info.values())))
        if term or trunc:
            obs, info = env.reset()
            out.append(obs.tobytes())
    return out


def test_same_seed_same_trajectory_bit_for_bit():
    assert _trajectory(7) == _trajectory(7)
    assert _trajectory(7) != _trajectory(8)


def test_randomized_samples_the_documented_fields_and_heldout_goes_beyond():
    env = gym.make(ENV_ID, scenario="randomized")
    env.reset(seed=0)
    p0 = env.unwrapped.params
    env.reset(seed=1)
    p1 = env.unwrapped.params
    for name in ("hyst_width", "hyst_small", "gain_scale", "stiffness_scale", "k_load",
                 "x_load", "ref_phase"):
        assert getattr(p0, name) != getattr(p1, name)
    from smc_gym.piezo.scenarios import HELDOUT, RANDOMIZED

    for name, dist in RANDOMIZED.items():
        held = HELDOUT[name]
        if hasattr(dist, "low"):
            assert held.low <= dist.low and held.high >= dist.high, name
    assert set(HELDOUT) - set(RANDOMIZED)  # effects absent from training
    # the nominal model does not move with the sampled plant: it is the scenario's centre
    # (the randomized load cell's 10 N/um, not the paper's 20 N/um)
    assert env.unwrapped.nominal == gym.make(ENV_ID, scenario="randomized").unwrapped.nominal
    env.reset(seed=0)
    assert env.unwrapped.nominal.k_load == 10e6 != gym.make(ENV_ID).unwrapped.nominal.k_load


def test_info_has_the_same_flat_numeric_keys_at_reset_and_every_step():
    env = gym.make(ENV_ID, scenario="heldout", **SHORT)
    keys = env.unwrapped.info_keys()
    assert keys == (*ph.SIGNALS, "clipped", "n_clipped", "failure")
    _, info = env.reset(seed=0)
    assert tuple(info) == keys
    rng = np.random.default_rng(0)
    seen_failure = False
    for _ in range(200):
        _, r, term, trunc, info = env.step(rng.uniform(-1.5, 1.5, 1).astype(np.float32))
        assert tuple(info) == keys
        assert all(type(v) in (float, int, bool) for v in info.values())
        assert np.isfinite(r)
        seen_failure |= info["failure"] != 0
        if term or trunc:
            _, info = env.reset()
            assert tuple(info) == keys
    assert seen_failure


@pytest.mark.parametrize("make", [lambda **kw: gym.make(ENV_ID, **kw),
                                  lambda **kw: gym.make_vec(ENV_ID, num_envs=2, **kw),
                                  lambda **kw: gym.make("smc_gym/Piezo1DResidual-v0", **kw)],
                         ids=["make", "make_vec", "residual"])
def test_unknown_keyword_is_a_type_error_worded_as_pythons_own(make):
    with pytest.raises(TypeError) as ours:
        make(foo=1)
    message = str(ours.value)
    assert re.match(r"^[\w.<>]+\(\) got an unexpected keyword argument 'foo'", message), message
    assert "\n" not in message and "; accepted: " in message and "scenario" in message
    with pytest.raises(TypeError, match=r"did you mean 'hyst_width'"):
        make(hyst_widht=0.1)


def test_bad_override_is_a_one_line_error():
    with pytest.raises(ConfigError, match=r"hyst_width must be in \[0, 0.25\]"):
        gym.make(ENV_ID, hyst_width=0.5)
    with pytest.raises(ConfigError, match="hyst_small = 0.005 is below"):
        gym.make(ENV_ID, hyst_width=0.25, hyst_small=0.005)
    with pytest.raises(ConfigError, match="x_load must be in"):
        gym.make(ENV_ID, x_load=0.0)


@pytest.mark.parametrize("bad", [np.nan, np.inf, "0.5", [0.1, 0.2]])
def test_bad_actions_raise(bad):
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.array([bad]) if not isinstance(bad, list | str) else bad)


def test_actions_map_linearly_onto_the_amplifier_range_and_are_clipped_and_counted():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    p = env.unwrapped.params
    for a, volts in ((-1.0, p.v_min), (0.0, p.v_mid), (1.0, p.v_max), (0.5, 105.0)):
        assert env.step(np.array([a], np.float32))[4]["u"] == pytest.approx(volts)
    info = env.step(np.array([3.0], np.float32))[4]
    assert info["clipped"] and info["n_clipped"] == 1 and info["u"] == p.v_max
    # the slew-rate limit: i_max / C_p = 83 V/ms on the way from ~150 V to -30 V
    before = info["v_stack"]
    info = env.step(np.array([-1.0], np.float32))[4]
    assert info["v_stack"] == pytest.approx(before - 1e-3 * p.i_max / p.capacitance)


def test_time_limit_truncates_and_a_finished_episode_refuses_steps():
    env = gym.make(ENV_ID, time_limit=0.01)
    env.reset(seed=0)
    for k in range(10):
        _, _, term, trunc, info = env.step(np.zeros(1, np.float32))
        assert not term and trunc == (k == 9)
    assert info["t"] == pytest.approx(0.01)
    with pytest.raises(ValueError, match="finished episode"):
        env.step(np.zeros(1, np.float32))


def test_leaving_the_workspace_terminates_with_a_failure_that_costs_more_than_surviving():
    env = gym.make(ENV_ID, x_limit=25e-6)
    env.reset(seed=0)
    _, r, term, trunc, info = env.step(np.ones(1, np.float32))
    p = env.unwrapped.params
    assert term and not trunc
    assert env.unwrapped.failures[info["failure"]].startswith("left the workspace")
    assert r == -p.step_cost_max * (2 * p.max_steps - 1 + 1)


def test_no_force_reference_is_inf_in_info_and_zero_in_the_observation():
    env = gym.make(ENV_ID, force_limit=0.0)
    obs, info = env.reset(seed=0)
    names = [n for n, _ in OBS_FIELDS]
    assert info["f_ref"] == np.inf
    assert obs[names.index("limit")] == 0.0 and obs[names.index("f_ref")] == 0.0
    assert obs[names.index("e_f")] == 0.0


def test_observation_has_the_contact_tasks_names_and_decodes_to_the_signals():
    assert [n for n, _ in OBS_FIELDS] == [n for n, _ in CONTACT_OBS_FIELDS]
    env = gym.make(ENV_ID, **QUIET)
    obs, info = env.reset(seed=0)
    prev_x = info["x"]
    rng = np.random.default_rng(3)
    for _ in range(20):
        a = rng.uniform(-0.3, 0.3, 1).astype(np.float32)
        obs, _, _, _, info = env.step(a)
        s = decode_observation(obs)
        assert s["x"] == pytest.approx(info["x"], rel=1e-6)
        assert s["f_env"] == pytest.approx(info["f_env"], rel=1e-6, abs=1e-5)
        assert s["x_ref"] == pytest.approx(info["x_ref"], rel=1e-6)
        assert s["f_ref"] == pytest.approx(info["f_ref"], rel=1e-6)
        # the velocity is the backward difference of the measured positions
        assert s["v"] == pytest.approx((info["x"] - prev_x) / 1e-3, rel=1e-5, abs=1e-9)
        assert s["prev_action"] == a[0]
        prev_x = info["x"]


def test_quantisation_and_noise_of_the_16_bit_adcs():
    env = gym.make(ENV_ID, noise_x=0.0, noise_f=0.0)
    obs, info = env.reset(seed=0)
    p = env.unwrapped.params
    s = decode_observation(obs)
    assert s["x"] / p.quant_x == pytest.approx(round(info["x"] / p.quant_x), abs=1e-3)
    assert abs(s["x"] - info["x"]) <= p.quant_x / 2 * (1 + 1e-6)
    noisy = gym.make(ENV_ID, noise_x=1e-6, quant_x=0.0)
    o1 = decode_observation(noisy.reset(seed=0)[0])["x"]
    o2 = decode_observation(noisy.reset(seed=1)[0])["x"]
    assert o1 != o2 and abs(o1 - info["x"]) < 5e-6


def test_measurement_delay():
    env = gym.make(ENV_ID, delay_steps=2, **QUIET)
    env.reset(seed=0)
    xs = []
    for _ in range(6):
        obs, _, _, _, info = env.step(np.array([0.3], np.float32))
        xs.append((decode_observation(obs)["x"], info["x"]))
    for k in range(2, 6):
        assert xs[k][0] == pytest.approx(xs[k - 2][1], rel=1e-6)


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
@pytest.mark.parametrize("scenario", ["randomized", "heldout"])
def test_vector_env_reproduces_sync_vector_env_bit_for_bit(mode, scenario):
    n, steps = 5, 150
    # x_limit 45 um: the multi-tone references reach past 32 um, where nearly every episode
    # would end terminated; here both ends, terminated and truncated, happen several times
    short = dict(SHORT, x_limit=45e-6)
    native = gym.make_vec(ENV_ID, num_envs=n, scenario=scenario, autoreset_mode=mode, **short)
    sync = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": AutoresetMode(mode)},
                        scenario=scenario, **short)
    assert isinstance(native.unwrapped, Piezo1DVectorEnv)
    assert native.metadata["autoreset_mode"] == AutoresetMode(mode)
    for out_native, out_sync in zip(native.reset(seed=7), sync.reset(seed=7), strict=True):
        assert_same(out_native, out_sync, "reset")
    n_term = n_trunc = 0
    actions = np.random.default_rng(0).uniform(-1.5, 1.5, (steps, n, 1)).astype(np.float32)
    for k, action in enumerate(actions):
        got, want = native.step(action), sync.step(action)
        for name, x, y in zip(("obs", "reward", "terminated", "truncated", "info"), got, want,
                              strict=True):
            assert_same(x, y, f"step {k} {name}")
        n_term += int(got[2].sum())
        n_trunc += int(got[3].sum())
    assert n_term >= 3 and n_trunc >= 3


def test_native_vector_env_answers_get_attr_set_attr_and_call_as_sync_vector_env():
    n = 3
    native = gym.make_vec(ENV_ID, num_envs=n, scenario="randomized", render_mode="rgb_array")
    sync = gym.make_vec(ENV_ID, num_envs=n, scenario="randomized", render_mode="rgb_array",
                        vectorization_mode="sync")
    native.reset(seed=9)
    sync.reset(seed=9)
    for name in ("params", "scenario", "nominal", "np_random_seed", "render_mode", "failures",
                 "observation_space", "action_space", "metadata", "info_keys"):
        got, want = native.get_attr(name), sync.get_attr(name)
        assert isinstance(got, tuple) and len(got) == n and got == want, name
    for a, b in zip(native.call("render"), sync.call("render"), strict=True):
        assert np.array_equal(a, b) and a.shape == (120, 400, 3)
    native.set_attr("tag", ["a", "b", "c"])
    assert native.get_attr("tag") == ("a", "b", "c")
    with pytest.raises(AttributeError, match="'params' .*cannot be set"):
        native.set_attr("params", native.get_attr("params"))


def test_render_rgb_array():
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 400, 3) and frame.dtype == np.uint8


@pytest.mark.parametrize("kind", ["Residual", "Scheduled"])
def test_the_hybrid_ids_pass_the_checker_with_the_same_info_keys(kind):
    env = gym.make(f"smc_gym/Piezo1D{kind}-v0", scenario="heldout", **SHORT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # the hybrid is a wrapper; its render modes are the task env's
        warnings.filterwarnings("ignore", ".*different from the unwrapped version")
        gym_check_env(gym.make(f"smc_gym/Piezo1D{kind}-v0", disable_env_checker=True).env,
                      skip_render_check=True)
    _, info = env.reset(seed=0)
    keys = tuple(info)
    for _ in range(50):
        _, _, term, trunc, info = env.step(env.action_space.sample())
        assert tuple(info) == keys
        if term or trunc:
            _, info = env.reset()
            assert tuple(info) == keys
