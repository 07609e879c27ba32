"""Learning curves: parity and "better on every seed" from recorded validations, the grid the
bands are drawn on, baseline levels on the runs' own validation seeds, and the plot."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from smc_gym.agents.benchmark.curves import (
    entry_curves,
    last_half_trend,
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


def test_a_falling_curve_settles_and_a_rising_one_does_not():
    falling = last_half_trend(_curve([80, 40, 20, 10, 8, 7, 6.5, 6, 5.8, 5.5]))
    assert falling["tau"] == pytest.approx(-1.0) and falling["p_rise"] > 0.5
    assert falling["max_rise"] == 0.0 and falling["points"] == 5
    # a model that got worse after its best: a significant rise, measured from the best so far
    rising = last_half_trend(_curve([9, 5, 3, 2, 2.2, 2.6, 3.0, 3.5, 4.0, 4.4]))
    assert rising["tau"] > 0.9 and rising["p_rise"] < 0.05
    assert rising["max_rise"] == pytest.approx(1.2)


def test_a_swinging_curve_shows_its_swing_whatever_its_trend():
    # the unconverged two-agent pair: validation cost between 62 and 6200, no trend to speak of
    swing = last_half_trend(_curve([900, 62, 6200, 62, 6200, 62, 6200, 62, 6200, 62]))
    assert swing["p_rise"] > 0.05
    assert swing["max_rise"] == pytest.approx(99.0)


def test_a_flat_or_short_curve_gives_no_nan():
    flat = last_half_trend(_curve([5.0] * 8))
    assert flat == {"tau": 0.0, "p_rise": 1.0, "max_rise": 0.0, "points": 4}
    assert last_half_trend(_curve([9, 8, 7, 6, 5, 4])) is None


def test_the_report_says_which_seeds_still_rise():
    from smc_gym.agents.benchmark.report import _trend_lines

    good = _curve([80, 40, 20, 10, 8, 7, 6.5, 6, 5.8, 5.5])
    bad = _curve([9, 5, 3, 2, 2.2, 2.6, 3.0, 3.5, 4.0, 4.4])
    lines = _trend_lines([{"task": "contact", "label": "x",
                           "trend": [last_half_trend(good), last_half_trend(bad), None]}])
    (row,) = [line for line in lines if line.startswith("| contact")]
    assert row == "| contact | `x` | 2 | -1.00, +1.00 | 1 of 2 | 120% |"
    assert _trend_lines([{"task": "contact", "label": "x", "trend": [None]}]) == []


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
    assert c["trend"] == [None]  # two validations say nothing about settling
    assert entry_curves({"label": "x", "strata": [{"ref": str(tmp_path / "none")}]},
                        "contact", ["smc"], None) is None
    plot_learning_curves("x", c["curves"], c["levels"], tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
