"""Master and slave as two agents: the batched team env against the PettingZoo env, truncation
bootstrapping, independent networks, mixed teams, and a trained team as a controller."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from smc_gym.agents.core.io import jsonable
from smc_gym.agents.core.rollout import evaluate_batched, rollout_batched
from smc_gym.agents.learning import config as train_config
from smc_gym.agents.learning.refs import run_factory
from smc_gym.agents.learning.sb3_vec import SB3VecEnv
from smc_gym.agents.learning.team import (
    AGENTS,
    TEAM_OBS_DIM,
    PerAgentPolicy,
    TeamVectorEnv,
    team_agents,
)
from smc_gym.agents.learning.train import run_dir_for, train
from smc_gym.baselines.bilateral import BilateralSMC, SMCSide
from smc_gym.config import ConfigError
from smc_gym.pz import bilateral_v0
from smc_gym.tasks import TASK_SPECS

SHORT = {"time_limit": 0.05}  # 200 steps at control_dt = 0.25 ms on randomized


def _pz_envs(n, seed, scenario="randomized", **kw):
    envs = [bilateral_v0.parallel_env(scenario=scenario, **kw) for _ in range(n)]
    return envs, [e.reset(seed=seed + i)[0] for i, e in enumerate(envs)]


@pytest.mark.parametrize("actions", ["random", "failing"])
def test_team_rows_rewards_and_episode_ends_are_the_pettingzoo_envs(actions):
    n, seed = 3, 40
    env = TeamVectorEnv(n, "randomized", "shared", autoreset_mode="SameStep", **SHORT)
    obs, _ = env.reset(seed=seed)
    pz, pobs = _pz_envs(n, seed, **SHORT)
    rng = np.random.default_rng(0)
    ends, worst, failures = 0, 0.0, 0
    for _ in range(450):
        for i in range(n):
            assert np.array_equal(obs[i], np.r_[pobs[i]["master"], 1.0, 0.0])
            assert np.array_equal(obs[n + i], np.r_[pobs[i]["slave"], 0.0, 1.0])
        if actions == "random":
            a = rng.uniform(-0.5, 0.5, (2 * n, 1)).astype(np.float32)
        else:  # master pushes, slave pulls: an over-speed failure within 50 steps
            a = np.r_[np.ones(n), -np.ones(n)].astype(np.float32)[:, None]
        obs, r, term, trunc, info = env.step(a)
        worst, failures = min(worst, r.min()), failures + int(term.sum())
        for i, p in enumerate(pz):
            o, rew, te, tr, _ = p.step({"master": a[i], "slave": a[n + i]})
            assert (r[i], r[n + i]) == (rew["master"], rew["slave"])
            assert term[i] == term[n + i] == te["master"]
            assert trunc[i] == trunc[n + i] == tr["master"]
            if te["master"] or tr["master"]:
                ends += 1
                assert np.array_equal(info["final_obs"][i][:11], o["master"])
                assert np.array_equal(info["final_obs"][n + i][:11], o["slave"])
                o = p.reset()[0]
            pobs[i] = o
    assert ends >= 2 * n
    if actions == "failing":  # the failure reward reached both agents' rows
        assert failures >= 2 * n and worst < -100  # below the per-step bound


def test_time_limit_is_a_truncation_sb3_bootstraps_from():
    n = 2
    sb3 = SB3VecEnv(TeamVectorEnv(n, "randomized", "shared", autoreset_mode="SameStep", **SHORT))
    sb3.seed(7)
    sb3.reset()
    pz, _ = _pz_envs(n, 7, **SHORT)
    dones = np.zeros(2 * n, dtype=bool)
    while not dones.any():
        obs, _, dones, infos = sb3.step(np.zeros((2 * n, 1), np.float32))
        last = [p.step({"master": np.zeros(1), "slave": np.zeros(1)})[0] for p in pz]
    assert dones.all() and all(not p.agents for p in pz)
    for row, info in enumerate(infos):
        assert info["TimeLimit.truncated"] is True
        agent, i = AGENTS[row // n], row % n
        assert np.array_equal(info["terminal_observation"][:11], last[i][agent])
        assert not np.array_equal(info["terminal_observation"], obs[row])  # next episode


def test_mixed_team_with_the_smc_half_is_the_smc_bit_for_bit():
    n, seed = 4, 11
    env = TeamVectorEnv(n, "steel", "slave", fixed="smc")
    rows, _ = env.reset(seed=seed)
    half = SMCSide(env.nominal, "slave", n, BilateralSMC(env.nominal).params)
    half.reset()
    plain = rollout_batched("bilateral", "smc", "steel", list(range(seed, seed + n)))
    f_e = []
    for _ in range(len(plain[0].signals["t"])):
        assert np.all(rows[:, 11:] == [0.0, 1.0])
        rows, _, term, trunc, info = env.step(half.act(rows[:, :11]))
        f_e.append(info["f_e"].copy())
        done = term | trunc
        half.reset(done) if done.any() else None
    f_e = np.array(f_e)
    for i, tr in enumerate(plain):
        assert f_e[:, i].tobytes() == tr.signals["f_e"].tobytes()


def _ppo_on(mode, n=2):
    from stable_baselines3 import PPO

    venv = SB3VecEnv(TeamVectorEnv(n, "sponge", mode, autoreset_mode="SameStep", **SHORT))
    return PPO(PerAgentPolicy, venv, n_steps=16, batch_size=32, seed=0, device="cpu",
               policy_kwargs={"net_arch": [8]})


def test_independent_agents_share_no_parameter():
    model = _ppo_on("independent")
    pol = model.policy
    obs = torch.tensor(np.random.default_rng(1).normal(size=(6, TEAM_OBS_DIM)),
                       dtype=torch.float32)
    obs[:3, -2:], obs[3:, -2:] = torch.tensor([1.0, -1.0]), torch.tensor([-1.0, 1.0])
    before = pol._predict(obs, deterministic=True).clone()
    with torch.no_grad():
        for p in pol.agent_policies[1].parameters():
            p.add_(0.5)
    after = pol._predict(obs, deterministic=True)
    assert torch.equal(before[:3], after[:3]) and not torch.equal(before[3:], after[3:])
    values, log_prob, _ = pol.evaluate_actions(obs[:3], torch.zeros(3, 1))
    (values.sum() + log_prob.sum()).backward()
    assert all(p.grad is None or not p.grad.any() for p in pol.agent_policies[1].parameters())
    assert any(p.grad is not None and p.grad.any() for p in pol.agent_policies[0].parameters())
    ids = {id(p) for p in pol.optimizer.param_groups[0]["params"]}
    assert ids == {id(p) for p in pol.parameters()}


def test_independent_model_round_trips_through_save_and_load(tmp_path):
    from stable_baselines3 import PPO

    model = _ppo_on("independent")
    model.learn(64)
    obs = np.random.default_rng(2).normal(size=(4, TEAM_OBS_DIM)).astype(np.float32)
    obs[:2, -2:], obs[2:, -2:] = [1, 0], [0, 1]
    model.save(tmp_path / "m.zip")
    loaded = PPO.load(tmp_path / "m.zip", device="cpu")
    assert isinstance(loaded.policy, PerAgentPolicy)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0],
                                  loaded.predict(obs, deterministic=True)[0])


def _tiny_run(tmp_path, mode, fixed="smc"):
    cfg = train_config.resolve({
        "name": f"t_{mode}", "task": "bilateral", "scenario": "sponge",
        "env": {"time_limit": 0.2},
        "algo": {"name": "ppo", "n_steps": 64, "batch_size": 128, "n_epochs": 1},
        "train": {"total_timesteps": 1024, "num_envs": 4, "seed": 2},
        "team": {"mode": mode, "fixed": fixed},
        "eval": {"validation_episodes": 2, "validation_freq": 512, "final_episodes": 2,
                 "final_scenarios": []}})
    run_dir = run_dir_for(cfg, tmp_path)
    compute = train(cfg, run_dir, command="pytest", progress=False)
    return run_dir, compute


@pytest.mark.parametrize("mode", ["shared", "independent", "slave", "master"])
def test_a_trained_team_scores_the_same_through_pettingzoo(mode, tmp_path):
    run_dir, compute = _tiny_run(tmp_path, mode)
    rows = 2 if mode in ("shared", "independent") else 1
    assert compute["sim_steps"] * rows == compute["env_steps"]
    task, factory, _ = run_factory(run_dir)
    seed, scenario = 1_000_003, "steel"
    batched = evaluate_batched(task, factory, scenario, [seed])[0]

    env = bilateral_v0.parallel_env(scenario=scenario)
    pols = team_agents(run_dir, env.nominal)
    assert set(pols) == set(AGENTS)
    obs, info = env.reset(seed=seed)
    for p in pols.values():
        p.reset()
    spec = TASK_SPECS["bilateral"]
    signals = {k: [] for k in spec.signals}
    failure = ""
    while env.agents:
        obs, _, terms, _, infos = env.step({a: pols[a](obs[a]) for a in env.agents})
        for k in spec.signals:
            signals[k].append(infos["master"][k])
        failure = infos["master"].get("failure", "") if terms["master"] else failure
    params = jsonable(dataclasses.asdict(env.params))
    pz = spec.score({k: np.array(v) for k, v in signals.items()}, params, bool(failure))
    assert {k: v for k, v in batched.items() if k != "seed"} == pz


def test_a_single_agent_run_cannot_be_split_into_agents(tmp_path):
    run_dir, _ = _tiny_run(tmp_path, "none")
    env = bilateral_v0.parallel_env()
    with pytest.raises(ConfigError, match="single-agent run"):
        team_agents(run_dir, env.nominal)


def test_a_trained_run_can_be_the_fixed_side(tmp_path):
    pair, _ = _tiny_run(tmp_path / "a", "shared")
    run_dir, _ = _tiny_run(tmp_path / "b", "slave", fixed=str(pair))
    task, factory, _ = run_factory(run_dir)
    m = evaluate_batched(task, factory, "sponge", [1_000_000])[0]
    assert np.isfinite(m["cost"])
    env = bilateral_v0.parallel_env()
    assert set(team_agents(run_dir, env.nominal)) == set(AGENTS)


@pytest.mark.parametrize("raw,needle", [
    ({"task": "contact", "team": {"mode": "shared"}}, "needs task bilateral"),
    ({"task": "bilateral", "team": {"mode": "independent"}, "algo": {"name": "sac"}},
     "ppo only"),
    ({"task": "bilateral", "team": {"mode": "shared"}, "residual": {"enabled": True}},
     "cannot be combined"),
    ({"task": "bilateral", "team": {"mode": "slave", "fixed": "nope"}}, "team.fixed"),
    ({"task": "bilateral", "team": {"mode": "pair"}}, "team.mode"),
    ({"task": "bilateral", "team": {"mode": "independent"},
      "algo": {"name": "ppo", "use_sde": True}}, "use_sde"),
    ({"task": "bilateral", "team": {"fixd": "smc"}}, "team.fixd"),
])
def test_bad_team_configs_are_one_line_errors(raw, needle):
    with pytest.raises(ConfigError) as err:
        train_config.resolve({"name": "x", **raw})
    assert needle in str(err.value) and "\n" not in str(err.value)
