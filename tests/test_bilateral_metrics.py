"""Bilateral metrics on hand-built trajectories."""

from __future__ import annotations

import numpy as np
import pytest

from smc_gym.metrics import (
    BILATERAL_COST_SCALES,
    COST_BOUND,
    bilateral_metrics,
    bounded_cost,
    failure_cost,
    passivity_energy,
)

DT = 1e-3
#: the fixed normalisers of the hand-built episodes: 6 cm of travel, 10 N of operator force
POS_NORM, FORCE_NORM = 0.06, 10.0


def traj(n=1000, **over):
    t = np.arange(1, n + 1) * DT
    x_m = 0.05 * np.sin(2 * np.pi * t)
    base = {"t": t, "x_m": x_m, "v_m": np.gradient(x_m, DT), "x_s": x_m.copy(),
            "v_s": np.gradient(x_m, DT), "x_d": x_m, "f_h": np.zeros(n), "f_e": np.zeros(n),
            "u_m": np.zeros(n), "u_s": np.zeros(n)}
    base.update(over)
    return base


def metrics(tr, alpha=1.0, beta=1.0, failed=False, max_steps=None):
    return bilateral_metrics(tr, dt=DT, alpha=alpha, beta=beta, f_max_m=85.0, f_max_s=85.0,
                             pos_norm=POS_NORM, force_norm=FORCE_NORM, failed=failed,
                             max_steps=max_steps)


def test_perfect_transparency_scores_zero():
    tr = traj()
    tr["f_e"] = np.where(np.arange(1000) > 500, 5.0, 0.0)
    tr["f_h"] = tr["f_e"].copy()
    m = metrics(tr)
    assert m["pos_rmse"] == 0.0 and m["pos_nrmse"] == 0.0
    assert m["force_rmse"] == 0.0 and m["force_nrmse"] == 0.0
    assert m["contact_frac"] == pytest.approx(0.499)


def test_position_error_uses_alpha_and_is_normalised_by_the_fixed_travel():
    tr = traj()
    tr["x_s"] = tr["x_m"] / 2.0 + 1e-3           # alpha = 2 with a 1 mm (slave) offset
    m = metrics(tr, alpha=2.0)
    assert m["pos_rmse"] == pytest.approx(2e-3)
    assert m["pos_nrmse"] == pytest.approx(2e-3 / POS_NORM)


def test_force_error_is_over_every_sample_with_fixed_denominators():
    n = 1000
    f_e = np.where(np.arange(n) >= 500, 4.0, 0.0)
    f_h = np.where(np.arange(n) >= 500, 2.2, 3.0)  # 3 N felt in free motion, 10 % error in contact
    m = metrics(traj(f_e=f_e, f_h=f_h), beta=0.5)
    assert m["force_rmse"] == pytest.approx(0.2)                       # over contact, reported
    assert m["force_nrmse"] == pytest.approx(np.sqrt((0.2**2 + 3.0**2) / 2) / FORCE_NORM)
    assert m["free_force_rms"] == pytest.approx(3.0 / np.sqrt(2))      # half the samples


def test_no_contact_and_no_motion_give_numbers_not_none():
    m = metrics(traj())
    assert m["force_rmse"] == 0.0 and m["force_nrmse"] == 0.0
    assert m["cost"] == pytest.approx(0.0)
    still = traj(x_m=np.zeros(1000), x_s=np.zeros(1000))
    assert all(v is not None for v in metrics(still).values())


def test_a_frozen_master_pays_for_the_distance_and_the_cost_is_continuous_at_rest():
    # The master held exactly still while the slave presses on a wall 4 cm away: the position
    # term is the whole distance over the fixed travel, not undefined (an RMS(x_m) normaliser
    # made it None and the term dropped out of the cost); a master slipping by 41 nm changes
    # the cost by a hair, not by orders of magnitude.
    n = 1000
    x_s = np.full(n, 0.04)
    f_e = np.full(n, 10.0)
    frozen = traj(x_m=np.zeros(n), x_s=x_s, f_e=f_e, f_h=f_e.copy())
    m = metrics(frozen)
    assert m["pos_nrmse"] == pytest.approx(0.04 / POS_NORM)
    assert m["cost"] == pytest.approx(bounded_cost(0.04 / POS_NORM / 0.01))
    assert m["cost"] > 60.0
    slip = metrics({**frozen, "x_m": np.full(n, 41e-9)})
    assert slip["cost"] == pytest.approx(m["cost"], rel=1e-5)


def test_passive_example_has_zero_passivity_min():
    # A free mass pushed by the operator: E = m v^2 / 2 >= 0 at all times.
    m_ = 1.0
    t = np.arange(1, 2001) * DT
    v = 0.1 * np.sin(2 * np.pi * t) ** 2
    a = np.gradient(v, DT)
    tr = traj(2000, v_m=v, f_h=m_ * a, v_s=np.zeros(2000))
    E = passivity_energy(tr["f_h"], tr["v_m"], tr["f_e"], tr["v_s"], DT)
    np.testing.assert_allclose(E, 0.5 * m_ * v**2, atol=5e-5)  # rectangle-rule error
    assert metrics(tr)["passivity_min"] > -1e-6


def test_passive_example_with_a_dissipative_wall():
    # Slave pushing into a damper: energy flows out to the environment, the operator pays it.
    n = 500
    v = np.full(n, 0.01)
    f = 50.0 * v
    tr = traj(n, v_m=v, v_s=v, f_h=f, f_e=f)
    assert metrics(tr)["passivity_min"] == 0.0


def test_active_example_has_negative_passivity_min():
    # A master that pushes the operator along its motion (negative damping, f_h = -c v_m)
    # generates energy: E(n) = -c dt sum v^2.
    n = 1000
    v = 0.05 * np.ones(n)
    c = 10.0
    tr = traj(n, v_m=v, f_h=-c * v, v_s=np.zeros(n))
    assert metrics(tr)["passivity_min"] == pytest.approx(-c * 0.05**2 * n * DT)


def test_per_side_activity_and_saturation():
    n = 1000
    u_m = np.where(np.arange(n) % 2 == 0, 85.0, -85.0)  # bang-bang at the limit
    m = metrics(traj(n, u_m=u_m))
    assert m["sat_frac_m"] == 1.0 and m["sat_frac_s"] == 0.0
    assert m["u_tv_m"] == pytest.approx(170.0 * (n - 1) / (n * DT))
    assert m["u_tv_s"] == 0.0


def test_saturation_counts_only_samples_at_each_sides_own_limit():
    # Different limits per side, and values just inside them: a metric that counted any large
    # |u|, used one limit for both sides or swapped them would give other fractions.
    n = 1000
    k = np.arange(n)
    f_max_m, f_max_s = 85.0, 40.0
    u_m = np.select([k < 200, k < 300, k < 600], [f_max_m, -f_max_m, 0.99 * f_max_m],
                    -f_max_m * (1 - 1e-6))                # 30 % at the limit
    u_s = np.select([k < 100, k < 150], [f_max_s * (1 - 1e-12), -f_max_s], 0.9 * f_max_s)
    m = bilateral_metrics(traj(n, u_m=u_m, u_s=u_s), dt=DT, alpha=1.0, beta=1.0,
                          f_max_m=f_max_m, f_max_s=f_max_s, pos_norm=POS_NORM,
                          force_norm=FORCE_NORM)
    assert m["sat_frac_m"] == pytest.approx(0.3)
    assert m["sat_frac_s"] == pytest.approx(0.15)       # 1e-12 below the limit counts
    swapped = bilateral_metrics(traj(n, u_m=u_m, u_s=u_s), dt=DT, alpha=1.0, beta=1.0,
                                f_max_m=f_max_s, f_max_s=f_max_m, pos_norm=POS_NORM,
                                force_norm=FORCE_NORM)
    assert swapped["sat_frac_m"] == 1.0 and swapped["sat_frac_s"] == 0.0


def test_cost_is_the_documented_weighted_sum():
    n = 1000
    f_e = np.where(np.arange(n) >= 500, 4.0, 0.0)
    f_h = np.where(np.arange(n) >= 500, 4.4, 0.1)
    u_s = np.linspace(0, 1, n)
    tr = traj(n, f_e=f_e, f_h=f_h, u_s=u_s)
    tr["x_s"] = tr["x_m"] * 0.99
    m = metrics(tr)
    s = BILATERAL_COST_SCALES
    expect = (m["pos_nrmse"] / s["pos_nrmse"] + m["force_nrmse"] / s["force_nrmse"]
              + (m["u_tv_m"] + m["u_tv_s"]) / s["u_tv"])
    assert m["cost"] == pytest.approx(bounded_cost(expect))
    assert m["cost"] == pytest.approx(expect, rel=1e-4)  # far below the bound: almost raw
    # a failure after 1000 of 3600 steps: more than any surviving episode, by how early it was
    failed = metrics(tr, failed=True, max_steps=3600)["cost"]
    assert failed == failure_cost(1000, 3600) == pytest.approx(COST_BOUND * 6201 / 3600)


def test_impact_force_error_is_the_peak_inside_onset_windows():
    n = 1000
    k = np.arange(n)
    f_e = np.where(k >= 500, 4.0, 0.0)
    f_h = f_e.copy()
    f_h[505] = 10.0   # 6 N error 5 ms after the onset: the impact
    f_h[700] = 20.0   # a larger error long after the onset is not an impact
    m = metrics(traj(f_e=f_e, f_h=f_h))
    assert m["impact_force_err"] == pytest.approx(6.0)
    assert metrics(traj())["impact_force_err"] == 0.0
