"""Shared fixtures and the kind of every test file.

Each test carries one of the markers ``unit`` (one function or class, fast, no training),
``training`` (runs a learner, however briefly) or ``integration`` (the CLI, the benchmark, the
shipped agents, the paper's claims: many parts at once), from :data:`KINDS`; ``slow`` tests are
marked in their files and run only with ``-m slow``. So ``pytest -m unit`` is the quick loop
while editing, and a new test file without a kind is a collection error.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import smc_gym  # noqa: F401  (registers the envs)

KINDS = {
    "unit": ["test_bilateral_baselines.py", "test_bilateral_env.py", "test_bilateral_metrics.py",
             "test_bilateral_physics.py", "test_bilateral_vector_env.py",
             "test_compiled_controllers.py", "test_contact_baselines.py", "test_contact_env.py",
             "test_delay_estimate.py",
             "test_contact_physics.py",
             "test_conventions.py", "test_curves.py", "test_docs.py", "test_evaluate.py",
             "test_history.py",
             "test_layout.py", "test_metrics.py", "test_packaging.py", "test_piezo_baselines.py",
             "test_piezo_env.py", "test_piezo_physics.py", "test_provenance.py",
             "test_pz_bilateral.py",
             "test_scheduled.py", "test_scenarios_sampling.py", "test_seeds.py", "test_stats.py",
             "test_train_configs.py", "test_vector_env.py"],
    "training": ["test_lr_schedule.py", "test_residual.py", "test_sb3_vec.py", "test_team.py",
                 "test_train.py"],
    # the red-team panels and the golden episodes run many full episodes: integration too
    "integration": ["test_bad_inputs.py", "test_benchmark.py", "test_bilateral_cli.py",
                    "test_bilateral_gaming.py", "test_budgets.py", "test_claims.py", "test_cli.py",
                    "test_contact_gaming.py", "test_eval_engine.py", "test_golden.py",
                    "test_outside_policies.py", "test_piezo_gaming.py",
                    "test_reward_mirrors_cost.py", "test_rivals.py", "test_rough_edges.py",
                    "test_shipped.py", "test_tune.py"],
}
_KIND_OF = {name: kind for kind, names in KINDS.items() for name in names}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        name = Path(str(item.fspath)).name
        if name not in _KIND_OF:
            raise pytest.UsageError(f"tests/conftest.py: {name} has no kind; add it to KINDS "
                                    f"under one of {', '.join(KINDS)}")
        item.add_marker(_KIND_OF[name])


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def one_thread():
    """torch on one thread (faster for small nets on a shared two-core machine), restored
    after the test."""
    torch = pytest.importorskip("torch")
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


def run_cli(*argv: str, cwd: Path | str | None = None, timeout: float = 300,
            env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """``python -m smc_gym.agents.cli ARGV`` in a fresh process (what the console script
    runs), with its exit code and output."""
    return subprocess.run([sys.executable, "-m", "smc_gym.agents.cli", *argv], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, env=env)


@pytest.fixture(scope="session")
def cli_process():
    """:func:`run_cli` as a fixture."""
    return run_cli
