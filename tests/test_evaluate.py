"""Batched evaluation against one-at-a-time episodes (smc_gym.agents.core.rollout.run_episode)."""

from __future__ import annotations

import numpy as np
import pytest

from smc_gym.agents.core.rollout import evaluate_batched, rollout_batched, run_episode


@pytest.mark.parametrize("controller,scenario,env_overrides", [
    ("smc", "heldout", {"time_limit": 0.5}),          # delay, noise, other references
    ("zero", "randomized", {"time_limit": 0.4}),      # episodes fail, each at its own time
])
def test_batched_rollout_equals_run_episode_bit_for_bit(controller, scenario, env_overrides):
    seeds = [0, 5, 1, 9, 3]
    batched = rollout_batched("contact", controller, scenario, seeds,
                              env_overrides=env_overrides, batch_size=3)
    lengths = set()
    for seed, traj in zip(seeds, batched, strict=True):
        ref = run_episode("contact", controller, scenario, seed, env_overrides=env_overrides)
        assert sorted(traj.signals) == sorted(ref.signals)
        for k, v in ref.signals.items():
            assert traj.signals[k].tobytes() == v.tobytes(), k
        assert traj.meta["failure"] == ref.meta["failure"]
        assert traj.meta["params"] == ref.meta["params"]
        assert traj.metrics() == ref.metrics()
        lengths.add(len(traj.signals["t"]))
    if controller == "zero":
        assert len(lengths) > 2 and sum(bool(t.meta["failure"]) for t in batched) >= 3


def test_evaluate_batched_gives_run_episode_metrics_per_seed():
    seeds = [2, 4]
    got = evaluate_batched("contact", "smc", "nominal-limit12", seeds,
                           env_overrides={"time_limit": 0.6})
    for seed, m in zip(seeds, got, strict=True):
        want = run_episode("contact", "smc", "nominal-limit12", seed,
                           env_overrides={"time_limit": 0.6}).metrics()
        assert m == {"seed": seed, **want}
        assert m["force_exceed_rms"] is not None and np.isfinite(m["cost"])


def test_bad_input_raises_value_error():
    with pytest.raises(ValueError, match="non-empty"):
        evaluate_batched("contact", "smc", "nominal", [])
    with pytest.raises(ValueError, match="non-negative"):
        evaluate_batched("contact", "smc", "nominal", [1, -2])
    with pytest.raises(ValueError, match="batch_size"):
        evaluate_batched("contact", "smc", "nominal", [1], batch_size=0)
    with pytest.raises(ValueError, match="unknown task"):
        evaluate_batched("nope", "smc", "nominal", [1])


def test_the_recorded_return_is_the_single_envs_sum_of_rewards():
    import gymnasium as gym

    from smc_gym.baselines import make_controller

    seed, over = 7, {"time_limit": 0.3}
    traj = run_episode("bilateral", "smc", "randomized", seed, env_overrides=over)
    env = gym.make("smc_gym/Bilateral1D-v0", scenario="randomized", **over)
    obs, _ = env.reset(seed=seed)
    ctrl = make_controller("bilateral", "smc", env.unwrapped.nominal)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(ctrl.act(obs[None])[0].astype(np.float32))
        total += r
        done = term or trunc
    assert traj.meta["return"] == pytest.approx(total, rel=1e-12)


def test_reference_results_are_reused_only_when_nothing_they_depend_on_changed(tmp_path):
    from smc_gym.agents.core import rollout

    kw = dict(env_overrides={"time_limit": 0.2}, cache_dir=tmp_path)
    fresh = rollout.evaluate_reference("contact", "smc", "randomized", [3, 4], **kw)
    assert len(list(tmp_path.iterdir())) == 1
    calls = []
    real = rollout.evaluate_batched

    def counting(*a, **k):
        calls.append(a)
        return real(*a, **k)

    rollout.evaluate_batched = counting
    try:
        again = rollout.evaluate_reference("contact", "smc", "randomized", [3, 4], **kw)
        assert again == fresh and calls == []  # reused, equal
        other = rollout.evaluate_reference("contact", "smc", "randomized", [3, 5], **kw)
        assert len(calls) == 1 and other[0] == fresh[0] and other[1] != fresh[1]
        (next(p for p in tmp_path.iterdir() if p.read_text().count("[3, 4]"))
         .write_text("{not json"))
        assert rollout.evaluate_reference("contact", "smc", "randomized", [3, 4], **kw) == fresh
        assert len(calls) == 2  # an unreadable entry is evaluated again
    finally:
        rollout.evaluate_batched = real
    assert fresh == [{"seed": m["seed"], **{k: v for k, v in m.items() if k != "seed"}}
                     for m in real("contact", "smc", "randomized", [3, 4],
                                   {"time_limit": 0.2})]
