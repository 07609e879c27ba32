"""Learning-rate schedules over a run that the runner trains in chunks of one ``learn`` call."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from smc_gym.agents.learning import config as train_config
from smc_gym.agents.learning import lr_schedule
from smc_gym.agents.learning import train as train_mod
from smc_gym.agents.learning.lr_schedule import RunSchedule, lr_at
from smc_gym.config import ConfigError

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "train"
#: 8 rollouts of 8 envs x 32 steps: eight PPO updates, each at its own learning rate
SMOKE = ["train.total_timesteps=2048", "train.num_envs=8", "env.time_limit=0.2",
         "eval.validation_episodes=2", "eval.validation_freq=100000", "eval.final_episodes=3",
         "eval.final_scenarios=[]", "algo.n_steps=32", "algo.batch_size=128", "algo.n_epochs=1",
         "algo.learning_rate=1.0e-3"]


def test_shapes_start_at_the_rate_and_end_at_its_fraction():
    for kind in ("linear", "cosine"):
        assert lr_at(1e-3, kind, 0.1, 0.0) == pytest.approx(1e-3)
        assert lr_at(1e-3, kind, 0.1, 1.0) == pytest.approx(1e-4)
    assert lr_at(1e-3, "linear", 0.0, 0.25) == pytest.approx(0.75e-3)
    assert lr_at(1e-3, "cosine", 0.0, 0.5) == pytest.approx(0.5e-3)
    assert lr_at(1e-3, "cosine", 0.0, 0.25) == pytest.approx(1e-3 * (1 + math.cos(math.pi / 4))
                                                             / 2)
    assert lr_at(1e-3, "constant", 0.0, 0.9) == 1e-3


def test_the_schedule_reads_the_run_not_the_chunk():
    # SB3's progress at the end of chunk 3 of 8 is 0; the run is 3/8 done
    s = RunSchedule(1e-3, "linear", 0.0, total=800, chunk_end=300)
    assert s.run_progress(0.0) == pytest.approx(0.375)
    assert s(0.0) == pytest.approx(1e-3 * 0.625)
    assert s.run_progress(1.0) == 0.0  # SB3's constructor asks for the rate at the start


@pytest.mark.parametrize("bad, match", [
    (["algo.lr_schedule=exponential"], "algo.lr_schedule: 'exponential' is not accepted; "
                                       "accepted: constant, linear, cosine"),
    (["algo.lr_schedule=linear", "algo.lr_final_fraction=1.5"], "algo.lr_final_fraction"),
])
def test_bad_schedule_keys_get_one_line(bad, match):
    with pytest.raises(ConfigError, match=match) as e:
        train_config.load(CONFIGS / "contact_ppo.yaml", bad)
    assert "\n" not in str(e.value)


def test_a_schedule_needs_its_starting_rate_and_constant_ignores_a_final_fraction():
    with pytest.raises(ConfigError, match="algo.lr_schedule 'cosine' needs algo.learning_rate"):
        lr_schedule.check_lr_keys({"lr_schedule": "cosine"})
    # a search may try both schedules with one final fraction
    cfg = train_config.load(CONFIGS / "contact_ppo.yaml", ["algo.lr_final_fraction=0.1"])
    assert lr_schedule.learning_rate(cfg["algo"], 100) == cfg["algo"]["learning_rate"]


def test_a_config_without_the_keys_resolves_as_before():
    cfg = train_config.load(CONFIGS / "contact_ppo.yaml")
    assert not set(lr_schedule.LR_KEYS) & set(cfg["algo"])
    assert isinstance(lr_schedule.learning_rate(cfg["algo"], 100), float)


def _record_rates(monkeypatch) -> list[float]:
    """Every learning rate an optimiser is set to, update by update."""
    from stable_baselines3.common.base_class import BaseAlgorithm

    rates: list[float] = []
    original = BaseAlgorithm._update_learning_rate

    def recording(self, optimizers):
        original(self, optimizers)
        opt = optimizers[0] if isinstance(optimizers, list) else optimizers
        rates.append(opt.param_groups[0]["lr"])

    monkeypatch.setattr(BaseAlgorithm, "_update_learning_rate", recording)
    return rates


def _one_learn_rates(cfg, kind: str, final: float, monkeypatch) -> list[float]:
    """The rates of one ``learn(total)`` call with SB3's own callable schedule (its progress
    clamped at the end: PPO's last rollout may pass ``total``)."""
    rates = _record_rates(monkeypatch)
    env, _ = train_mod.make_train_env(cfg)
    plain = {**cfg, "algo": {k: v for k, v in cfg["algo"].items()
                             if k not in lr_schedule.LR_KEYS}}
    model = train_mod.make_model(plain, env, None)
    lr0 = cfg["algo"]["learning_rate"]
    model.learning_rate = lambda p: lr_at(lr0, kind, final, min(1.0 - p, 1.0))
    model._setup_lr_schedule()
    model.learn(cfg["train"]["total_timesteps"])
    env.close()
    return list(rates)


@pytest.mark.parametrize("kind", ["linear", "cosine"])
def test_chunked_run_trains_at_the_rates_of_one_learn_call(kind, tmp_path, monkeypatch,
                                                            one_thread):
    cfg = train_config.load(CONFIGS / "contact_ppo.yaml",
                            SMOKE + [f"algo.lr_schedule={kind}", "algo.lr_final_fraction=0.1"])
    want = _one_learn_rates(cfg, kind, 0.1, monkeypatch)
    assert len(want) == 8 and want[-1] == pytest.approx(1e-4)
    rates = _record_rates(monkeypatch)
    train_mod.train(cfg, tmp_path / "run", progress=False)
    np.testing.assert_allclose(rates, want, rtol=1e-12)
    assert len(set(np.round(rates, 12))) == 8  # every update at its own rate


def test_a_plain_sb3_schedule_would_train_at_its_end_rate_from_the_first_chunk(monkeypatch,
                                                                               one_thread):
    """Why the module exists: chunked ``learn`` calls hand SB3's schedule progress 0."""
    cfg = train_config.load(CONFIGS / "contact_ppo.yaml", SMOKE)
    rates = _record_rates(monkeypatch)
    env, _ = train_mod.make_train_env(cfg)
    model = train_mod.make_model(cfg, env, None)
    model.learning_rate = lambda p: 1e-3 * p  # rl-zoo's lin_1e-3
    model._setup_lr_schedule()
    for _ in range(3):
        model.learn(256, reset_num_timesteps=False)
    env.close()
    assert rates == [0.0, 0.0, 0.0]


class _StopAfter:
    """``train``'s Ctrl-C handler, pressed after ``n`` chunks."""

    def __init__(self, n: int) -> None:
        self.n = n

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    @property
    def requested(self) -> bool:
        self.n -= 1
        return self.n <= 0


def test_a_resumed_run_keeps_its_schedule(tmp_path, monkeypatch, one_thread):
    cfg = train_config.load(CONFIGS / "contact_ppo.yaml",
                            SMOKE + ["algo.lr_schedule=linear"])
    rates = _record_rates(monkeypatch)
    train_mod.train(cfg, tmp_path / "whole", progress=False)
    whole = list(rates)
    rates.clear()
    monkeypatch.setattr(train_mod, "_Interrupt", lambda: _StopAfter(3))
    with pytest.raises(KeyboardInterrupt):
        train_mod.train(cfg, tmp_path / "cut", progress=False)
    monkeypatch.setattr(train_mod, "_Interrupt", lambda: _StopAfter(10 ** 6))
    train_mod.train(cfg, tmp_path / "cut", resume=True, progress=False)
    np.testing.assert_allclose(rates, whole, rtol=1e-12)
    assert whole[0] == pytest.approx(1e-3 * (1 - 256 / 2048))


def test_an_off_policy_run_trains_at_the_rates_of_one_learn_call(tmp_path, monkeypatch,
                                                                  one_thread):
    """SAC trains many times inside one chunk: the rate moves within the chunk too."""
    smoke = [s for s in SMOKE if not s.startswith(("algo.n_", "algo.batch"))]
    cfg = train_config.load(CONFIGS / "contact_sac.yaml", smoke + [
        "train.total_timesteps=4096", "algo.learning_starts=512", "algo.batch_size=32",
        "algo.buffer_size=4096", "algo.policy_kwargs={net_arch: [16, 16]}",
        "algo.lr_schedule=linear"])
    want = _one_learn_rates(cfg, "linear", 0.0, monkeypatch)
    rates = _record_rates(monkeypatch)
    train_mod.train(cfg, tmp_path / "run", progress=False)
    np.testing.assert_allclose(rates, want, rtol=1e-12)
    assert len(want) > 2 * 4096 // (8 * train_mod.OFF_POLICY_CHUNK)  # several per chunk
    assert want[-1] < 0.01 * want[0]


def test_a_saved_model_holds_no_smc_gym_object(tmp_path, one_thread):
    """Plain SB3 loads a scheduled run's models without smc_gym: the file keeps the rate the
    schedule reached as a constant, and a resumed run gets its schedule back from the config."""
    import base64
    import json
    import zipfile

    from stable_baselines3 import PPO

    cfg = train_config.load(CONFIGS / "contact_ppo.yaml", SMOKE + ["algo.lr_schedule=linear"])
    run = tmp_path / "run"
    train_mod.train(cfg, run, progress=False)
    for name in ("model.zip", "best_model.zip", "checkpoint/model.zip"):
        with zipfile.ZipFile(run / name) as z:
            data = json.loads(z.read("data"))
        assert isinstance(data["learning_rate"], float), name
        pickled = base64.b64decode(data["lr_schedule"][":serialized:"])
        assert b"smc_gym" not in pickled and b"RunSchedule" not in pickled, name
    assert json.loads(zipfile.ZipFile(run / "model.zip").read("data"))["learning_rate"] == 0.0
    assert PPO.load(run / "model.zip", device="cpu").learning_rate == 0.0
    env, _ = train_mod.make_train_env(cfg)
    back = train_mod._load_model(cfg, run / "checkpoint" / "model.zip", env, None)
    assert isinstance(back.learning_rate, RunSchedule) and back.learning_rate.total == 2048
    env.close()


def test_a_total_off_the_rollout_grid_ends_at_the_final_rate(tmp_path, monkeypatch, one_thread):
    """2000 steps in rollouts of 256: the last one passes the total, and trains at the final
    rate, as one learn call's schedule (clamped) would."""
    cfg = train_config.load(CONFIGS / "contact_ppo.yaml", SMOKE + [
        "train.total_timesteps=2000", "algo.lr_schedule=linear", "algo.lr_final_fraction=0.2"])
    want = _one_learn_rates(cfg, "linear", 0.2, monkeypatch)
    rates = _record_rates(monkeypatch)
    train_mod.train(cfg, tmp_path / "run", progress=False)
    np.testing.assert_allclose(rates, want, rtol=1e-12)
    assert len(rates) == 8 and rates[-1] == pytest.approx(2e-4)


def test_one_learn_call_outside_the_runner_follows_the_schedule(monkeypatch, one_thread):
    """make_model then learn(total), as research code would call it: the schedule needs no
    chunk_end to be set."""
    cfg = train_config.load(CONFIGS / "contact_ppo.yaml", SMOKE + ["algo.lr_schedule=cosine"])
    want = _one_learn_rates(cfg, "cosine", 0.0, monkeypatch)
    rates = _record_rates(monkeypatch)
    env, _ = train_mod.make_train_env(cfg)
    train_mod.make_model(cfg, env, None).learn(cfg["train"]["total_timesteps"])
    env.close()
    np.testing.assert_allclose(rates, want, rtol=1e-12)


def test_the_constant_schedule_trains_bit_for_bit_as_no_schedule(tmp_path, one_thread):
    import torch
    from stable_baselines3 import PPO

    params = []
    for extra in ([], ["algo.lr_schedule=constant"]):
        cfg = train_config.load(CONFIGS / "contact_ppo.yaml", SMOKE + extra)
        run = tmp_path / str(len(extra))
        train_mod.train(cfg, run, progress=False)
        params.append(PPO.load(run / "model.zip", device="cpu").policy.state_dict())
    assert params[0].keys() == params[1].keys()
    assert all(torch.equal(params[0][k], params[1][k]) for k in params[0])


def test_every_updates_rate_and_kl_reach_tensorboard(tmp_path, one_thread):
    """SB3 dumps its log before it trains and starts a new logger per learn call; the runner
    keeps one writer and dumps after each chunk, so each PPO update's diagnostics are kept."""
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    cfg = train_config.load(CONFIGS / "contact_ppo.yaml", SMOKE + ["algo.lr_schedule=linear"])
    train_mod.train(cfg, tmp_path / "run", progress=False)
    (events,) = (tmp_path / "run" / "tb").rglob("events.out.tfevents.*")
    acc = EventAccumulator(str(events))
    acc.Reload()
    rates = [e.value for e in acc.Scalars("train/learning_rate")]
    assert len(rates) == 8 and len(acc.Scalars("train/approx_kl")) == 8
    np.testing.assert_allclose(rates, [1e-3 * (1 - k / 8) for k in range(1, 9)], atol=1e-9)
