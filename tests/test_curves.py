"""Learning curves: parity and "better on every seed" from recorded validations, the grid the
bands are drawn on, baseline levels on the runs' own validation seeds, and the plot."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from smc_gym.agents.benchmark.curves import (
    entry_curves,
    on_grid,
    plot_learning_curves,
    read_curve,
    time_to,
)


def _curve(costs, cpu_per_step=1e-3):
    steps = np.arange(1, len(costs) + 1) * 1000.0
    return {"steps": steps, "cpu_seconds": steps * cpu_per_step, "cost": np.array(costs, float)}


def test_parity_is_the_median_and_better_needs_every_one_of_five_seeds():
    curves = [_curve([9, 6, 4, 3]), _curve([9, 7, 5, 3]), _curve([9, 6, 5.5, 3]),
              _curve([9, 8, 6, 3]), _curve([9, 9, 5, 4.5])]
    t = time_to(curves, 5.0)
    assert t["parity"] == {"steps": 3000.0, "cpu_seconds": 3.0}
    assert t["better_all_seeds"] == {"steps": 4000.0, "cpu_seconds": 4.0}
    # four seeds cannot show it; a level never reached is never
    assert time_to(curves[:4], 5.0)["better_all_seeds"] is None
    assert time_to(curves, 1.0) == {**time_to(curves, 1.0), "parity": None,
                                    "better_all_seeds": None}


def test_the_slowest_seeds_clock_counts():
    t = time_to([_curve([1, 1]), _curve([1, 1], cpu_per_step=5e-3)], 2.0)
    assert t["parity"]["cpu_seconds"] == pytest.approx(5.0)


def test_the_grid_is_a_step_function_up_to_where_every_seed_has_data():
    a, b = _curve([5, 4, 3]), _curve([6, 2])
    grid, costs = on_grid([a, b], "steps", n=3)
    assert grid.tolist() == [1000.0, 1500.0, 2000.0]
    assert costs.tolist() == [[5, 5, 4], [6, 6, 2]]


def test_a_run_folders_curve_and_levels_on_its_validation_seeds(tmp_path, monkeypatch):
    from smc_gym.agents.core import rollout
    from smc_gym.agents.core.seeds import validation_seeds
    from smc_gym.agents.learning import config as train_config

    cfg = train_config.load("configs/train/contact_residual_ppo_delay.yaml",
                            ["env.time_limit=0.2", "eval.validation_episodes=4"])
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.yaml").write_text(yaml.safe_dump(cfg))
    (run / "progress.csv").write_text(
        "steps,seconds,cpu_seconds,env_seconds,train_reward,train_ep_len,val_cost_mean,"
        "val_cost_median,val_cost_geomean,val_failures\n0,0,0,0,,,9.0,8.5,8.0,0\n"
        "100,1,0.5,0.1,1,1,,,,\n200,2,1.0,0.2,1,1,7.0,6.5,6.0,0\n")
    # the curve is the geometric mean, the statistic of the score
    assert read_curve(run)["cost"].tolist() == [8.0, 6.0]
    seen = []
    real = rollout.evaluate_batched
    monkeypatch.setattr(rollout, "evaluate_batched",
                        lambda *a, **k: seen.append(a[3]) or real(*a, **k))
    c = entry_curves({"label": "x", "strata": [{"ref": str(run)}]}, "contact",
                     ["smc", "smc-delay"], tmp_path / "cache")
    assert [list(s) for s in seen] == [list(validation_seeds(4))] * 2
    want = np.exp(np.mean(np.log([m["cost"] for m in real(
        "contact", "smc", "randomized-delay", validation_seeds(4), {"time_limit": 0.2})])))
    assert c["levels"]["smc"] == pytest.approx(want, rel=1e-12)
    assert entry_curves({"label": "x", "strata": [{"ref": str(tmp_path / "none")}]},
                        "contact", ["smc"], None) is None
    plot_learning_curves("x", c["curves"], c["levels"], tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
