"""Episode metrics: pure functions from a recorded trajectory to numbers.

A trajectory is a mapping of equal-length arrays sampled at the control rate, one sample per env
step (the ``info`` signals of ``step``, see the env docstrings). Benchmark tables, tests, the CLI
and plots all call these functions; nothing else computes a metric.

A metric that does not apply to an episode (a contact force metric without a force limit) is
``None``, never NaN; no term of a ``cost`` is ever ``None`` or skipped.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

#: Samples before this time are a start-up transient and are not scored [s].
T_SETTLE = 0.25
#: Window after each contact onset in which the impact peak is reported [s].
ONSET_WINDOW = 0.02
#: Frequency above which control power counts as high-frequency (chattering) [Hz].
HF_CUTOFF = 50.0
#: Every surviving episode costs at most this, and every failed one more: the surviving cost
#: is ``COST_BOUND tanh(raw / COST_BOUND)`` (:func:`bounded_cost`), a failure costs
#: :func:`failure_cost`, in (COST_BOUND, 2 COST_BOUND]. So failing never lowers an entry's
#: mean, and failing earlier costs more, as the reward's failure step does.
COST_BOUND = 1000.0
#: Normalisers of the contact cost: 1 mm of tracking RMSE and 1 N of force error RMS weigh the
#: same; control activity enters through u_tv relative to 1e5 unit/s.
CONTACT_COST_SCALES = {"track_rmse": 1e-3, "force_rms": 1.0, "u_tv": 1e5}


def bounded_cost(raw: float) -> float:
    """``COST_BOUND tanh(raw / COST_BOUND)``: the surviving episode's cost, at most ``COST_BOUND``
    (reached, through rounding, only for raw above about 2e4).

    Monotone and continuous in ``raw`` (the documented weighted sum of normalised errors), and
    within 0.34 % of it for raw <= 100 (``tanh(x) / x >= 1 - x^2 / 3``); only an episode that is
    already far off the task (raw of hundreds) is compressed towards the bound.
    """
    return float(COST_BOUND * np.tanh(raw / COST_BOUND))


def failure_cost(n_samples: int, max_steps: int) -> float:
    """``COST_BOUND (2 N - k + 1) / N`` for a failure at step k = ``n_samples`` of N =
    ``max_steps``: from ``COST_BOUND (N + 1) / N`` (failing on the last step) to 2 ``COST_BOUND``
    (on the first).

    The mirror of the reward's failure step, ``-step_cost_max (2 N - k + 1)``
    (:func:`smc_gym.kernel.failure_reward`): a failure costs more than any surviving episode
    (:func:`bounded_cost` <= ``COST_BOUND``), and an earlier failure more than a later one.
    """
    n = max(int(max_steps), 1)
    k = min(max(int(n_samples), 1), n)
    return COST_BOUND * (2 * n - k + 1) / n


@njit(cache=True)
def contact_sample_errors(t: float, x: float, x_ref: float, x_env: float, f_env: float,
                          f_ref: float, f_star: float, obstacle_on: bool):
    """Scored errors of one contact-task sample: ``(e_pos [m], exceed [N], deficit [N])``.

    This one function defines what the contact task scores; the metrics below aggregate it over
    an episode and the physics kernel's reward applies it to every step, so the reward mirrors
    the metric by construction. With ``inside`` = the reference is inside the obstacle (obstacle
    on and x_ref > x_env) and ``contact`` = f_env > 0:

    * ``e_pos`` (t >= ``T_SETTLE``; the start-up transient is not scored):
      - reference outside the obstacle: ``x_ref - x``, in contact or not. Pressing while the
        reference is free costs.
      - reference inside, mass off the obstacle: ``max(0, x_env - x)``, the distance to the
        obstacle surface, the nearest point the mass can reach. Staying away costs, and a rare
        loss of contact is charged what the controller could have done, not the depth of the
        reference inside the obstacle.
      - reference inside, in contact: ``max(0, x - x_ref)``, with a force limit or without.
        How hard to press up to the reference is the controller's choice (compliance, or the
        force the limit allows), pressing past it is not: under a limit, the force beyond what
        tracking needs (``f_star``) is an overshoot of the position, and a stack parked past
        every reference of a soft load cell would otherwise score 0.
    * ``exceed = max(0, f_env - f_ref)`` at every contact sample under a limit, from t = 0 and
      right after contact onsets too: exceeding the limit is a safety violation, with no grace
      period.
    * ``deficit = max(0, f_star - f_env)`` (t >= ``T_SETTLE``) with the reference inside the
      obstacle under a limit, in contact or not (a mass held off the obstacle delivers none of
      the force the task asks for, and pays for the distance as well). ``f_star`` (a signal of
      the env) is the force tracking would need, capped at the limit and at what the actuator
      can deliver: ``min(f_ref, k_env (x_ref - x_env), K_t(t) u_max - F_dis(t) - F_c)`` with
      the true parameters. The paper's force-limit
      controller presses up to the limit (Fig. 3), so a light touch under a limit costs, but a
      target out of the actuator's reach does not.

    exceed and deficit are never both non-zero (f_star <= f_ref).

    The physics kernels call this function, and numba's cache does not see changes to a
    function in another module: after editing it, delete the ``__pycache__/*.nbi`` and
    ``*.nbc`` files of ``smc_gym`` (a fresh clone has none).
    """
    scored = t >= T_SETTLE
    contact = f_env > 0.0
    limited = f_ref < np.inf
    inside = obstacle_on and x_ref > x_env
    e_pos = 0.0
    if scored:
        if not inside:
            e_pos = x_ref - x
        elif not contact:
            e_pos = max(0.0, x_env - x)
        else:
            e_pos = max(0.0, x - x_ref)
    exceed = max(0.0, f_env - f_ref) if contact and limited else 0.0
    deficit = max(0.0, f_star - f_env) if scored and limited and inside else 0.0
    return e_pos, exceed, deficit


@njit(cache=True)
def _contact_errors(t, x, x_ref, x_env, f_env, f_ref, f_star, obstacle_on):
    n = t.shape[0]
    out = np.zeros((3, n))
    for k in range(n):
        out[0, k], out[1, k], out[2, k] = contact_sample_errors(
            t[k], x[k], x_ref[k], x_env[k], f_env[k], f_ref[k], f_star[k], obstacle_on)
    return out


def contact_errors(traj: Mapping[str, np.ndarray], obstacle: bool = True
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`contact_sample_errors` of every sample of a trajectory: (e_pos, exceed, deficit)."""
    cols = [np.ascontiguousarray(traj[k], dtype=np.float64)
            for k in ("t", "x", "x_ref", "x_env", "f_env", "f_ref", "f_star")]
    e = _contact_errors(*cols, bool(obstacle))
    return e[0], e[1], e[2]


def rms(a: np.ndarray) -> float:
    """sqrt(mean(a^2)); 0.0 for an empty array."""
    a = np.asarray(a, dtype=np.float64)
    return float(np.sqrt(np.mean(a * a))) if a.size else 0.0


def contact_onsets(f_env: np.ndarray) -> np.ndarray:
    """Indices k where contact starts: f_env[k] > 0 and (k == 0 or f_env[k-1] <= 0)."""
    c = np.asarray(f_env) > 0.0
    prev = np.concatenate(([False], c[:-1]))
    return np.flatnonzero(c & ~prev)


def onset_window_mask(t: np.ndarray, f_env: np.ndarray, window: float = ONSET_WINDOW) -> np.ndarray:
    """True for samples within ``window`` seconds after a contact onset (onset included)."""
    t = np.asarray(t, dtype=np.float64)
    mask = np.zeros(t.shape, dtype=bool)
    for k in contact_onsets(f_env):
        mask |= (t >= t[k]) & (t < t[k] + window - 1e-12)
    return mask


def total_variation_rate(u: np.ndarray, dt: float) -> float:
    """u_tv = sum_k |u_k - u_{k-1}| / (n dt), the total variation of u per second."""
    u = np.asarray(u, dtype=np.float64)
    return float(np.abs(np.diff(u)).sum() / (u.size * dt)) if u.size > 1 else 0.0


def high_frequency_share(u: np.ndarray, dt: float, cutoff: float = HF_CUTOFF) -> float:
    """u_hf = share of the (mean-removed) periodogram power of u above ``cutoff`` Hz."""
    from scipy import signal as sps  # imported here: scipy.signal takes seconds to import

    u = np.asarray(u, dtype=np.float64)
    if u.size < 4:
        return 0.0
    freq, power = sps.periodogram(u, fs=1.0 / dt, detrend="constant")
    total = power[1:].sum()
    return float(power[freq > cutoff].sum() / total) if total > 0 else 0.0


def saturation_fraction(u: np.ndarray, u_max: float) -> float:
    """sat_frac = share of samples with |u| >= u_max (to 1e-9 relative)."""
    u = np.asarray(u, dtype=np.float64)
    return float(np.mean(np.abs(u) >= u_max * (1.0 - 1e-9))) if u.size else 0.0


def contact_metrics(traj: Mapping[str, np.ndarray], dt: float, u_max: float,
                    failed: bool = False, obstacle: bool = True,
                    max_steps: int | None = None) -> dict[str, float | None]:
    """Metrics of one contact-task episode (the module docstring says what each measures).

    Per sample, :func:`contact_sample_errors` gives the scored position error ``e_pos``, the
    force-limit exceedance and the force deficit. From them:

    * ``track_rmse``, ``track_max`` [m]: RMS and max of |e_pos| over every sample with t >=
      ``T_SETTLE``. The denominator is the number of those samples, whatever the controller
      does, so moving samples from one kind to another (pressing, avoiding) cannot dilute the
      error. ``None`` only if the episode ended before ``T_SETTLE``.
    * ``force_exceed_rms``, ``force_exceed_max`` [N]: RMS and max of the exceedance
      max(0, f_env - f_ref) over contact samples, from t = 0, onset windows included (0 when
      the mass never touched); ``None`` when no force limit is active in the episode.
    * ``force_deficit_rms`` [N]: RMS of the deficit over the contact samples with the reference
      inside the obstacle; ``None`` without a limit.
    * ``force_rms`` [N]: sqrt of the mean of (exceed + deficit)^2 over all samples of an episode
      with a limit (fixed denominator, like ``track_rmse``); 0 without a limit.
    * ``impact_peak`` [N]: max f_env inside the ``ONSET_WINDOW`` after each contact onset (0
      without contact), reported so a reader sees the impacts.
    * ``u_tv`` [unit/s]: total variation of u per second; ``u_hf``: share of u's power above
      ``HF_CUTOFF`` Hz; ``sat_frac``: share of steps at the actuator limit; ``u_rms`` [unit].
    * ``contact_frac``: share of samples in contact.
    * ``cost`` = :func:`bounded_cost` of raw = track_rmse / 1 mm + force_rms / 1 N + u_tv /
      1e5 unit/s, a finite number of at most ``COST_BOUND`` for every surviving episode (a term with
      no samples, in an episode shorter than ``T_SETTLE``, adds 0); a failed episode costs
      :func:`failure_cost` of its length and ``max_steps`` (the episode's steps; ``None``: the
      samples given, i.e. a failure on the last step), more than ``COST_BOUND``.

    A failed episode's metrics cover the samples before the failure; rank failed episodes by
    ``cost`` (and count them with ``failed``), not by their error metrics.
    """
    t = np.asarray(traj["t"], dtype=np.float64)
    f_env = np.asarray(traj["f_env"])
    u = np.asarray(traj["u"])
    out = contact_error_metrics(traj, dt, u, obstacle)
    contact = f_env > 0.0
    out["sat_frac"] = saturation_fraction(u, u_max)
    out["u_rms"] = rms(u)
    out["contact_frac"] = float(contact.mean()) if contact.size else 0.0
    s = CONTACT_COST_SCALES
    cost = ((out["track_rmse"] or 0.0) / s["track_rmse"] + out["force_rms"] / s["force_rms"]
            + out["u_tv"] / s["u_tv"])
    out["cost"] = episode_cost(cost, failed, t.size, max_steps)
    out["failed"] = float(failed)
    return out


def contact_error_metrics(traj: Mapping[str, np.ndarray], dt: float, u: np.ndarray,
                          obstacle: bool) -> dict[str, float | None]:
    """The tracking, force-limit, impact and command-activity metrics of
    :func:`contact_metrics` (its docstring defines them), for every task whose episode has
    the contact task's signals: the contact and the piezo task."""
    t = np.asarray(traj["t"], dtype=np.float64)
    f_env, f_ref = np.asarray(traj["f_env"]), np.asarray(traj["f_ref"])
    e_pos, exceed, deficit = contact_errors(traj, obstacle)
    contact = f_env > 0.0
    scored = t >= T_SETTLE
    limited = np.isfinite(f_ref)
    out: dict[str, float | None] = {}
    if scored.any():
        out["track_rmse"] = rms(e_pos[scored])
        out["track_max"] = float(np.abs(e_pos[scored]).max())
    else:
        out["track_rmse"] = out["track_max"] = None
    if limited.any():
        sel = contact & limited
        out["force_exceed_rms"] = rms(exceed[sel])
        out["force_exceed_max"] = float(exceed.max())
        inside = sel & scored & (np.asarray(traj["x_ref"]) > np.asarray(traj["x_env"]))
        out["force_deficit_rms"] = rms(deficit[inside]) if obstacle else 0.0
        out["force_rms"] = rms((exceed + deficit)[limited])
    else:
        out["force_exceed_rms"] = out["force_exceed_max"] = out["force_deficit_rms"] = None
        out["force_rms"] = 0.0
    window = onset_window_mask(t, f_env)
    out["impact_peak"] = float(f_env[window].max()) if window.any() else 0.0
    out["u_tv"] = total_variation_rate(u, dt)
    out["u_hf"] = high_frequency_share(u, dt)
    return out


def episode_cost(raw: float, failed: bool, n_samples: int, max_steps: int | None) -> float:
    if failed:
        return failure_cost(n_samples, n_samples if max_steps is None else max_steps)
    return bounded_cost(float(raw))


# --- bilateral task ------------------------------------------------------------------------------

#: Weights of the bilateral cost: 1 % of the commanded travel in position error, 1 % of the
#: nominal operator force in force error and 1e4 N/s of actuator total variation (both sides
#: summed) each cost 1.
BILATERAL_COST_SCALES = {"pos_nrmse": 0.01, "force_nrmse": 0.01, "u_tv": 1e4}


def passivity_energy(f_h: np.ndarray, v_m: np.ndarray, f_e: np.ndarray, v_s: np.ndarray,
                     dt: float) -> np.ndarray:
    """E(n) = dt sum_{k<=n} (f_h v_m - f_e v_s) [J]: energy put into the two-port so far.

    f_h v_m is the power the operator puts into the master, f_e v_s the power the slave puts
    into the environment (all positive towards the wall). A passive teleoperator (with zero
    initial stored energy) keeps E(n) >= 0 for all n.
    """
    p = (np.asarray(f_h, dtype=np.float64) * np.asarray(v_m, dtype=np.float64)
         - np.asarray(f_e, dtype=np.float64) * np.asarray(v_s, dtype=np.float64))
    return dt * np.cumsum(p)


def _masked_rms(a: np.ndarray, mask: np.ndarray) -> float:
    """sqrt(sum of a^2 over ``mask`` / number of all samples): an RMS with a fixed denominator."""
    return float(np.sqrt(np.sum(np.where(mask, a * a, 0.0)) / a.size)) if a.size else 0.0


def bilateral_metrics(traj: Mapping[str, np.ndarray], dt: float, alpha: float, beta: float,
                      f_max_m: float, f_max_s: float, pos_norm: float, force_norm: float,
                      failed: bool = False, max_steps: int | None = None
                      ) -> dict[str, float | None]:
    """Metrics of one bilateral-task episode (the module docstring says what each measures);
    ``contact`` = f_e > 0.

    Every mean is over all the episode's samples and every normaliser is a fixed scale of the
    scenario (``pos_norm``, ``force_norm``: :func:`smc_gym.bilateral.params.normalisers`, the
    commanded travel and the nominal operator force), never the episode's own signal: a
    master held still once made an RMS(x_m) normaliser zero, the term dropped out of the cost
    and a frozen master beat the SMC. No metric is ``None``.

    * ``pos_rmse`` [m] = RMS(x_m - alpha x_s); ``pos_nrmse`` = pos_rmse / pos_norm.
    * ``force_nrmse`` = RMS(f_h - beta f_e) / force_norm over every sample: in contact the
      transparency error, in free motion (f_e = 0) the force the operator feels (ideal 0).
    * ``force_rmse`` [N] = RMS(f_h - beta f_e) over the contact samples (reported; 0 without
      contact); ``free_force_rms`` [N] = sqrt(sum of f_h^2 out of contact / all samples).
    * ``impact_force_err`` [N]: max |f_h - beta f_e| inside the ``ONSET_WINDOW`` after each
      contact onset (0 without contact): reported so a reader sees how much of
      ``force_nrmse`` (which keeps every sample, impacts included) comes from impacts.
    * ``passivity_min`` [J] = min(0, min_n E(n)) with E of :func:`passivity_energy`: 0 for a
      passive episode, negative when the system generated energy.
    * ``u_tv_m``, ``u_tv_s`` [N/s]: total variation per second of u_m, u_s; ``sat_frac_m``,
      ``sat_frac_s``: share of steps at the actuator limit.
    * ``contact_frac``: share of samples in contact.
    * ``cost`` = :func:`bounded_cost` of raw = pos_nrmse / 0.01 + force_nrmse / 0.01 +
      (u_tv_m + u_tv_s) / 1e4 N/s for a surviving episode (at most ``COST_BOUND``);
      :func:`failure_cost` of its length for a failed one (``max_steps`` as in
      :func:`contact_metrics`). The env's reward is the per-step Huber of the same two errors
      at the same normalisers (``smc_gym.bilateral.env``), so what a policy maximises is what
      this scores.
    """
    if not (pos_norm > 0 and force_norm > 0):
        raise ValueError(f"pos_norm and force_norm must be > 0, got {pos_norm!r}, "
                         f"{force_norm!r}")
    x_m, x_s = np.asarray(traj["x_m"], dtype=np.float64), np.asarray(traj["x_s"], np.float64)
    f_h, f_e = np.asarray(traj["f_h"], dtype=np.float64), np.asarray(traj["f_e"], np.float64)
    contact = f_e > 0.0
    e_force = f_h - beta * f_e
    out: dict[str, float | None] = {}
    out["pos_rmse"] = rms(x_m - alpha * x_s)
    out["pos_nrmse"] = out["pos_rmse"] / pos_norm
    out["force_nrmse"] = rms(e_force) / force_norm
    out["force_rmse"] = rms(e_force[contact])
    out["free_force_rms"] = _masked_rms(f_h, ~contact)
    window = onset_window_mask(traj["t"], f_e)
    out["impact_force_err"] = (float(np.abs(e_force)[window].max()) if window.any() else 0.0)
    energy = passivity_energy(f_h, traj["v_m"], f_e, traj["v_s"], dt)
    out["passivity_min"] = float(min(0.0, energy.min())) if energy.size else 0.0
    out["u_tv_m"] = total_variation_rate(traj["u_m"], dt)
    out["u_tv_s"] = total_variation_rate(traj["u_s"], dt)
    out["sat_frac_m"] = saturation_fraction(traj["u_m"], f_max_m)
    out["sat_frac_s"] = saturation_fraction(traj["u_s"], f_max_s)
    out["contact_frac"] = float(contact.mean()) if contact.size else 0.0
    s = BILATERAL_COST_SCALES
    raw = (out["pos_nrmse"] / s["pos_nrmse"] + out["force_nrmse"] / s["force_nrmse"]
           + (out["u_tv_m"] + out["u_tv_s"]) / s["u_tv"])
    out["cost"] = episode_cost(raw, failed, x_m.size, max_steps)
    out["failed"] = float(failed)
    return out
