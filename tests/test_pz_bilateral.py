"""PettingZoo view of the bilateral task."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

import gymnasium as gym  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

import smc_gym  # noqa: E402, F401
from smc_gym.baselines.bilateral import make_side_controller  # noqa: E402
from smc_gym.bilateral.physics import SIDE_OBS_DIM  # noqa: E402
from smc_gym.pz import bilateral_v0  # noqa: E402


def test_agents_and_spaces():
    env = bilateral_v0.parallel_env()
    assert env.possible_agents == ["master", "slave"]
    assert env.observation_space("master").shape == (SIDE_OBS_DIM,)
    assert env.action_space("slave").shape == (1,)
    assert env.observation_space("master") is env.observation_space("master")


@pytest.mark.parametrize("scenario", ["sponge", "heldout"])
def test_parallel_api_test(scenario):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(bilateral_v0.parallel_env(scenario=scenario), num_cycles=300)


def test_parallel_seed_test():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_seed_test(lambda: bilateral_v0.parallel_env(scenario="randomized"))


def _pz_rollout(seed, steps=400, **kw):
    env = bilateral_v0.parallel_env(**kw)
    rng = np.random.default_rng(123)
    obs, _ = env.reset(seed=seed)
    hist = []
    for _ in range(steps):
        acts = {a: rng.uniform(-0.1, 0.1, 1).astype(np.float32) for a in env.agents}
        obs, rew, term, trunc, info = env.step(acts)
        hist.append((obs["master"].tobytes(), obs["slave"].tobytes(), rew["master"],
                     rew["slave"], info["master"]["f_e"]))
        if not env.agents:
            break
    return hist


def test_multi_step_determinism():
    a = _pz_rollout(7, scenario="heldout")
    b = _pz_rollout(7, scenario="heldout")
    assert a == b
    assert a != _pz_rollout(8, scenario="heldout")


def test_same_trajectory_as_the_gym_env():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.1, 0.1, (500, 2)).astype(np.float32)
    genv = gym.make("smc_gym/Bilateral1D-v0", scenario="randomized", delay_steps=2).unwrapped
    penv = bilateral_v0.parallel_env(scenario="randomized", delay_steps=2)
    g_obs, _ = genv.reset(seed=11)
    p_obs, _ = penv.reset(seed=11)
    for a in actions:
        np.testing.assert_array_equal(g_obs, np.concatenate([p_obs["master"], p_obs["slave"]]))
        g_obs, g_r, g_term, g_trunc, g_info = genv.step(a)
        p_obs, p_r, p_term, p_trunc, p_info = penv.step({"master": a[:1], "slave": a[1:]})
        assert g_info == {k: v for k, v in p_info["master"].items()}
        assert p_r == {"master": g_info["reward_master"], "slave": g_info["reward_slave"]}
        assert p_term["master"] == g_term and p_trunc["slave"] == g_trunc


def test_rewards_split_force_to_master_and_position_to_slave():
    env = bilateral_v0.parallel_env(scenario="sponge", w_shared=0.0, w_rate=0.0)
    env.reset(seed=0)
    for _ in range(900):  # until in contact
        _, rew, _, _, info = env.step({"master": np.zeros(1), "slave": np.zeros(1)})
    i = info["master"]
    p = env.params
    def cost(q):  # the documented Huber term, bounded by step_cost_max
        q = abs(q)
        return min(q * q if q <= 1 else 2 * q - 1, p.step_cost_max)

    pos_norm, force_norm = p.norms
    j_x = cost((i["x_m"] - p.alpha * i["x_s"]) / (p.pos_tol * pos_norm))
    j_f = cost((i["f_h"] - p.beta * i["f_e"]) / (p.force_tol * force_norm))
    assert rew["master"] == pytest.approx(-j_f)
    assert rew["slave"] == pytest.approx(-j_x)


def test_smc_halves_play_the_two_agents():
    env = bilateral_v0.parallel_env(scenario="steel")
    agents = {a: make_side_controller("smc", a, env.nominal) for a in env.possible_agents}
    obs, _ = env.reset(seed=0)
    f_h, f_e = [], []
    while env.agents:
        acts = {a: agents[a].act(obs[a][None])[0].astype(np.float32) for a in env.agents}
        obs, _, _, _, info = env.step(acts)
        f_h.append(info["master"]["f_h"])
        f_e.append(info["master"]["f_e"])
    f_h, f_e = np.array(f_h), np.array(f_e)
    c = f_e > 0
    assert np.sqrt(np.mean((f_h - f_e)[c] ** 2)) < 0.05 * np.sqrt(np.mean(f_e[c] ** 2))


def test_registered_with_pettingzoo():
    import pettingzoo

    if not hasattr(pettingzoo, "make"):
        pytest.skip("this PettingZoo has no registry")
    env = pettingzoo.make("parallel", "smc_gym/Bilateral1D-v0", scenario="free")
    assert isinstance(env, bilateral_v0.BilateralParallelEnv)


def test_bad_input():
    env = bilateral_v0.parallel_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="missing \\['slave'\\]"):
        env.step({"master": np.zeros(1)})
    with pytest.raises(ValueError, match="finite"):
        env.step({"master": np.array([np.nan]), "slave": np.zeros(1)})
    with pytest.raises(ValueError, match="unknown agent 'left'"):
        env.observation_space("left")
