"""Every agent shipped in the package loads and reproduces its recorded score."""

from __future__ import annotations

import json

import pytest

from smc_gym.agents.benchmark.suite import SHIPPED_DIR, shipped_agents
from smc_gym.agents.core.rollout import evaluate_batched
from smc_gym.agents.learning.refs import run_factory

AGENTS = shipped_agents()


def test_agents_are_shipped_and_small():
    assert len(AGENTS) >= 5
    for name in AGENTS:
        d = SHIPPED_DIR / name
        for f in ("config.yaml", "command.txt", "best_model.zip", "score.json", "compute.json"):
            assert (d / f).is_file(), (name, f)
        assert (d / "best_model.zip").stat().st_size < 1_000_000, name


#: the bilateral agents' 100 recorded episodes take about 20 s each: they run with the slow tests
#: (CI runs those too), the contact agents' in the default run
REPRODUCED = [pytest.param(n, marks=() if n.startswith("contact") else pytest.mark.slow)
              for n in AGENTS]


@pytest.mark.parametrize("name", REPRODUCED)
def test_shipped_agent_reproduces_its_recorded_score(name):
    d = SHIPPED_DIR / name
    score = json.loads((d / "score.json").read_text())
    task, factory, _ = run_factory(d)
    rows = evaluate_batched(task, factory, score["scenario"], score["seeds"])
    assert [m["cost"] for m in rows] == pytest.approx(score["cost"], rel=1e-9)
