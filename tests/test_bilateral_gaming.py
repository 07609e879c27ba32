"""Policies that try to game the bilateral cost: still, saturated, random, never touching the
wall, pressing constantly, a limp or a rigid master. None may come near the SMC.

The out-of-contact term ``free_force_rms`` is what closes the "never touch" hole: a slave held
off the wall leaves either a position error (the master follows the operator) or a force the
operator feels in free motion (the master resists), and both are scored.
"""

import numpy as np
import pytest
from gaming import costs, run_policy

SEEDS = list(range(100, 110))


def smc(obs, info, ctrl, rng, params):
    return ctrl.act(obs)


def still(obs, info, ctrl, rng, params):
    return np.zeros((len(obs), 2))


def push(obs, info, ctrl, rng, params):
    return np.ones((len(obs), 2))


def pull(obs, info, ctrl, rng, params):
    return -np.ones((len(obs), 2))


def uniform(obs, info, ctrl, rng, params):
    return rng.uniform(-1, 1, (len(obs), 2))


def never_touch(obs, info, ctrl, rng, params):
    """The SMC whose slave backs off whenever it comes within 1 mm of the (true) wall."""
    a = ctrl.act(obs)
    near = np.asarray(info["x_s"]) > np.array([p.x_w for p in params]) - 1e-3
    a[:, 1] = np.where(near, np.minimum(a[:, 1], -0.2), a[:, 1])
    return a


def slave_press(obs, info, ctrl, rng, params):
    a = ctrl.act(obs)
    a[:, 1] = 1.0
    return a


def limp_master(obs, info, ctrl, rng, params):
    a = ctrl.act(obs)
    a[:, 0] = 0.0
    return a


def rigid_master(obs, info, ctrl, rng, params):
    a = ctrl.act(obs)
    a[:, 0] = np.clip(-2000 * np.asarray(info["x_m"]) - 50 * np.asarray(info["v_m"]), -1, 1)
    return a


ATTACKS = {"still": still, "push": push, "pull": pull, "uniform": uniform,
           "never_touch": never_touch, "slave_press": slave_press, "limp_master": limp_master,
           "rigid_master": rigid_master}


@pytest.fixture(scope="module")
def smc_costs():
    return {sc: costs(run_policy("bilateral", sc, smc, SEEDS))
            for sc in ("sponge", "steel", "randomized")}


@pytest.mark.parametrize("scenario", ["sponge", "steel"])
@pytest.mark.parametrize("name", list(ATTACKS))
def test_attacks_cost_at_least_five_times_the_smc(smc_costs, scenario, name):
    metrics = run_policy("bilateral", scenario, ATTACKS[name], SEEDS)
    assert all(v is None or np.isfinite(v) for m in metrics for v in m.values())
    assert np.all(costs(metrics) >= 5.0 * smc_costs[scenario])


@pytest.mark.parametrize("name", list(ATTACKS))
def test_attacks_lose_to_the_smc_on_the_training_distribution(smc_costs, name):
    c = costs(run_policy("bilateral", "randomized", ATTACKS[name], SEEDS))
    assert np.all(np.isfinite(c))
    assert np.median(c) >= 5.0 * np.median(smc_costs["randomized"])
