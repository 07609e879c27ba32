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


def _frozen_master(slip):
    """The master's actuator cancels the operator force it measures, so stiction holds the
    master still (``slip`` adds a creep of that many newtons towards the operator's motion);
    the slave runs a force loop that presses on the wall with f_h / beta. Transparency in
    force, none in position: master and slave end centimetres apart."""

    def policy(obs, info, ctrl, rng, params):
        f_h = obs[:, 2] * 10.0  # the master's own force sensor [N] (SIDE_OBS_FIELDS)
        beta = obs[:, 7]
        f_e = obs[:, 11 + 2] * 10.0  # the slave's own force sensor [N]
        a_m = (-f_h + slip * np.sign(f_h)) / 85.0
        a_s = (f_h / beta + 0.5 * (f_h / beta - f_e)) / 85.0
        return np.clip(np.stack([a_m, a_s], axis=1), -1, 1)

    policy.__name__ = f"frozen_master_{slip:g}"
    return policy


def park(obs, info, ctrl, rng, params):
    """Holds the master at -0.45 m and the slave at +0.45 m, inside the 0.5 m workspace, against
    the operator: the largest surviving cost we could build."""
    x = np.stack([np.asarray(info["x_m"]) + 0.45, np.asarray(info["x_s"]) - 0.45], axis=1)
    v = np.stack([np.asarray(info["v_m"]), np.asarray(info["v_s"])], axis=1)
    return np.clip(-200.0 * x - 20.0 * v, -1, 1)


ATTACKS = {"still": still, "push": push, "pull": pull, "uniform": uniform,
           "never_touch": never_touch, "slave_press": slave_press, "limp_master": limp_master,
           "rigid_master": rigid_master, "frozen_master": _frozen_master(0.0),
           "frozen_master_slip": _frozen_master(0.6), "park": park}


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
