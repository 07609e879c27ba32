"""Contact metrics on hand-built trajectories with known answers."""

import numpy as np
import pytest

from smc_gym import metrics as M

DT = 1e-3


def _traj(n=1000, **kw):
    """Obstacle far away (x_env = 1 m) unless given: every reference sample is outside it."""
    t = np.arange(1, n + 1) * DT
    base = dict(t=t, x=np.zeros(n), x_ref=np.zeros(n), x_env=np.ones(n), f_env=np.zeros(n),
                f_ref=np.full(n, np.inf), f_star=np.zeros(n), u=np.zeros(n))
    base.update(kw)
    return base


def test_sample_errors_cover_each_case():
    f = M.contact_sample_errors
    inf = np.inf
    # before the settle time only the exceedance counts
    assert f(0.1, 0.0, 0.2, 0.5, 0.0, inf, 0.0, True) == (0.0, 0.0, 0.0)
    assert f(0.1, 0.6, 0.2, 0.5, 20.0, 12.0, 10.0, True) == (0.0, 8.0, 0.0)
    # reference outside the obstacle: x_ref - x, in contact or not (pressing costs)
    assert f(0.3, 0.1, 0.15, 0.5, 0.0, inf, 0.0, True)[0] == pytest.approx(0.05)
    assert f(0.3, 0.52, 0.15, 0.5, 20.0, inf, 0.0, True)[0] == pytest.approx(-0.37)
    # reference inside, mass off the obstacle: distance to the surface, not to the reference
    assert f(0.3, 0.4, 0.9, 0.5, 0.0, inf, 0.0, True)[0] == pytest.approx(0.1)
    # ... and under a limit the missing force as well
    assert f(0.3, 0.4, 0.9, 0.5, 0.0, 12.0, 11.0, True)[0] == pytest.approx(0.1)
    assert f(0.3, 0.4, 0.9, 0.5, 0.0, 12.0, 11.0, True)[1:] == (0.0, 11.0)
    # reference inside, in contact, no limit: only pressing past the reference costs
    assert f(0.3, 0.55, 0.9, 0.5, 50.0, inf, 0.0, True) == (0.0, 0.0, 0.0)
    assert f(0.3, 0.92, 0.9, 0.5, 420.0, inf, 0.0, True)[0] == pytest.approx(0.02)
    # reference inside, in contact, limit: force deficit below f_star, exceedance above f_ref
    assert f(0.3, 0.51, 0.9, 0.5, 4.0, 12.0, 11.0, True) == (0.0, 0.0, 7.0)
    assert f(0.3, 0.53, 0.9, 0.5, 15.0, 12.0, 11.0, True) == (0.0, 3.0, 0.0)
    # ... and pressing past the reference below the limit costs its distance: a stack parked
    # beyond every reference of a soft load cell, under the limit, once scored 0
    assert f(0.3, 0.93, 0.9, 0.5, 10.0, 12.0, 8.0, True) == pytest.approx((0.03, 0.0, 0.0))
    # obstacle switched off: the reference is never "inside"
    assert f(0.3, 0.4, 0.9, 0.5, 0.0, inf, 0.0, False)[0] == pytest.approx(0.5)


def test_tracking_has_a_fixed_denominator_and_counts_contact_with_free_reference():
    n = 1000
    tr = _traj(n)
    t = tr["t"]
    err = np.where(t < M.T_SETTLE, 5.0, 0.01)  # start-up transient is ignored
    tr["x_ref"] = err
    contact = (t > 0.5) & (t < 0.7)
    tr["f_env"] = np.where(contact, 3.0, 0.0)  # pressing with the reference free still counts
    m = M.contact_metrics(tr, DT, 100.0)
    assert m["track_rmse"] == pytest.approx(0.01)
    assert m["track_max"] == pytest.approx(0.01)
    assert m["force_exceed_rms"] is None and m["force_rms"] == 0.0
    assert m["contact_frac"] == pytest.approx(contact.mean())
    # contact with the reference inside and no limit: a zero, still in the denominator
    tr["x_env"] = np.where(contact, -1.0, 1.0)
    tr["x"] = np.where(contact, err, 0.0)
    m = M.contact_metrics(tr, DT, 100.0)
    scored = t >= M.T_SETTLE
    assert m["track_rmse"] == pytest.approx(0.01 * np.sqrt(1 - contact[scored].mean()))


def test_exceedance_counts_from_t0_and_inside_onset_windows():
    n = 400
    tr = _traj(n)
    t = tr["t"]
    f = np.zeros(n)
    contact = (t >= 0.1) & (t < 0.3)
    f[contact] = 10.0
    onset = np.flatnonzero(contact)[0]
    f[onset:onset + 5] = 50.0  # impact spike inside the 20 ms window: exceedance, no excuse
    tr["f_env"] = f
    tr["f_ref"] = np.full(n, 10.0)
    m = M.contact_metrics(tr, DT, 100.0)
    exceed = np.maximum(0, f - 10.0)[contact]
    assert m["force_exceed_rms"] == pytest.approx(np.sqrt(np.mean(exceed**2)))
    assert m["force_exceed_max"] == pytest.approx(40.0)
    assert m["impact_peak"] == pytest.approx(50.0)
    assert m["force_rms"] == pytest.approx(np.sqrt(np.sum(exceed**2) / n))


def test_deficit_scores_a_light_touch_under_a_limit():
    n = 1000
    tr = _traj(n, x_ref=np.full(n, 0.3), x_env=np.full(n, 0.1), x=np.full(n, 0.1001),
               f_ref=np.full(n, 12.0), f_star=np.full(n, 12.0), f_env=np.full(n, 2.0))
    m = M.contact_metrics(tr, DT, 100.0)
    scored = tr["t"] >= M.T_SETTLE
    assert m["force_deficit_rms"] == pytest.approx(10.0)
    assert m["force_rms"] == pytest.approx(10.0 * np.sqrt(scored.mean()))
    assert m["track_rmse"] == 0.0
    assert m["cost"] == pytest.approx(M.bounded_cost(m["force_rms"]))


def test_onsets_and_window():
    f = np.array([0, 1, 1, 0, 0, 2, 0, 3])
    np.testing.assert_array_equal(M.contact_onsets(f), [1, 5, 7])
    assert M.contact_onsets(np.array([1.0, 1.0])).tolist() == [0]
    t = np.arange(8) * 0.01
    mask = M.onset_window_mask(t, f, window=0.02)
    np.testing.assert_array_equal(mask, [0, 1, 1, 0, 0, 1, 1, 1])


def test_control_activity_metrics():
    u = np.array([0.0, 1.0, 0.0, 1.0])
    assert M.total_variation_rate(u, 0.5) == pytest.approx(3 / 2.0)
    assert M.saturation_fraction(np.array([100.0, -100.0, 50.0, 0.0]), 100.0) == 0.5
    assert M.rms(np.array([3.0, -3.0])) == 3.0 and M.rms(np.array([])) == 0.0
    t = np.arange(2000) * DT
    assert M.high_frequency_share(np.sin(2 * np.pi * 200 * t), DT) > 0.99
    assert M.high_frequency_share(np.sin(2 * np.pi * 5 * t), DT) < 0.01
    mix = np.sin(2 * np.pi * 5 * t) + np.sin(2 * np.pi * 200 * t)
    assert M.high_frequency_share(mix, DT) == pytest.approx(0.5, abs=0.02)
    assert M.high_frequency_share(np.full(100, 3.0), DT) == 0.0


def test_cost_combines_normalised_terms_and_failure():
    tr = _traj(1000, x_ref=np.full(1000, 2e-3), u=np.zeros(1000))
    m = M.contact_metrics(tr, DT, 100.0)
    assert m["cost"] == pytest.approx(2.0, rel=1e-5)  # 2 mm / 1 mm, no limit, no control activity
    tr["f_ref"] = np.full(1000, 10.0)
    tr["f_env"] = np.where(tr["t"] > 0.9, 13.0, 0.0)
    m = M.contact_metrics(tr, DT, 100.0)
    assert m["force_exceed_rms"] == pytest.approx(3.0)
    raw = m["track_rmse"] / 1e-3 + 3.0 * np.sqrt(0.1)
    assert m["cost"] == pytest.approx(M.bounded_cost(raw)) == pytest.approx(raw, rel=1e-4)
    failed = M.contact_metrics(tr, DT, 100.0, failed=True, max_steps=2000)
    assert failed["cost"] == M.failure_cost(1000, 2000) == 1500.5 and failed["failed"] == 1.0


def test_cost_is_finite_even_when_nothing_is_scored():
    tr = _traj(100, x_ref=np.full(100, 0.5))  # all samples before T_SETTLE
    m = M.contact_metrics(tr, DT, 100.0)
    assert m["track_rmse"] is None and m["track_max"] is None and m["cost"] == 0.0
    assert all(v is None or np.isfinite(v) for v in m.values())
    # always in contact under a limit, reference free: pressing is a tracking error
    tr = _traj(1000, f_env=np.full(1000, 15.0), f_ref=np.full(1000, 10.0), x=np.full(1000, 0.1))
    m = M.contact_metrics(tr, DT, 100.0)
    assert m["track_rmse"] == pytest.approx(0.1) and m["force_exceed_rms"] == pytest.approx(5.0)
    assert np.isfinite(m["cost"]) and m["cost"] > 100.0
