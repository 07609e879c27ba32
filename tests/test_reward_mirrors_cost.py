"""The reward mirrors the cost, and failing never pays, on both tasks.

A panel of at least 20 policies per task (every baseline, perturbed SMCs, the gaming attacks of
``test_*_gaming.py``, failing ones included) runs on training-range seeds. Ranking the panel by
mean return must agree with ranking it by mean cost (Spearman >= 0.95), every failed episode
must cost more, and return less, than every surviving one, and the worst surviving cost we
could build (``park``) must stay below the failure cost.
"""

import numpy as np
import panel
import pytest
import test_bilateral_gaming as bilateral_attacks
import test_contact_gaming as contact_attacks
from gaming import run_policy_returns
from scipy import stats

from smc_gym import kernel
from smc_gym.metrics import COST_BOUND, bounded_cost, failure_cost

SEEDS = list(range(200, 206))  # training-range seeds
MIN_SPEARMAN = 0.95
SCENARIOS = {"contact": ("nominal", "nominal-limit12", "randomized"),
             "bilateral": ("sponge", "steel", "randomized")}


def _attacks(task):
    if task == "contact":
        return {name: contact_attacks._policy(name) for name in contact_attacks.ALL}
    return dict(bilateral_attacks.ATTACKS)


#: a bilateral panel takes about 17 s: sponge runs by default, steel and randomized with the slow
#: tests (CI runs those too)
SLOW = {("bilateral", "steel"), ("bilateral", "randomized")}


@pytest.fixture(scope="module",
                params=[pytest.param((t, s), marks=pytest.mark.slow if (t, s) in SLOW else ())
                        for t, scs in SCENARIOS.items() for s in scs],
                ids=lambda ts: f"{ts[0]}-{ts[1]}")
def panel_run(request):
    task, scenario = request.param
    out = {}
    for name, policy in panel.panel(task, _attacks(task)).items():
        metrics, returns = run_policy_returns(task, scenario, policy, SEEDS)
        out[name] = {"cost": np.array([m["cost"] for m in metrics]), "return": returns,
                     "failed": np.array([m["failed"] for m in metrics], dtype=bool)}
    return task, scenario, out


def test_panel_has_baselines_perturbations_attacks_and_failures(panel_run):
    task, scenario, runs = panel_run
    assert len(runs) >= 20
    assert any(r["failed"].any() for r in runs.values())
    assert sum(not r["failed"].any() for r in runs.values()) >= 15


def test_ranking_by_return_agrees_with_ranking_by_cost(panel_run):
    task, scenario, runs = panel_run
    cost = np.array([r["cost"].mean() for r in runs.values()])
    ret = np.array([r["return"].mean() for r in runs.values()])
    rho = stats.spearmanr(-ret, cost).statistic
    assert rho >= MIN_SPEARMAN, f"{task} {scenario}: Spearman {rho:.3f}"


def test_every_failure_costs_more_and_returns_less_than_every_survival(panel_run):
    task, scenario, runs = panel_run
    cost = np.concatenate([r["cost"] for r in runs.values()])
    ret = np.concatenate([r["return"] for r in runs.values()])
    failed = np.concatenate([r["failed"] for r in runs.values()])
    assert failed.any() and (~failed).any()
    assert cost[~failed].max() < COST_BOUND <= cost[failed].min()
    assert ret[failed].max() < ret[~failed].min()


def test_the_worst_surviving_policy_stays_below_the_failure_cost(panel_run):
    task, scenario, runs = panel_run
    park = runs["park"]
    assert not park["failed"].any()
    # it really is far off the task: over a hundred times the SMC's median cost
    assert park["cost"].min() > 100 * np.median(runs["smc"]["cost"])
    assert park["cost"].max() < COST_BOUND


def test_bounded_cost_is_monotone_close_to_raw_and_below_the_bound():
    raw = np.array([0.0, 0.5, 4.0, 100.0, 1e3, 1e4, 1e9])
    c = np.array([bounded_cost(x) for x in raw])
    assert np.all(np.diff(c[:-1]) > 0) and np.all(c <= COST_BOUND) and c[-1] == COST_BOUND
    assert COST_BOUND < failure_cost(1000, 1000)
    assert abs(c[3] / 100.0 - 1) < 0.0034 and c[2] == pytest.approx(4.0, rel=1e-5)


def test_failure_cost_and_reward_fall_with_how_late_the_failure_came():
    n = 1000
    costs = [failure_cost(k, n) for k in (1, 500, n)]
    assert costs[0] == 2 * COST_BOUND and costs[0] > costs[1] > costs[2] > COST_BOUND
    rewards = [kernel.failure_reward(100.0, n, k) for k in (1, 500, n)]
    # failing at k instead of k' > k saves at most 100 per step of cost and pays that much more
    assert rewards[0] - rewards[1] == pytest.approx(-100.0 * 499)
    # a failure on the last step still returns less than a surviving episode at the worst cost
    assert rewards[2] < -100.0 * n
