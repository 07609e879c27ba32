"""Every agent shipped in the package loads and reproduces its recorded score, for each of its
training seeds; a benchmark entry ``agent: <name>`` pools them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from smc_gym.agents.benchmark.config import resolve, shipped_agents, shipped_runs
from smc_gym.agents.core.rollout import evaluate_batched
from smc_gym.agents.learning.policy import read_run_config
from smc_gym.agents.learning.refs import run_factory
from smc_gym.config import ConfigError

AGENTS = shipped_agents()
RUNS = [run for name in AGENTS for run in shipped_runs(name)]


def _marks(run):
    # a run's 100 recorded episodes take 10-40 s: the contact agents' seed 1 reproduces in the
    # default run, every other seed with the slow tests (CI runs those too)
    return () if run.parent.name.startswith("contact") and run.name == "1" else pytest.mark.slow


def test_agents_are_shipped_and_small():
    assert len(AGENTS) >= 5
    for name in AGENTS:
        runs = shipped_runs(name)
        assert runs[0].name == "1", name  # training seed 1 is always there
        for d in runs:
            for f in ("config.yaml", "command.txt", "best_model.zip", "score.json",
                      "compute.json"):
                assert (d / f).is_file(), (name, d.name, f)
            assert (d / "best_model.zip").stat().st_size < 1_000_000, (name, d.name)
            assert read_run_config(d)["train"]["seed"] == int(d.name), (name, d.name)
        # nothing else: a half-shipped folder (``<seed>.tmp``) would ship in the package
        assert {p.name for p in runs[0].parent.iterdir()} == {d.name for d in runs}, name


def test_every_shipped_agent_pools_five_training_seeds_of_one_code():
    """A method claim needs MIN_TRAINING_SEEDS training seeds, and a pool of seeds trained by
    different code would mix two methods."""
    from smc_gym.agents.core.stats import MIN_TRAINING_SEEDS

    want = [str(s) for s in range(1, MIN_TRAINING_SEEDS + 1)]
    for name in AGENTS:
        runs = shipped_runs(name)
        assert [d.name for d in runs] == want, name
        codes = {json.loads((d / "versions.json").read_text())["code"] for d in runs}
        assert len(codes) == 1, (name, codes)


@pytest.mark.parametrize("run", [pytest.param(r, marks=_marks(r)) for r in RUNS],
                         ids=[f"{r.parent.name}/{r.name}" for r in RUNS])
def test_every_shipped_seed_reproduces_its_recorded_score(run):
    # all 100 episodes, batched as recorded. On the CPU that recorded them the costs are equal
    # bit for bit; on another, torch's CPU kernels (MKL's sgemm, ATen's vectorised tanh) round
    # some actions differently and the closed loop amplifies it. On an AVX-512 Xeon against the
    # recording machine, over the 45 shipped seeds: contact_ppo/1 moved by 5e-9 of its cost; the
    # largest moves were 7.3 % on one episode and 1.4e-3 in the mean log cost. The check is what
    # a verdict can see: the mean log cost within half the 1 % minimum effect (5e-3), and no
    # episode moved by more than 15 %, a margin of about 2x and 3.7x over what rounding did.
    score = json.loads((run / "score.json").read_text())
    task, factory, _ = run_factory(run)
    rows = evaluate_batched(task, factory, score["scenario"], score["seeds"])
    log_ratio = np.log(np.array([m["cost"] for m in rows]) / np.array(score["cost"]))
    assert np.abs(log_ratio).max() < 0.15, np.abs(log_ratio).max()
    assert abs(log_ratio.mean()) < 5e-3, log_ratio.mean()


def _config(**entry):
    return resolve({"name": "b", "entries": [entry],
                    "suites": [{"task": "contact", "scenario": "nominal"}]})


def _entry(**entry):
    return _config(**entry)["entries"][0]


def test_an_agent_entry_pools_every_shipped_seed_or_the_ones_it_names():
    runs = shipped_runs("contact_ppo")
    entry = _entry(agent="contact_ppo")
    assert [s["seed"] for s in entry["strata"]] == [int(r.name) for r in runs]
    assert [s["ref"] for s in entry["strata"]] == [str(r) for r in runs]
    assert [s["seed"] for s in _entry(agent="contact_ppo", seeds=[1])["strata"]] == [1]
    with pytest.raises(ConfigError, match=r"entries\[0\]: shipped agent 'contact_ppo' has no "
                                          r"training seed 99; accepted: 1"):
        _entry(agent="contact_ppo", seeds=[99])
    with pytest.raises(ConfigError, match="seeds apply to train and agent entries only"):
        _entry(baseline="smc", seeds=[1])


def test_an_agent_entry_has_the_learning_curve_of_every_shipped_seed(tmp_path):
    from smc_gym.agents.benchmark.suite import learning_curves

    # bilateral: the contact agents' recorded validations predate the cost's overshoot term
    # under a force limit (smc_gym.metrics.contact_sample_errors), so their first point is the
    # SMC under the earlier cost
    name = "bilateral_residual_ppo"
    cfg = _config(agent=name)
    (c,) = learning_curves(cfg, tmp_path)
    runs = [r for r in shipped_runs(name) if (r / "progress.csv").is_file()]
    assert len(runs) == len(shipped_runs(name)) and len(c["curves"]) == len(runs)
    assert c["label"] == name and set(c["levels"]) == {"smc"}
    # the first validation is the untrained hybrid, the SMC itself, on the same seeds
    assert all(cv["steps"][0] == 0 for cv in c["curves"])
    assert all(cv["cost"][0] == pytest.approx(c["levels"]["smc"], rel=1e-9) for cv in c["curves"])
    # every seed validated often enough to say whether its training settled
    assert len(c["trend"]) == len(runs) and all(t is not None for t in c["trend"])
    assert all(t["max_rise"] >= 0 and -1 <= t["tau"] <= 1 for t in c["trend"])
