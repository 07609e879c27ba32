"""SB3 adapter of the native vector env against SB3's own DummyVecEnv over single envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

from agents.sb3_vec import SB3VecEnv

ENV_ID = "smc_gym/Contact1D-v0"
SHORT = dict(scenario="randomized", time_limit=0.03, x_limit=0.05)


def _dummy(n: int) -> DummyVecEnv:
    return DummyVecEnv([lambda: gym.make(ENV_ID, **SHORT) for _ in range(n)])


@pytest.mark.parametrize("mode", ["SameStep", "NextStep"])
def test_adapter_matches_dummy_vec_env_including_terminal_observations(mode):
    n = 4
    ours = SB3VecEnv(gym.make_vec(ENV_ID, num_envs=n, autoreset_mode=mode, **SHORT))
    ref = _dummy(n)
    assert ours.seed(21) == ref.seed(21)
    assert np.array_equal(ours.reset(), ref.reset())
    assert ours.reset_infos[2]["params"] == ref.reset_infos[2]["params"]
    rng = np.random.default_rng(0)
    seen = {"truncated": 0, "terminated": 0}
    for _ in range(150):
        a = rng.uniform(-1, 1, size=(n, 1)).astype(np.float32)
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = ref.step(a)
        assert o1.tobytes() == o2.tobytes()
        assert r1.dtype == r2.dtype and r1.tobytes() == r2.tobytes()
        assert np.array_equal(d1, d2)
        for k in range(n):
            assert i1[k]["TimeLimit.truncated"] == i2[k]["TimeLimit.truncated"]
            assert ("terminal_observation" in i1[k]) == bool(d2[k])
            if d2[k]:
                term = i1[k]["terminal_observation"]
                assert term.tobytes() == i2[k]["terminal_observation"].tobytes()
                # the returned observation is the next episode's first one, not the last one
                assert not np.array_equal(term, o1[k])
                assert ours.reset_infos[k]["t"] == 0.0
                assert ours.reset_infos[k]["params"] == ref.reset_infos[k]["params"]
                seen["truncated" if i1[k]["TimeLimit.truncated"] else "terminated"] += 1
    assert seen["truncated"] >= 3 and seen["terminated"] >= 3


def test_terminal_observation_at_truncation_is_last_step_of_episode():
    env = SB3VecEnv.make(ENV_ID, 2, scenario="nominal", time_limit=0.005)
    env.seed(0)
    env.reset()
    last = None
    for step in range(5):
        obs, _, dones, infos = env.step(np.zeros((2, 1), np.float32))
        if step < 4:
            assert not dones.any()
            last = obs
    assert dones.all() and all(i["TimeLimit.truncated"] for i in infos)
    single = gym.make(ENV_ID, scenario="nominal", time_limit=0.005)
    single.reset(seed=1)
    for _ in range(5):
        o, *_ = single.step(np.zeros(1, np.float32))
    assert infos[1]["terminal_observation"].tobytes() == o.tobytes()
    assert not np.array_equal(infos[1]["terminal_observation"], last[1])


def test_info_keys_are_copied_per_env():
    env = SB3VecEnv.make(ENV_ID, 3, info_keys=("x", "f_env"))
    env.seed(0)
    env.reset()
    for _ in range(5):
        _, _, _, infos = env.step(np.full((3, 1), 1.0, np.float32))
    assert all(set(i) == {"TimeLimit.truncated", "x", "f_env"} for i in infos)
    assert infos[0]["x"] == env.venv.sim.state[0, 0] and infos[0]["x"] > 0.0


def test_ppo_learns_a_few_hundred_steps_through_the_adapter():
    env = VecMonitor(SB3VecEnv.make(ENV_ID, 4, **SHORT))
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=512)
    assert model.num_timesteps >= 512
    assert len(model.ep_info_buffer) > 0  # VecMonitor saw whole episodes end


def test_seeding_reproduces_and_bad_input_raises():
    def run(seed):
        env = SB3VecEnv.make(ENV_ID, 2, scenario="randomized")
        env.seed(seed)
        env.reset()
        return np.array([env.step(np.full((2, 1), 0.2, np.float32))[0] for _ in range(10)])

    assert run(4).tobytes() == run(4).tobytes()
    assert run(4).tobytes() != run(5).tobytes()
    with pytest.raises(ValueError, match="VectorEnv"):
        SB3VecEnv(gym.make(ENV_ID))  # type: ignore[arg-type]
