"""Golden trajectories: a fresh run of each pinned case against its file in ``tests/golden/``.

A failure names the signal that diverged first and when. If the change that moved it was
intended (physics, rewards, observations, a scenario, the baseline), regenerate with
``python -m scripts.make_golden`` and say in the commit which change moved it and why; see the
docstring of ``scripts/make_golden.py``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from scripts.make_golden import (
    CASES,
    REGENERATE,
    RTOL,
    bit_for_bit,
    compare,
    golden_path,
    load_npz,
    record,
)
from smc_gym.agents.core.rollout import run_episode


@pytest.fixture(scope="module", params=sorted(CASES))
def case_and_fresh(request):
    case = CASES[request.param]
    return case, record(case)


def test_fresh_run_matches_the_golden_trajectory(case_and_fresh):
    case, fresh = case_and_fresh
    path = golden_path(case.task)
    if not path.exists():
        pytest.fail(f"golden file {path} is missing: generate it with `{REGENERATE}` (and commit "
                    f"it with the reason), see scripts/make_golden.py", pytrace=False)
    golden = load_npz(path)
    problems = compare(golden, fresh)
    assert not problems, (f"{case.task} ({case.scenario}, {case.controller}, seed {case.seed}) "
                          f"differs from {path.name} beyond rtol {RTOL:g}:\n  "
                          + "\n  ".join(problems))
    drift = bit_for_bit(golden[1], fresh)
    if drift:
        warnings.warn(f"{case.task}: within rtol {RTOL:g} of {path.name} but not bit for bit "
                      f"in {drift}", stacklevel=1)


def test_the_golden_recorder_is_the_simulate_path(case_and_fresh):
    # What the golden file pins is what `smc-gym simulate` records
    # (smc_gym.agents.core.rollout.run_episode).
    case, fresh = case_and_fresh
    traj = run_episode(case.task, case.controller, case.scenario, case.seed)
    assert set(traj.signals) <= set(fresh.arrays)
    for k, v in traj.signals.items():
        assert np.asarray(v, dtype=np.float64).tobytes() == fresh.arrays[k].tobytes(), k
    assert traj.meta["failure"] == fresh.meta["failure"]
