"""Episode metrics of the piezo task: pure functions of a recorded trajectory.

The per-sample errors are the contact task's (:func:`smc_gym.metrics.contact_sample_errors`,
the load cell as the obstacle at rest at ``x_env = x_load``), so the reward of
``smc_gym/Piezo1D-v0`` (built from the same function in the kernel) mirrors the cost here. Only
the scales differ: a piezo stack tracks to tens of nanometres, so 0.1 um of tracking RMSE, 1 N
of force error RMS and 1e4 V/s of command total variation each cost 1.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from smc_gym.metrics import contact_error_metrics, episode_cost, rms

#: Normalisers of the piezo cost [m, N, V/s].
PIEZO_COST_SCALES = {"track_rmse": 1e-7, "force_rms": 1.0, "u_tv": 1e4}


def piezo_metrics(traj: Mapping[str, np.ndarray], dt: float, v_mid: float, v_half: float,
                  failed: bool = False, load_cell: bool = True,
                  max_steps: int | None = None) -> dict[str, float | None]:
    """Metrics of one piezo-task episode, as :func:`smc_gym.metrics.contact_metrics` defines
    them for the contact task (same names, same per-sample errors, same fixed denominators):

    * ``track_rmse``, ``track_max`` [m]: RMS and max of the scored position error e_pos over the
      samples with t >= ``T_SETTLE`` (``None`` only for an episode shorter than that);
    * ``force_exceed_rms``, ``force_exceed_max`` [N]: the force above the reference over contact
      samples, from t = 0; ``force_deficit_rms`` [N]: the deficit below ``f_star`` in contact
      with the reference inside the load cell; ``force_rms`` [N]: sqrt of the mean of
      (exceed + deficit)^2 over all samples (0, the others ``None``, without a force reference);
    * ``impact_peak`` [N]: max f_env within 20 ms of each contact onset;
    * ``u_tv`` [V/s]: total variation of the command per second; ``u_hf``: share of its power
      above 50 Hz; ``sat_frac``: share of steps with the command at either end of the
      amplifier's range [v_mid - v_half, v_mid + v_half]; ``u_rms`` [V]: RMS of the command;
    * ``contact_frac``: share of samples in contact;
    * ``cost`` = :func:`smc_gym.metrics.bounded_cost` of track_rmse / 0.1 um + force_rms / 1 N +
      u_tv / 1e4 V/s; a failed episode costs :func:`smc_gym.metrics.failure_cost` of its length.
    """
    t = np.asarray(traj["t"], dtype=np.float64)
    f_env = np.asarray(traj["f_env"])
    u = np.asarray(traj["u"], dtype=np.float64)
    out = contact_error_metrics(traj, dt, u, load_cell)
    contact = f_env > 0.0
    out["sat_frac"] = (float(np.mean(np.abs(u - v_mid) >= v_half * (1.0 - 1e-9)))
                       if u.size else 0.0)
    out["u_rms"] = rms(u)
    out["contact_frac"] = float(contact.mean()) if contact.size else 0.0
    s = PIEZO_COST_SCALES
    raw = ((out["track_rmse"] or 0.0) / s["track_rmse"] + out["force_rms"] / s["force_rms"]
           + out["u_tv"] / s["u_tv"])
    out["cost"] = episode_cost(raw, failed, t.size, max_steps)
    out["failed"] = float(failed)
    return out
