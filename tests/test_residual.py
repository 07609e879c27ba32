"""Residual-on-SMC hybrids: a zero residual is the SMC, bit for bit; the integrate choice."""

import gymnasium as gym
import numpy as np
import pytest

from smc_gym.agents.core.rollout import evaluate_batched, rollout_batched
from smc_gym.agents.learning.residual import HybridController, ResidualVectorEnv, base_controller
from smc_gym.tasks import TASK_SPECS

CASES = [("contact", "nominal-limit12", "both", {"time_limit": 0.6}),
         ("bilateral", "steel", "both", {"time_limit": 0.8}),
         ("bilateral", "sponge", "slave", {"time_limit": 0.8}),
         ("bilateral", "sponge", "master", {"time_limit": 0.8})]


class Constant:
    def __init__(self, value, dim):
        self.value, self.dim = value, dim

    def act(self, obs):
        return np.full((len(obs), self.dim), self.value)


def _hybrid(task, side, value=0.0, integrate="own", authority=0.3):
    def factory(nominal, n):
        dim = 1 if task == "contact" or side != "both" else 2
        return HybridController(base_controller(task, nominal, n, integrate=integrate),
                                Constant(value, dim), authority, side)
    return factory


@pytest.mark.parametrize(("task", "scenario", "side", "env"), CASES)
def test_zero_residual_hybrid_is_the_smc_bit_for_bit(task, scenario, side, env):
    seeds = [3, 4, 5]
    smc = rollout_batched(task, "smc", scenario, seeds, env_overrides=env)
    hyb = rollout_batched(task, _hybrid(task, side), scenario, seeds, env_overrides=env)
    for a, b in zip(smc, hyb):
        for k in TASK_SPECS[task].signals:
            assert a.signals[k].tobytes() == b.signals[k].tobytes(), k


@pytest.mark.parametrize(("task", "scenario", "side", "env"), CASES[:2])
def test_residual_envs_with_zero_action_reproduce_the_smc(task, scenario, side, env):
    spec = TASK_SPECS[task]
    seeds = [7, 8]
    ref = rollout_batched(task, "smc", scenario, seeds, env_overrides=env)
    venv = ResidualVectorEnv(task, 2, scenario, side=side, autoreset_mode="SameStep", **env)
    single = gym.make(spec.env_id.replace("-v0", "Residual-v0"), scenario=scenario, side=side,
                      **env)
    obs, _ = venv.reset(seed=seeds)
    o1, _ = single.reset(seed=seeds[1])
    assert np.array_equal(obs[1], o1)
    zeros = np.zeros((2,) + venv.single_action_space.shape, dtype=np.float32)
    for k in range(len(ref[0].signals["t"])):
        obs, r, term, trunc, info = venv.step(zeros)
        o1, r1, *_, i1 = single.step(zeros[1])
        last = bool(term[1] or trunc[1])  # same-step autoreset: obs is the next episode's
        assert np.array_equal(info["final_obs"][1] if last else obs[1], o1) and r[1] == r1
        vinfo = info["final_info"] if last else info
        for name in spec.signals:
            assert vinfo[name][0] == ref[0].signals[name][k], (name, k)
            assert i1[name] == ref[1].signals[name][k], (name, k)
    assert (term | trunc).all()
    assert info["final_obs"][0].shape == obs[0].shape


def test_augmented_observation_carries_the_base_action():
    env = gym.make("smc_gym/Contact1DResidual-v0", scenario="nominal")
    obs, info = env.reset(seed=0)
    assert obs.shape == (env.unwrapped.observation_space.shape[0] + 1,)
    assert obs[-1] == np.float32(info["u_base"][0])
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan], dtype=np.float32))


def test_own_integration_cancels_a_persistent_residual_applied_keeps_it():
    seeds = [11, 12, 13]
    env = {"time_limit": 1.0}
    base = np.mean([m["track_rmse"] for m in evaluate_batched("contact", "smc", "nominal",
                                                              seeds, env_overrides=env)])
    own = np.mean([m["track_rmse"] for m in evaluate_batched(
        "contact", _hybrid("contact", "both", 0.2, "own"), "nominal", seeds,
        env_overrides=env)])
    applied = np.mean([m["track_rmse"] for m in evaluate_batched(
        "contact", _hybrid("contact", "both", 0.2, "applied"), "nominal", seeds,
        env_overrides=env)])
    # the SMC's integral action absorbs a constant offset on its own output ...
    assert own < 3 * base
    # ... but a correction it integrates keeps adding up, and the SMC must fight it
    assert applied > 3 * own


def test_plain_sb3_trains_on_the_registered_residual_id():
    """A user without this project's CLI: SB3's own make_vec_env on the registered id."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env("smc_gym/Contact1DResidual-v0", n_envs=2, seed=0,
                        env_kwargs={"scenario": "nominal", "time_limit": 0.1, "authority": 0.1})
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(256)
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (2, 1) and np.all(np.abs(action) <= 1)


@pytest.mark.slow  # rl_zoo3's own training loop; the registered ids are tested in the default run
def test_rl_zoo3_trains_on_the_registered_residual_id(tmp_path):
    """rl_zoo3's own training script with --gym-packages smc_gym (the README's command)."""
    pytest.importorskip("rl_zoo3")
    import subprocess
    import sys

    from stable_baselines3 import PPO

    (tmp_path / "hp.yml").write_text(
        "smc_gym/Contact1DResidual-v0:\n  n_envs: 2\n  n_timesteps: 1024\n"
        "  policy: 'MlpPolicy'\n  n_steps: 256\n  batch_size: 256\n  n_epochs: 1\n"
        "  env_kwargs: {scenario: nominal, authority: 0.2, time_limit: 0.3}\n")
    out = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env",
         "smc_gym/Contact1DResidual-v0", "--gym-packages", "smc_gym", "--conf-file", "hp.yml",
         "-f", "logs", "--seed", "3", "--device", "cpu", "--eval-freq", "-1"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    zips = list((tmp_path / "logs/ppo").glob("*/smc_gym-Contact1DResidual-v0.zip"))
    assert zips, list((tmp_path / "logs").rglob("*"))
    model = PPO.load(zips[0], device="cpu")
    assert model.observation_space.shape == (12,) and model.action_space.shape == (1,)
