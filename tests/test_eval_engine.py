"""The evaluation engine (``rollout_group``, ``DeterministicPredictor``, ``group_cells``) gives
the episodes of the plain loop, bit for bit: ``gym.make_vec`` with its ``info`` dicts, one
suite at a time, and SB3's own ``predict`` on every step.

The plain loop below is what the engine replaced; it reads only public APIs, so it is the
reference the faster path is held to on the SMC and on every shipped agent.
"""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from smc_gym.agents.benchmark.cells import group_cells, run_group
from smc_gym.agents.benchmark.config import shipped_agents, shipped_runs
from smc_gym.agents.core.io import strict_json
from smc_gym.agents.core.rollout import evaluate_batched, evaluate_group, rollout_group
from smc_gym.agents.core.seeds import eval_seeds
from smc_gym.tasks import TASK_SPECS

# 20 episodes per suite, two suites: a policy's forward pass sees 20 rows in the plain loop
# and 40 in the engine. (At 1, 2 or 10 rows MKL rounds some actions differently from a larger
# batch; from 16 rows on it has given the same bits for every batch size measured.)
SEEDS = list(eval_seeds(20))
#: one second of each episode: every part of the loop runs, at a tenth of the cost (the full
#: episodes of every shipped seed are held to their recorded costs in tests/test_shipped.py)
SHORT = {"time_limit": 1.0}


def plain_metrics(task, factory_or_name, scenario, seeds, env=SHORT):
    """One suite, the loop of Gymnasium's docs: step with the controller's action, read the
    true signals from ``info``, stop each episode at its end."""
    from smc_gym.agents.core.rollout import Trajectory, build_controller

    spec = TASK_SPECS[task]
    venv = gym.make_vec(spec.env_id, num_envs=len(seeds), scenario=scenario, **env)
    nominal = venv.unwrapped.nominal
    ctrl = build_controller(task, factory_or_name, nominal, len(seeds))
    obs, _ = venv.reset(seed=seeds)
    params = list(venv.unwrapped.params)
    names = venv.unwrapped.failures
    ctrl.reset()
    rows = {k: [] for k in spec.signals}
    ended = np.zeros(len(seeds), dtype=bool)
    length = np.zeros(len(seeds), dtype=int)
    failure = [""] * len(seeds)
    step = 0
    while not ended.all():
        action = ctrl.act(obs)
        obs, _, term, trunc, info = venv.step(
            np.asarray(action, dtype=np.float32).reshape(venv.action_space.shape))
        step += 1
        for k in spec.signals:
            rows[k].append(np.array(info[k], dtype=np.float64))
        new = (term | trunc) & ~ended
        length[new] = step
        for i in np.flatnonzero(new & term):
            failure[i] = names[int(info["failure"][i])]
        ended |= new
    venv.close()
    sig = {k: np.stack(v) for k, v in rows.items()}
    out = []
    for i, seed in enumerate(seeds):
        import dataclasses

        t = Trajectory({k: sig[k][:length[i], i].copy() for k in spec.signals},
                       {"task": task, "seed": seed, "failure": failure[i],
                        "params": json.loads(strict_json(dataclasses.asdict(params[i])))})
        out.append({"seed": seed, **t.metrics()})
    return out


def _two_suites(task):
    names = TASK_SPECS[task].scenarios.names()
    return [s for s in ("randomized", "heldout") if s in names]


@pytest.mark.parametrize("task", list(TASK_SPECS))
def test_the_engine_gives_the_plain_loops_episodes_for_the_smc(task):
    suites = _two_suites(task)
    plain = [plain_metrics(task, "smc", s, SEEDS) for s in suites]
    fast = evaluate_group(task, "smc", [(s, SHORT, SEEDS) for s in suites])
    assert strict_json(fast) == strict_json(plain)


@pytest.mark.parametrize("agent", shipped_agents())
def test_the_engine_gives_the_plain_loops_episodes_for_every_shipped_agent(agent):
    pytest.importorskip("stable_baselines3")
    import torch

    from smc_gym.agents.learning import policy
    from smc_gym.agents.learning.refs import run_factory

    torch.set_num_threads(1)
    task, factory, _ = run_factory(shipped_runs(agent)[0])
    suites = _two_suites(task)
    fast = evaluate_group(task, factory, [(s, SHORT, SEEDS) for s in suites])
    with pytest.MonkeyPatch.context() as m:
        m.setattr(policy.DeterministicPredictor, "__call__",
                  lambda self, o: self.policy.predict(o, deterministic=True)[0])
        plain = [plain_metrics(task, factory, s, SEEDS) for s in suites]
    assert strict_json(fast) == strict_json(plain)


def test_the_predictor_returns_what_sb3_predict_returns():
    pytest.importorskip("stable_baselines3")
    from smc_gym.agents.learning.policy import DeterministicPredictor, load_model

    model, _ = load_model(shipped_runs("contact_residual_ppo")[0])
    rng = np.random.default_rng(0)
    obs = rng.standard_normal((64, *model.observation_space.shape)).astype(np.float32) * 3
    predict = DeterministicPredictor(model.policy)
    expected, _ = model.predict(obs, deterministic=True)
    assert np.array_equal(predict(obs), expected)
    # SB3's train() switches the policy to training mode; the predictor switches it back
    model.policy.set_training_mode(True)
    assert np.array_equal(predict(obs), expected)
    assert not model.policy.training


def test_a_group_of_cells_stores_what_each_cell_gives_alone():
    cells = [{"kind": "eval", "task": "contact", "ref": "smc", "scenario": s, "env": env,
              "seeds": SEEDS, "version": "v"}
             for s, env in (("randomized", {}), ("heldout", {}), ("randomized",
                                                                  {"mass_scale": 1.6}))]
    groups = group_cells(cells)
    assert [len(g) for g in groups] == [3]
    results = run_group(groups[0])
    for cell, res in zip(groups[0], results):
        assert res["ok"]
        alone = evaluate_batched("contact", "smc", cell["scenario"], SEEDS, cell["env"])
        assert strict_json(res["result"]["metrics"]) == strict_json(alone)


def test_groups_hold_at_most_group_rows_episodes_and_outside_policies_go_alone():
    from smc_gym.agents.benchmark.cells import GROUP_ROWS

    seeds = list(eval_seeds(100))
    cells = [{"kind": "eval", "task": "contact", "ref": "smc", "scenario": "randomized",
              "env": {"mass_scale": v}, "seeds": seeds, "version": "v"} for v in range(11)]
    cells.append({"kind": "eval", "task": "contact", "ref": "examples/pid_policy.py:make",
                  "scenario": "randomized", "env": {}, "seeds": seeds, "version": "v"})
    groups = group_cells(cells)
    assert all(sum(len(c["seeds"]) for c in g) <= GROUP_ROWS for g in groups)
    assert sorted(len(g) for g in groups) == [1, 1, 5, 5]
    assert sum(len(g) for g in groups) == len(cells)


def test_a_failing_group_reports_every_cell_and_raises_nothing():
    cells = [{"kind": "eval", "task": "contact", "ref": "smc", "scenario": s, "env": {},
              "seeds": SEEDS, "version": "v"} for s in ("randomized", "no-such-scenario")]
    results = run_group(cells)
    assert [r["ok"] for r in results] == [False, False]
    assert all("no-such-scenario" in r["error"] for r in results)


def test_an_observer_watches_one_job_only():
    with pytest.raises(ValueError, match="one job"):
        rollout_group("contact", "smc", [("randomized", {}, SEEDS), ("heldout", {}, SEEDS)],
                      observer=object())


def test_jobs_of_other_lengths_delays_and_control_intervals_give_their_own_episodes():
    """One group whose jobs differ in episode length (the shorter stop being stepped), in
    channel delay (a deeper shared buffer) and in control interval (run apart): each job's
    episodes are those it gives alone, failures included."""
    jobs = [("randomized-delay", {"time_limit": 0.8}, SEEDS),
            ("nominal", {"time_limit": 0.3}, SEEDS[:5]),
            ("randomized", {"time_limit": 0.5, "control_dt": 2e-3}, SEEDS[5:12]),
            ("heldout", {"time_limit": 0.6}, SEEDS[3:9])]
    fast = evaluate_group("contact", "smc", jobs)
    alone = [plain_metrics("contact", "smc", sc, seeds, env) for sc, env, seeds in jobs]
    assert strict_json(fast) == strict_json(alone)
    # a controller that fails some episodes early: their ends are recorded where they fail
    pytest.importorskip("stable_baselines3")
    from smc_gym.agents.learning.refs import run_factory

    _, factory, _ = run_factory(shipped_runs("contact_ppo")[0])
    over = [("heldout", {"time_limit": 0.8, "x_limit": 0.02}, SEEDS),
            ("randomized", {"time_limit": 0.4}, SEEDS[2:18])]  # MKL: >= 16 rows alone
    fast = evaluate_group("contact", factory, over)
    assert any(m["failed"] for m in fast[0])
    alone = [plain_metrics("contact", factory, sc, seeds, env) for sc, env, seeds in over]
    assert strict_json(fast) == strict_json(alone)


def test_jobs_with_other_nominal_models_get_their_own_controllers():
    """Suites whose nominal models differ share the simulator but not the controller: each
    job's rows are driven by a controller built from its own nominal model."""
    m0 = TASK_SPECS["contact"].params_cls().m0
    jobs = [("randomized", {"time_limit": 0.6}, SEEDS),
            ("randomized", {"time_limit": 0.4, "m0": 1.25 * m0}, SEEDS[4:12]),
            ("heldout", {"time_limit": 0.5}, SEEDS[:6])]
    fast = evaluate_group("contact", "smc", jobs)
    alone = [plain_metrics("contact", "smc", sc, seeds, env) for sc, env, seeds in jobs]
    assert strict_json(fast) == strict_json(alone)
    assert strict_json(fast[1]) != strict_json(
        [plain_metrics("contact", "smc", "randomized", SEEDS[4:12], {"time_limit": 0.4})][0])
