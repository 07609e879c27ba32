"""SB3 adapter of the native vector env against SB3's own DummyVecEnv over single envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnvWrapper, VecMonitor, VecNormalize

from smc_gym.agents.core.rollout import evaluate_batched
from smc_gym.agents.core.seeds import eval_seeds
from smc_gym.agents.learning.policy import PolicyController
from smc_gym.agents.learning.sb3_vec import SB3VecEnv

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
    assert ours.reset_infos[2] == ref.reset_infos[2]
    assert ours.get_attr("params", 2) == ref.get_attr("params", 2)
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
                assert ours.reset_infos[k] == ref.reset_infos[k]
                assert ours.get_attr("params", k) == ref.get_attr("params", k)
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


class _RewardSign(VecEnvWrapper):
    """Multiplies the training reward by ``sign``: -1 is the control run that must not learn."""

    def __init__(self, venv, sign: float) -> None:
        super().__init__(venv)
        self.sign = sign

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        return obs, self.sign * rewards, dones, infos


def _ppo(sign: float, total_timesteps: int, env_kwargs: dict, num_envs: int = 8) -> PPO:
    """PPO on the SB3 adapter, rewards times ``sign``; untrained when total_timesteps is 0.

    Rewards are normalised (VecNormalize, no observation statistics): the contact reward
    spans 0 to -step_cost_max per step and the failure cost is larger still, and unscaled
    value losses that size make the clipped gradient all value, no policy.
    """
    env = VecMonitor(_RewardSign(SB3VecEnv.make(ENV_ID, num_envs, **env_kwargs), sign))
    env = VecNormalize(env, norm_obs=False, norm_reward=True)
    model = PPO("MlpPolicy", env, n_steps=128, batch_size=256, seed=0, device="cpu")
    if total_timesteps:
        model.learn(total_timesteps=total_timesteps)
        assert model.num_timesteps >= total_timesteps
        assert len(model.ep_info_buffer) > 0  # VecMonitor saw whole episodes end
    return model


def _mean_return(model: PPO, env_kwargs: dict, n: int = 16) -> float:
    """Mean undiscounted return (the env's own reward) of the deterministic policy, one
    episode per evaluation seed."""
    venv = gym.make_vec(ENV_ID, num_envs=n, **env_kwargs)
    obs, _ = venv.reset(seed=list(eval_seeds(n)))
    ret, ended = np.zeros(n), np.zeros(n, dtype=bool)
    while not ended.all():
        obs, r, terminated, truncated, _ = venv.step(model.predict(obs, deterministic=True)[0])
        ret += np.where(ended, 0.0, r)
        ended |= terminated | truncated
    venv.close()
    return float(ret.mean())


#: 0.35 s episodes: 100 scored steps after the start-up transient (T_SETTLE = 0.25 s).
LEARN = dict(scenario="randomized", time_limit=0.35)


def test_ppo_learns_through_the_adapter(one_thread):
    # Learning means the env's reward went up: better than the untrained policy by a clear
    # margin, and better than the same run trained on negated rewards (which would pass any
    # test that only checks that training ran).
    steps = 20_000
    untrained = _mean_return(_ppo(1.0, 0, LEARN), LEARN)
    trained = _mean_return(_ppo(1.0, steps, LEARN), LEARN)
    negated = _mean_return(_ppo(-1.0, steps, LEARN), LEARN)
    msg = f"mean return: untrained {untrained:.0f}, trained {trained:.0f}, negated {negated:.0f}"
    assert untrained < 0.0, msg
    assert trained > untrained + 0.2 * abs(untrained), msg
    assert trained > negated + 0.2 * abs(negated), msg


@pytest.mark.slow
def test_ppo_lowers_the_task_cost_on_full_episodes(one_thread):
    # The benchmark's own score (smc_gym.agents.core.rollout, the task's cost metric) on 2 s
    # episodes.
    scenario, steps, seeds = "randomized", 200_000, eval_seeds(16)

    def cost(model: PPO) -> float:
        def factory(nominal, num_envs):
            return PolicyController(model, None, "contact", num_envs)

        metrics = evaluate_batched("contact", factory, scenario, seeds)
        return float(np.mean([m["cost"] for m in metrics]))

    kw = dict(scenario=scenario)
    untrained = cost(_ppo(1.0, 0, kw))
    trained = cost(_ppo(1.0, steps, kw))
    negated = cost(_ppo(-1.0, steps, kw))
    msg = f"mean cost: untrained {untrained:.3g}, trained {trained:.3g}, negated {negated:.3g}"
    assert trained < 0.5 * untrained, msg
    assert trained < 0.5 * negated, msg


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


# --- the reward floor ----------------------------------------------------------------------------

def test_the_discounted_floor_is_the_worst_discounted_rest_of_an_episode():
    from smc_gym.agents.learning.sb3_vec import discounted_floor

    assert discounted_floor(100.0, 0.99) == pytest.approx(-1.0e4)
    # no stretch of steps at the per-step bound costs more, however long, so failing at the
    # floor never pays under the discount
    worst_rest = -100.0 * sum(0.99 ** i for i in range(100_000))
    assert worst_rest >= discounted_floor(100.0, 0.99)
    with pytest.raises(ValueError, match="gamma"):
        discounted_floor(100.0, 1.0)


def test_a_failure_is_floored_for_the_learner_and_recorded_in_full_by_the_monitor():
    from smc_gym.agents.learning import config as train_config
    from smc_gym.agents.learning.train import make_train_env

    def drive_into_a_failure(floor: bool):
        cfg = train_config.load("configs/train/contact_ppo.yaml", [
            "train.num_envs=2", f"normalize.reward_floor={str(floor).lower()}"])
        env, _ = make_train_env(cfg)
        env.reset()
        for _ in range(2000):  # full reverse thrust leaves the workspace within 0.1 s
            _, _, dones, infos = env.step(np.full((2, 1), -1.0, dtype=np.float32))
            if dones.all():
                return env.get_original_reward(), infos
        raise AssertionError("no failure")

    floored, infos = drive_into_a_failure(True)
    assert np.all(floored == np.float32(-1.0e4))  # -step_cost_max / (1 - gamma)
    assert all(i["episode"]["r"] < -3e5 for i in infos)  # the env's own return, unfloored
    raw, _ = drive_into_a_failure(False)
    assert np.all(raw < -3e5)
