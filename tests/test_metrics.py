"""Contact metrics on hand-built trajectories with known answers."""

import numpy as np
import pytest

from smc_gym import metrics as M

DT = 1e-3


def _traj(n=1000, **kw):
    t = np.arange(1, n + 1) * DT
    base = dict(t=t, x=np.zeros(n), x_ref=np.zeros(n), f_env=np.zeros(n),
                f_ref=np.full(n, np.inf), u=np.zeros(n))
    base.update(kw)
    return base


def test_tracking_counts_only_free_samples_after_settling():
    n = 1000
    tr = _traj(n)
    t = tr["t"]
    err = np.where(t < M.T_SETTLE, 5.0, 0.01)  # start-up transient is ignored
    contact = (t > 0.5) & (t < 0.7)
    err[contact] = 1.0  # in contact the obstacle, not the controller, sets x
    tr["x_ref"] = err
    tr["f_env"] = np.where(contact, 3.0, 0.0)
    m = M.contact_metrics(tr, DT, 100.0)
    assert m["track_rmse"] == pytest.approx(0.01)
    assert m["track_max"] == pytest.approx(0.01)
    assert m["force_exceed_rms"] is None and m["force_exceed_max"] is None
    assert m["contact_frac"] == pytest.approx(contact.mean())


def test_force_exceedance_skips_onset_window_and_impact_peak_sees_it():
    n = 400
    tr = _traj(n)
    t = tr["t"]
    f = np.zeros(n)
    contact = (t >= 0.1) & (t < 0.3)
    f[contact] = 12.0
    onset = np.flatnonzero(contact)[0]
    f[onset:onset + 5] = 50.0  # impact spike inside the 20 ms window
    f[(t >= 0.2) & (t < 0.25)] = 14.0  # 4 N above the limit for 50 samples
    tr["f_env"] = f
    tr["f_ref"] = np.full(n, 10.0)
    m = M.contact_metrics(tr, DT, 100.0)
    scored = contact & ~((t >= t[onset]) & (t < t[onset] + 0.02 - 1e-12))
    exceed = np.maximum(0, f - 10.0)[scored]
    assert m["force_exceed_rms"] == pytest.approx(np.sqrt(np.mean(exceed**2)))
    assert m["force_exceed_max"] == pytest.approx(4.0)
    assert m["impact_peak"] == pytest.approx(50.0)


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
    assert m["cost"] == pytest.approx(2.0)  # 2 mm / 1 mm, no limit, no control activity
    tr["f_ref"] = np.full(1000, 10.0)
    tr["f_env"] = np.where(tr["t"] > 0.9, 13.0, 0.0)
    m = M.contact_metrics(tr, DT, 100.0)
    assert m["force_exceed_rms"] == pytest.approx(3.0)
    assert m["cost"] == pytest.approx(m["track_rmse"] / 1e-3 + 3.0)
    failed = M.contact_metrics(tr, DT, 100.0, failed=True)
    assert failed["cost"] == M.COST_FAILURE and failed["failed"] == 1.0


def test_nothing_to_score_is_none_not_a_perfect_zero():
    tr = _traj(100, x_ref=np.full(100, 0.5))  # all samples before T_SETTLE
    m = M.contact_metrics(tr, DT, 100.0)
    assert m["track_rmse"] is None and m["track_max"] is None and m["cost"] is None
    assert all(v is None or np.isfinite(v) for v in m.values())
    # always in contact under a limit: the exceedance is still scored
    tr = _traj(1000, f_env=np.full(1000, 15.0), f_ref=np.full(1000, 10.0))
    m = M.contact_metrics(tr, DT, 100.0)
    assert m["track_rmse"] is None and m["force_exceed_rms"] == pytest.approx(5.0)
    assert m["cost"] == pytest.approx(5.0)

