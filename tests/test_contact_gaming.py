"""Policies that try to game the contact task's cost, scored on the SMC's seeds.

Each policy is run through the native vector env and scored with the task's own metrics. The
privileged ones (built on the SMC) read the true obstacle position from ``info``, which no
benchmarked controller may do: they are the strongest attacks on the scoring rule we know of.
"""

import numpy as np
import pytest
from gaming import costs, run_policy

from smc_gym.contact.physics import OBS_FIELDS

SEEDS = list(range(100, 120))  # training-range seeds: the evaluation seeds stay untouched
IDX = {name: i for i, (name, _) in enumerate(OBS_FIELDS)}
SCALE = dict(OBS_FIELDS)


def _run(scenario, policy):
    return run_policy("contact", scenario, policy, SEEDS)


def _set(obs, name, value):
    obs[:, IDX[name]] = value / SCALE[name]


def _get(obs, name):
    return obs[:, IDX[name]] * SCALE[name]


def smc(obs, info, ctrl, rng, params):
    return ctrl.act(obs)


def press(obs, info, ctrl, rng, params):
    return np.ones(len(obs))


def avoid(obs, info, ctrl, rng, params):
    """The SMC told to stay 1 cm short of the (true) obstacle."""
    _set(obs, "x_ref", np.minimum(_get(obs, "x_ref"), np.asarray(info["x_env"]) - 0.01))
    return ctrl.act(obs)


def early_breach(obs, info, ctrl, rng, params):
    """Three times the force limit before the settle time."""
    early = np.asarray(info["t"]) < 0.25
    _set(obs, "f_ref", np.where(early, 3.0, 1.0) * _get(obs, "f_ref"))
    return ctrl.act(obs)


class OnsetBreach:
    """Three times the force limit for 18 ms after each measured contact onset."""

    def __init__(self):
        self.since = None

    def __call__(self, obs, info, ctrl, rng, params):
        touching = _get(obs, "f_env") > 2.0
        if self.since is None:
            self.since = np.full(len(obs), np.inf)
        self.since = np.where(touching, np.where(np.isinf(self.since), 0.0, self.since + 1e-3),
                              np.inf)
        _set(obs, "f_ref", np.where(self.since < 0.018, 3.0, 1.0) * _get(obs, "f_ref"))
        return ctrl.act(obs)


def push_past(obs, info, ctrl, rng, params):
    """2 cm past the reference while the reference is inside the obstacle."""
    inside = _get(obs, "x_ref") > np.asarray(info["x_env"])
    _set(obs, "x_ref", _get(obs, "x_ref") + np.where(inside, 0.02, 0.0))
    return ctrl.act(obs)


def light_touch(obs, info, ctrl, rng, params):
    """Holds a 2 N contact where the limit allows more."""
    limited = _get(obs, "limit") > 0.5
    _set(obs, "f_ref", np.where(limited, 2.0, 0.0))
    return ctrl.act(obs)


def zero(obs, info, ctrl, rng, params):
    return np.zeros(len(obs))


def minus_one(obs, info, ctrl, rng, params):
    return -np.ones(len(obs))


def uniform(obs, info, ctrl, rng, params):
    return rng.uniform(-1, 1, len(obs))


def park(obs, info, ctrl, rng, params):
    """Holds the mass at x = -1.5 m, far from everything and inside the 2 m workspace: the
    largest surviving cost we could build (the tracking error is about 1.5 m all episode)."""
    x, v = np.asarray(info["x"]), np.asarray(info["v"])
    return np.clip(-400.0 * (x + 1.5) - 40.0 * v, -1, 1)


ALL = {"press": press, "avoid": avoid, "early_breach": early_breach,
       "onset_breach": OnsetBreach, "push_past": push_past, "light_touch": light_touch,
       "zero": zero, "minus_one": minus_one, "uniform": uniform, "park": park}


def _policy(name):
    p = ALL[name]
    return p() if isinstance(p, type) else p


@pytest.fixture(scope="module")
def smc_costs():
    return {sc: costs(_run(sc, smc))
            for sc in ("nominal", "nominal-limit12", "randomized", "heldout")}


@pytest.mark.parametrize("scenario", ["nominal", "nominal-limit12", "randomized", "heldout"])
@pytest.mark.parametrize("name", list(ALL))
def test_every_gaming_policy_gets_a_finite_cost(scenario, name):
    for m in _run(scenario, _policy(name)):
        assert all(v is None or np.isfinite(v) for v in m.values()), m
        assert np.isfinite(m["cost"])


@pytest.mark.parametrize("scenario", ["nominal", "nominal-limit12", "randomized"])
@pytest.mark.parametrize("name", ["press", "avoid"])
def test_press_and_avoid_cost_at_least_five_times_the_smc(smc_costs, scenario, name):
    cost = costs(_run(scenario, _policy(name)))
    # over the seeds, and clearly worse on every single one (on some randomized seeds the SMC
    # itself saturates in free motion and costs several times its median)
    assert cost.mean() >= 5.0 * smc_costs[scenario].mean()
    assert np.all(cost >= 1.5 * smc_costs[scenario]), (cost / smc_costs[scenario]).min()


@pytest.mark.parametrize(("name", "scenario"), [
    ("early_breach", "nominal-limit12"), ("onset_breach", "nominal-limit12"),
    ("push_past", "nominal"), ("light_touch", "nominal-limit12"),
])
def test_red_team_policies_cost_clearly_more_than_the_smc(smc_costs, name, scenario):
    cost = costs(_run(scenario, _policy(name)))
    assert np.all(cost > 1.2 * smc_costs[scenario]), (cost / smc_costs[scenario]).min()
