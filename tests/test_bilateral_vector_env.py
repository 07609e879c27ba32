"""Native vector env of the bilateral task: its own checks and the batched tools on top of it
(evaluation of every baseline, the SB3 adapter). Equality with SyncVectorEnv and with single
envs is tested for both tasks in ``tests/test_vector_env.py``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from smc_gym.agents.core.rollout import evaluate_batched, rollout_batched, run_episode
from smc_gym.agents.learning.sb3_vec import SB3VecEnv
from smc_gym.baselines import CONTROLLERS
from smc_gym.bilateral.vector_env import Bilateral1DVectorEnv

ENV_ID = "smc_gym/Bilateral1D-v0"
# Short episodes and a narrow workspace: a few hundred steps hold several truncations and
# failures (terminations) at different times in different sub-envs.
SHORT = dict(time_limit=0.03, x_limit=0.003)


def test_seeds_reproduce_and_bad_input_raises():
    def run(seed):
        vec = Bilateral1DVectorEnv(num_envs=3, scenario="randomized")
        vec.reset(seed=seed)
        return np.array([vec.step(np.full((3, 2), 0.3, np.float32))[0] for _ in range(20)])

    assert run(2).tobytes() == run(2).tobytes()
    assert run(2).tobytes() != run(3).tobytes()
    vec = Bilateral1DVectorEnv(num_envs=2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"sub-env 0 must be finite.*inf"):
        vec.step(np.array([[np.inf, 0.0], [0.0, 0.0]], np.float32))
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((2, 1)))
    with pytest.raises(ValueError, match="scenario"):
        Bilateral1DVectorEnv(num_envs=1, scenario="nope")


def test_clipping_counted_per_sub_env_and_render():
    vec = gym.make_vec(ENV_ID, num_envs=2, render_mode="rgb_array")
    vec.reset(seed=0)
    for _ in range(3):
        _, _, _, _, info = vec.step(np.array([[2.0, 0.1], [0.5, -0.5]], np.float32))
    assert info["clipped"].tolist() == [True, False]
    assert info["n_clipped"].tolist() == [3, 0]
    f_max = vec.unwrapped.params[0].f_max_m
    assert info["u_m"].tolist() == [f_max, 0.5 * f_max]
    frames = vec.render()
    assert len(frames) == 2 and frames[0].shape == (160, 400, 3)


@pytest.mark.parametrize("controller", sorted(CONTROLLERS["bilateral"]))
def test_every_bilateral_baseline_runs_batched_equal_to_one_at_a_time(controller):
    # no PettingZoo: the batched controller acts on (N, 18) observations of the vector env
    seeds, overrides = [0, 7, 3], {"time_limit": 0.4}
    batched = rollout_batched("bilateral", controller, "heldout", seeds,
                              env_overrides=overrides, batch_size=2)
    for seed, traj in zip(seeds, batched, strict=True):
        ref = run_episode("bilateral", controller, "heldout", seed, env_overrides=overrides)
        assert sorted(traj.signals) == sorted(ref.signals)
        for k, v in ref.signals.items():
            assert traj.signals[k].tobytes() == v.tobytes(), (controller, seed, k)
        assert traj.meta["params"] == ref.meta["params"]
        assert traj.metrics() == ref.metrics()


def test_evaluate_batched_bilateral_smc_metrics():
    got = evaluate_batched("bilateral", "smc", "sponge", [1, 2], env_overrides={"time_limit": 1.5})
    for m in got:
        want = run_episode("bilateral", "smc", "sponge", m["seed"],
                           env_overrides={"time_limit": 1.5}).metrics()
        assert m == {"seed": m["seed"], **want}
        assert np.isfinite(m["cost"]) and m["pos_rmse"] < 1e-3  # SMC tracks the master


@pytest.mark.parametrize("mode", ["SameStep", "NextStep"])
def test_sb3_adapter_matches_dummy_vec_env(mode):
    n = 3
    ours = SB3VecEnv(gym.make_vec(ENV_ID, num_envs=n, scenario="randomized",
                                  autoreset_mode=mode, **SHORT),
                      info_keys=("reward_master", "reward_slave", "f_e"))
    ref = DummyVecEnv([lambda: gym.make(ENV_ID, scenario="randomized", **SHORT)
                       for _ in range(n)])
    assert ours.seed(5) == ref.seed(5)
    assert ours.reset().tobytes() == ref.reset().tobytes()
    rng = np.random.default_rng(2)
    dones = 0
    for _ in range(100):
        a = rng.uniform(-1, 1, size=(n, 2)).astype(np.float32)
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = ref.step(a)
        assert o1.tobytes() == o2.tobytes() and r1.tobytes() == r2.tobytes()
        assert np.array_equal(d1, d2)
        for k in range(n):
            assert i1[k]["TimeLimit.truncated"] == i2[k]["TimeLimit.truncated"]
            if d2[k]:
                dones += 1
                assert (i1[k]["terminal_observation"].tobytes()
                        == i2[k]["terminal_observation"].tobytes())
                assert ours.get_attr("params", k) == ref.get_attr("params", k)
            else:
                for key in ("reward_master", "reward_slave", "f_e"):
                    assert i1[k][key] == i2[k][key]
    assert dones >= 5
