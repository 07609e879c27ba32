"""Training runs end to end: configs, run folders, resume, SIGINT, learned controllers."""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from smc_gym.agents.core.rollout import rollout_batched
from smc_gym.agents.learning import config as train_config
from smc_gym.agents.learning.policy import learning_code_version
from smc_gym.agents.learning.refs import controller_factory
from smc_gym.agents.learning.train import (
    final_evaluation,
    make_model,
    make_train_env,
    run_dir_for,
    train,
)
from smc_gym.config import ConfigError

CONFIGS = sorted(Path(__file__).resolve().parents[1].glob("configs/train/*.yaml"))
#: a few thousand steps on short episodes: enough to exercise every part of a run
SMOKE = ["train.total_timesteps=2048", "train.num_envs=8", "env.time_limit=0.2",
         "eval.validation_episodes=2", "eval.validation_freq=1024", "eval.final_episodes=3",
         "eval.final_scenarios=[]"]


def _smoke(path: Path, extra=()):
    cfg = train_config.load(path, SMOKE + list(extra))
    a = cfg["algo"]
    if a["name"] in ("ppo", "recurrent_ppo"):
        a.update(n_steps=64, batch_size=128, n_epochs=1)
    else:
        a.update(learning_starts=64, batch_size=64, buffer_size=4096)
    return cfg


def test_shipped_configs_exist_for_every_mode():
    names = {p.stem for p in CONFIGS}
    for need in ("contact_ppo", "contact_sac", "contact_td3", "bilateral_ppo",
                 "contact_residual_ppo", "contact_residual_sac", "bilateral_residual_ppo",
                 "bilateral_residual_slave_ppo", "bilateral_two_agent_shared_ppo",
                 "bilateral_two_agent_independent_ppo", "bilateral_learned_slave_smc_master",
                 "bilateral_learned_master_smc_slave"):
        assert need in names


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_every_shipped_config_trains_end_to_end(path, tmp_path):
    cfg = _smoke(path)
    run_dir = run_dir_for(cfg, tmp_path)
    compute = train(cfg, run_dir, command="pytest", progress=False)
    assert compute["env_steps"] >= 2048
    # validation's part of the run is recorded (a smoke run validates at least twice)
    assert 0 < compute["validation_cpu_seconds"] < compute["cpu_seconds"]
    assert compute["validation_share"] == pytest.approx(
        compute["validation_cpu_seconds"] / compute["cpu_seconds"])
    for f in ("config.yaml", "command.txt", "versions.json", "model.zip", "vecnormalize.pkl",
              "best_model.zip", "progress.csv", "compute.json", "checkpoint/state.json"):
        assert (run_dir / f).is_file(), f
    rows = (run_dir / "progress.csv").read_text().splitlines()
    assert rows[0].startswith("steps,seconds") and len(rows) >= 2
    last = dict(zip(rows[0].split(","), rows[-1].split(",")))
    assert int(last["steps"]) == compute["env_steps"] and float(last["val_cost_mean"]) > 0
    ev = final_evaluation(cfg, run_dir, progress=False)
    s = ev["scenarios"][cfg["scenario"]]
    assert np.isfinite(s["metrics"]["cost"]["mean"]) and s["episodes"] == 3
    assert yaml.safe_load((run_dir / "config.yaml").read_text()) == cfg
    # the digest a benchmark checks before reusing the run (tests/test_benchmark.py)
    assert json.loads((run_dir / "versions.json").read_text())["code"] == \
        learning_code_version(cfg["task"])
    if importlib.util.find_spec("tensorboard"):  # in the dev extra
        # one writer for the run, not one per chunk (SB3's own would open one per learn call)
        assert len(list((run_dir / "tb").rglob("events.out.tfevents.*"))) == 1, \
            "not one TensorBoard log"


def test_untrained_residual_policy_is_the_smc(tmp_path):
    path = next(p for p in CONFIGS if p.stem == "contact_residual_ppo")
    cfg = _smoke(path)
    env, _ = make_train_env(cfg)
    model = make_model(cfg, env, None)
    run_dir = tmp_path / "r"
    run_dir.mkdir()
    (run_dir / "config.yaml").write_text(yaml.safe_dump(cfg))
    model.save(run_dir / "model.zip")
    env.save(run_dir / "vecnormalize.pkl")
    task, factory, _ = controller_factory(str(run_dir))
    seeds = [5, 6]
    kw = {"time_limit": 0.3}
    a = rollout_batched(task, factory, "nominal", seeds, env_overrides=kw)
    b = rollout_batched(task, "smc", "nominal", seeds, env_overrides=kw)
    for x, y in zip(a, b):
        assert x.signals["u"].tobytes() == y.signals["u"].tobytes()


def test_bad_configs_are_one_line_errors(tmp_path):
    base = {"name": "x", "task": "contact"}
    bad = [({"name": "x"}, "task"), ({**base, "foo": 1}, "unknown key 'foo'"),
           ({**base, "train": {"sed": 1}}, "train.sed"),
           ({**base, "algo": {"name": "dqn"}}, "algo.name"),
           ({**base, "algo": {"name": "ppo", "buffer_size": 9}}, "algo.buffer_size"),
           ({**base, "algo": {"name": "ppo", "policy_kwargs": "dict(net_arch=[64])"}},
            "algo.policy_kwargs"),
           ({**base, "algo": {"name": "ppo", "policy_kwargs": {"activation_fn": "Tanh"}}},
            "activation_fn"),
           ({**base, "env": {"m00": 1.0}}, "m00"), ({**base, "scenario": "sponge"}, "sponge"),
           ({**base, "train": {"seed": 1_000_000}}, "train.seed"),
           ({**base, "train": {"num_envs": 0}}, "train.num_envs"),
           ({**base, "train": {"total_timesteps": 1.5}}, "train.total_timesteps"),
           ({**base, "residual": {"enabled": True, "side": "slave"}}, "side"),
           ({**base, "residual": {"enabled": True, "base": "nope"}}, "residual.base"),
           ({**base, "residual": {"authority": -1}}, "residual.authority"),
           ({**base, "eval": {"final_scenarios": ["nope"]}}, "nope"),
           ({**base, "normalize": {"obs": "yes"}}, "normalize.obs"),
           ([1, 2], "mapping")]
    for raw, needle in bad:
        with pytest.raises(ConfigError) as err:
            train_config.resolve(raw)
        msg = str(err.value)
        assert needle in msg and "\n" not in msg, (raw, msg)
    with pytest.raises(ConfigError, match="does not exist"):
        train_config.load(tmp_path / "missing.yaml")
    (tmp_path / "bad.yaml").write_text("name: [unclosed")
    with pytest.raises(ConfigError, match="not valid YAML"):
        train_config.load(tmp_path / "bad.yaml")
    (tmp_path / "ok.yaml").write_text("name: x\ntask: contact\n")
    with pytest.raises(ConfigError, match="section"):
        train_config.load(tmp_path / "ok.yaml", ["nosection.key=1"])
    cfg = train_config.load(tmp_path / "ok.yaml", ["algo.learning_rate=3e-4",
                                                   "algo.policy_kwargs={net_arch: [32, 32]}"])
    assert cfg["algo"]["learning_rate"] == 3e-4
    # a mapping set with --set merges key by key over the defaults (configs/train_defaults.yaml)
    assert cfg["algo"]["policy_kwargs"] == {"net_arch": [32, 32], "activation_fn": "tanh",
                                            "log_std_init": -1.0}


def _cli(args, cwd, **kw):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "smc_gym.agents.cli", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


# the two-agent case takes half a minute: the slow run covers it, the default run the contact one
@pytest.mark.parametrize("task,team,rows", [
    ("contact", "none", 1),
    pytest.param("bilateral", "shared", 2, marks=pytest.mark.slow)])
def test_sigint_checkpoints_and_resume_reaches_the_total_exactly(task, team, rows, tmp_path):
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(yaml.safe_dump({
        "name": "sig", "task": task, "env": {"time_limit": 0.2},
        "algo": {"name": "ppo", "n_steps": 64, "batch_size": 256, "n_epochs": 1},
        "train": {"total_timesteps": 64 * 8 * rows * 200, "num_envs": 8, "seed": 3},
        "team": {"mode": team},
        "eval": {"validation_episodes": 2, "validation_freq": 10**6, "final_episodes": 2,
                 "final_scenarios": []}}))
    proc = _cli(["train", str(cfg_path), "--quiet", "--no-eval"], tmp_path)
    progress = tmp_path / "runs/sig/3/progress.csv"
    deadline = time.time() + 120
    while time.time() < deadline and not (progress.exists()
                                          and len(progress.read_text().splitlines()) > 3):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "--resume" in out
    state = json.loads((tmp_path / "runs/sig/3/checkpoint/state.json").read_text())
    chunk = 64 * 8 * rows  # one rollout of every agent row
    assert 0 < state["steps"] < chunk * 200 and state["steps"] % chunk == 0
    proc = _cli(["train", "--resume", "runs/sig/3", "--quiet", "--no-eval"], tmp_path)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    compute = json.loads((tmp_path / "runs/sig/3/compute.json").read_text())
    assert compute["env_steps"] == chunk * 200 and compute["sim_steps"] == 64 * 8 * 200
    steps = [int(r.split(",")[0]) for r in progress.read_text().splitlines()[1:]]
    assert steps == sorted(set(steps)) and steps[-1] == chunk * 200  # none lost or repeated
    assert np.all(np.diff(steps) == chunk)


def test_the_untrained_hybrid_is_the_first_validation_point_and_candidate(tmp_path):
    import csv

    from smc_gym.agents.core.rollout import evaluate_batched
    from smc_gym.agents.core.seeds import validation_seeds
    from smc_gym.agents.learning.train import train

    path = next(p for p in CONFIGS if p.stem == "contact_residual_ppo")
    cfg = _smoke(path, ["eval.validation_episodes=4", "eval.validation_freq=100000"])
    compute = train(cfg, tmp_path / "r", progress=False)
    rows = list(csv.DictReader((tmp_path / "r" / "progress.csv").open()))
    assert rows[0]["steps"] == "0" and rows[-1]["val_cost_mean"]
    smc = evaluate_batched("contact", "smc", cfg["scenario"], validation_seeds(4),
                           env_overrides=cfg["env"])
    # step 0 is the SMC itself (the residual starts at zero), on the same validation seeds
    smc_costs = [m["cost"] for m in smc]
    assert float(rows[0]["val_cost_mean"]) == pytest.approx(np.mean(smc_costs), rel=1e-12)
    assert float(rows[0]["val_cost_geomean"]) == pytest.approx(
        np.exp(np.mean(np.log(smc_costs))), rel=1e-12)
    # the model kept is the best by the benchmark's statistic, the geometric mean
    validated = [(float(r["val_cost_geomean"]), int(r["steps"])) for r in rows
                 if r["val_cost_geomean"]]
    best_cost, best_steps = min(validated)  # the earliest of equal costs: min on (cost, steps)
    assert (compute["best_val_cost"], compute["best_steps"]) == (best_cost, best_steps)


def test_on_validation_can_stop_a_run(tmp_path):
    from smc_gym.agents.learning.train import train

    path = next(p for p in CONFIGS if p.stem == "contact_ppo")
    cfg = _smoke(path, ["eval.validation_episodes=4", "eval.validation_freq=64"])
    seen = []
    compute = train(cfg, tmp_path / "r", progress=False,
                    on_validation=lambda steps, costs: seen.append((steps, len(costs))) or
                    steps > 0)
    assert compute["stopped"] and seen[0] == (0, 4) and len(seen) == 2
    assert compute["env_steps"] < cfg["train"]["total_timesteps"]


def test_a_run_with_an_observation_history_trains_and_evaluates(tmp_path):
    from smc_gym.agents.learning.train import train

    path = next(p for p in CONFIGS if p.stem == "contact_residual_ppo")
    cfg = _smoke(path, ["memory.history=3"])
    assert cfg["memory"] == {"history": 3}
    train(cfg, tmp_path / "r", progress=False)
    task, factory, _ = controller_factory(str(tmp_path / "r"))
    trajs = rollout_batched(task, factory, "nominal", [1, 2], env_overrides={"time_limit": 0.2})
    assert all(np.isfinite(t.signals["u"]).all() for t in trajs)
    # the policy's input is the hybrid's observation with 3 steps of history
    model_dim = __import__("stable_baselines3").PPO.load(tmp_path / "r" / "model.zip") \
        .observation_space.shape[0]
    assert model_dim == 4 * 12 + 3 * 1
    with pytest.raises(ConfigError, match="memory.history and team.mode"):
        train_config.load(next(p for p in CONFIGS if p.stem == "bilateral_two_agent_shared_ppo"),
                          ["memory.history=2"])


def test_recurrent_ppo_trains_and_its_lstm_state_restarts_per_episode(tmp_path):
    pytest.importorskip("sb3_contrib")
    from smc_gym.agents.learning.train import train

    path = next(p for p in CONFIGS if p.stem == "contact_residual_ppo")
    cfg = _smoke(path, ["algo.name=recurrent_ppo", "algo.policy_kwargs.lstm_hidden_size=8"])
    assert cfg["algo"]["name"] == "recurrent_ppo"
    train(cfg, tmp_path / "r", progress=False)
    task, factory, _ = controller_factory(str(tmp_path / "r"))
    kw = {"time_limit": 0.2}
    both = rollout_batched(task, factory, "randomized", [4, 9], env_overrides=kw)
    alone = [rollout_batched(task, factory, "randomized", [s], env_overrides=kw)[0]
             for s in (4, 9)]
    # a fresh LSTM state per episode: batching does not change what an episode sees (up to the
    # rounding of torch's LSTM kernel, which differs with the batch size; the benchmark's
    # batches are fixed by its config, so its numbers repeat bit for bit)
    for a, b in zip(both, alone, strict=True):
        np.testing.assert_allclose(a.signals["u"], b.signals["u"], rtol=0, atol=1e-2)  # u_max 100
    again = rollout_batched(task, factory, "randomized", [4, 9], env_overrides=kw)
    assert all(x.signals["u"].tobytes() == y.signals["u"].tobytes()
               for x, y in zip(both, again, strict=True))
    # and the state does change the actions: the second call of a run differs from the first
    assert not np.array_equal(both[0].signals["u"][:20], both[0].signals["u"][20:40])


def test_progress_rows_keep_the_columns_of_the_file_they_extend(tmp_path):
    import csv

    from smc_gym.agents.learning.train import PROGRESS_FIELDS, _append_progress

    path = tmp_path / "progress.csv"
    _append_progress(path, {"steps": 0, "val_cost_geomean": 2.0})
    assert next(csv.reader(path.open())) == list(PROGRESS_FIELDS)
    # a run resumed from a file written with fewer columns: its rows stay aligned
    old = tmp_path / "old.csv"
    old.write_text("steps,val_cost_mean\n0,3.0\n")
    _append_progress(old, {"steps": 100, "val_cost_mean": 2.5, "val_cost_geomean": 2.0})
    assert list(csv.DictReader(old.open())) == [{"steps": "0", "val_cost_mean": "3.0"},
                                                 {"steps": "100", "val_cost_mean": "2.5"}]


def test_the_final_evaluation_gives_no_verdict_on_a_training_scenario_that_samples_nothing(
        tmp_path, capsys):
    """Trained and validated on ``sponge`` (only sensor noise varies), the run's checkpoint was
    chosen on the test episode: the final evaluation shows the score with no interval and no
    verdict there, and tests it on a scenario that samples its parameters."""
    from smc_gym.agents.cli.evaluate import score_line
    from smc_gym.agents.core.stats import SELECTED_ON_TEST

    path = next(p for p in CONFIGS if p.stem == "bilateral_learned_master_smc_slave")
    cfg = _smoke(path, ["eval.final_episodes=10", "eval.final_scenarios=[randomized]"])
    run_dir = run_dir_for(cfg, tmp_path)
    train(cfg, run_dir, command="pytest", progress=False)
    ev = final_evaluation(cfg, run_dir, progress=False)
    sponge = ev["scenarios"]["sponge"]["score"]
    assert sponge["verdict"] == SELECTED_ON_TEST and sponge["score_ci"] is None
    assert "selected on the test episode, no interval" in score_line(sponge)
    randomized = ev["scenarios"]["randomized"]["score"]
    assert randomized["verdict"] != SELECTED_ON_TEST and randomized["score_ci"] is not None
    # smc-gym evaluate says the same of the run on its training scenario
    from in_process import run

    argv = ["evaluate", str(run_dir), "--episodes", "10", "--json", "--quiet"]
    code, out, _ = run(capsys, *argv, "--set", "env.time_limit=0.2")  # the run's own episodes
    assert code == 0 and json.loads(out)["score"]["verdict"] == SELECTED_ON_TEST
    code, out, _ = run(capsys, *argv)  # full-length episodes: not the ones it was chosen on
    assert code == 0 and json.loads(out)["score"]["verdict"] != SELECTED_ON_TEST
