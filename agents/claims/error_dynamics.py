"""The paper's claim of Sec. 2.4 as a measurement (the keys of its result, the arguments
every claim takes and the notation: :mod:`smc_gym.agents.claims.paper`).

2. Error dynamics with Psi(sigma) = D sigma (Sec. 2.4)
------------------------------------------------------
The paper: with Psi(sigma_q) = D sigma_q the tracking error obeys ``Q e'' + (C + D Q) e' + C D e
= 0`` (e = q - q_ref): mass Q, damping C + D Q, spring C D. The printed text says ``Psi(sigma_q)
= -D sigma_q``; with sigma' = -Psi(sigma) of Sec. 2.2 that sign would make sigma grow and would
not give the printed equation with its positive coefficients, so we read Psi = D sigma. The
code's sigma is -sigma_q with Q = 1, and Psi is odd, so sigma' = -D sigma either way and the
equation is ``e'' + (C + D) e' + C D e = 0``; it factors as (Q s + C)(s + D), roots -C/Q and -D.

Measurement (:func:`error_dynamics`): free motion (obstacle off, noise and delay 0) with x_ref
= 0 (``ref_amp = 0``) and an initial error x0 = e0 = 5 mm, v0 = 0; T = 1e-4 s (Sec. 3.2),
0.1 s (ten time constants 1/C). The prediction is the ODE's exact solution at the sample
instants (``scipy.linalg.expm``) with the checked controller's C and D, from the same e(0),
e'(0); the error measure is max_k |e_measured(kT) - e_predicted(kT)| / |e0|. The largest input
the ODE asks for is ``m0 C D e0 / (Q kt0)`` (28 units for the shipped C = 150, D = 300 at e0 =
5 mm, below u_max = 100); ``holds`` requires both judged runs below u_max. Runs:

* ``nominal`` (judged): the checked controller on the nominal plant (no disturbance, friction
  or parameter variation), the plant the derivation assumes;
* ``paper-plant`` (judged): the same on the Sec. 3.2 plant (F_dis, friction, m(t), K_t(t)):
  the equation is derived for system (1) with its disturbances, which the equivalent control
  removes (the invariance of eq. 4), so it is part of the claim;
* ``eq6`` (contrast): eq. 6's own gain (lam = 1) with the same C and D on the nominal plant.

Tolerance :data:`ED_TOL` = 5 % of |e0|: the discrete loop realises sigma(k+1) = (1 - D T)
sigma(k) instead of exp(-D T) and F_eq is one sample old, O(D T) = 3 % effects on the D mode at
T = 1e-4 s. Measured: the shipped ``smc`` 0.87 % (nominal) and 2.8 % (Sec. 3.2 plant): holds;
eq. 6's gain 0.47 %. Does not hold: the gain cut to a tenth (13 %, 36 %; lam = 0.03 makes the
discrete loop's sigma mode oscillate instead of decaying at D), the paper's constants (3.1 %
nominal but 13 % on its own plant: eta = 120 is lam = 0.077, too weak to remove F_dis within
the layer), the relay (20 %, saturated; its Psi is U sign(sigma), not D sigma, and it is
predicted with the paper's D = 250). The force loop plays no part in free motion (force loop
off: the same 0.87 %, 2.8 %). On the Sec. 3.2 plant the SMC also has to supply the disturbance
force (up to 45 N, up to 88 units at the lowest K_t), so a negative e0 (moving against F_dis)
saturates there. For contrast the result also gives the error of the "ideal sliding"
prediction e' = -(C/Q) e (sigma = 0 from t = 0), which ignores the D transient (25 %): a
measure of how much the second-order equation explains.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg

from smc_gym.agents.claims.common import (
    BL_SUBSTEPS,
    SCENARIO,
    TASK,
    _contact_params,
    _ctrl_label,
    _overrides,
    _save,
)
from smc_gym.agents.core.rollout import Trajectory, run_episode
from smc_gym.baselines.contact import PAPER

#: Initial error e0 = x0 - x_ref(0) [m]; peak input m0 C D e0 / kt0 = 28 units < u_max for the
#: shipped C = 150, D = 300 (19.5 for the paper's C = 100, D = 250).
ED_E0 = 0.005
#: Sample time [s] of the paper's example (Sec. 3.2: T = 0.0001 s).
ED_T = 1e-4
#: Length [s]: ten time constants 1/C of the slow root.
ED_DURATION = 0.1
#: Accepted max |e_measured - e_predicted| / |e0| for ``holds``. The discrete loop realises
#: sigma(k+1) = (1 - D T) sigma(k) instead of exp(-D T) and F_eq is one sample old, which are
#: O(D T) = 3 % effects on the D mode at T = 1e-4 s (D = 300); we accept 5 %.
ED_TOL = 0.05
#: Velocity coefficient of the sliding function: the code's sigma has Q = 1 (Sec. 2.4).
Q_CODE = 1.0

#: The nominal plant of the error-dynamics runs (the model eq. 6 is derived for).
ED_ENV_IDEAL: dict[str, Any] = {"obstacle": False, "friction": False, "disturbance": False,
                                "param_variation": False, "noise_x": 0.0, "noise_v": 0.0,
                                "noise_f": 0.0, "delay_steps": 0, "ref_amp": 0.0, "v0": 0.0}
#: The Sec. 3.2 plant in free motion: disturbance, friction and parameter variation on.
ED_ENV_PAPER: dict[str, Any] = {**ED_ENV_IDEAL, "friction": True, "disturbance": True,
                                "param_variation": True}


def _predict(C: float, D: float, Q: float, e0: float, de0: float, T: float,
             n: int) -> np.ndarray:
    """e(kT), k = 0..n, of Q e'' + (C + D Q) e' + C D e = 0 from e(0) = e0, e'(0) = de0:
    the exact solution at the samples (the state transition exp(A T) applied k times)."""
    A = np.array([[0.0, 1.0], [-C * D / Q, -(C + D * Q) / Q]])
    phi = scipy.linalg.expm(A * T)
    x = np.array([e0, de0])
    out = np.empty(n + 1)
    out[0] = e0
    for k in range(1, n + 1):
        x = phi @ x
        out[k] = x[0]
    return out


def _measured_error(traj: Trajectory) -> tuple[np.ndarray, np.ndarray, float, float]:
    """t [s], e = x - x_ref [m] at t = 0, T, 2T, ... (the initial state first), e(0), e'(0)."""
    s, p = traj.signals, traj.meta["params"]
    phase = p["ref_phase"]
    x_ref0 = p["ref_amp"] * math.sin(phase)  # the sine reference at t = 0
    v_ref0 = p["ref_amp"] * p["ref_freq"] * math.cos(phase)
    e0, de0 = p["x0"] - x_ref0, p["v0"] - v_ref0
    t = np.concatenate([[0.0], s["t"]])
    e = np.concatenate([[e0], s["x"] - s["x_ref"]])
    return t, e, float(e0), float(de0)


def error_dynamics(controller: str = "smc", controller_overrides: Mapping[str, Any] | None = None,
                   *, e0: float = ED_E0, control_dt: float = ED_T,
                   duration: float = ED_DURATION, C: float | None = None,
                   D: float | None = None, tol: float = ED_TOL,
                   seed: int = 0) -> dict[str, Any]:
    """Claim 2 (Sec. 2.4): the measured tracking error against the solution of
    ``Q e'' + (C + D Q) e' + C D e = 0`` (Q = 1) from the same e(0) = e0, e'(0) = 0.

    ``controller``: a contact controller with a sliding function (default the shipped
    ``smc``); ``controller_overrides``: its fields; ``C``, ``D`` [1/s]: shorthands for the
    overrides of the sliding-function slope and the rate of Psi (default the controller's
    own); the prediction uses the controller's C and D (a controller without D, the relay,
    is predicted with the paper's D = 250 and cannot hold: its Psi is not D sigma). ``e0``
    [m]: initial error (x0 = e0, x_ref = 0); ``control_dt`` [s]: the sample time;
    ``duration`` [s]; ``tol``: accepted max |e_measured - e_predicted| / |e0|. ``holds`` if
    both judged runs, the nominal plant and the Sec. 3.2 plant, stay within ``tol`` without
    saturating or failing.
    """
    for name, val in (("e0", e0), ("control_dt", control_dt), ("duration", duration),
                      ("tol", tol)) + tuple((n, v) for n, v in (("C", C), ("D", D))
                                            if v is not None):
        if not isinstance(val, int | float) or isinstance(val, bool) or not math.isfinite(val):
            raise ValueError(f"{name} must be a finite number, got {val!r}")
    if e0 == 0 or abs(e0) > 0.5:
        raise ValueError(f"e0 must be nonzero and |e0| <= 0.5 m, got {e0!r}")
    for name, val in (("control_dt", control_dt), ("duration", duration), ("C", C), ("D", D),
                      ("tol", tol)):
        if val is not None and val <= 0:
            raise ValueError(f"{name} must be > 0, got {val!r}")
    if duration < 10 * control_dt:
        raise ValueError(f"duration must hold at least 10 samples of control_dt = "
                         f"{control_dt:g} s, got {duration!r} s")
    ov = _overrides(controller_overrides)
    ov.update({n: float(v) for n, v in (("C", C), ("D", D)) if v is not None})
    params = _contact_params(controller, ov)
    if not hasattr(params, "C"):
        raise ValueError(f"controller {controller!r} has no sliding function (no field C)")
    C_ = float(params.C)
    has_D = hasattr(params, "D")
    D_ = float(params.D) if has_D else float(PAPER.D)
    if not D_ > 0:
        raise ValueError(f"D must be > 0 for the second-order prediction, got {D_!r}")
    n_steps = math.ceil(duration / control_dt - 1e-9)
    timing = {"control_dt": float(control_dt), "sim_dt": control_dt / BL_SUBSTEPS,
              "time_limit": n_steps * control_dt, "x0": float(e0)}
    label = _ctrl_label(controller, ov)
    runs_spec = (
        ("nominal", f"{label}, nominal plant", controller, ov, ED_ENV_IDEAL, True),
        ("paper-plant", f"{label}, Sec. 3.2 disturbance, friction, m(t), K_t(t)", controller,
         ov, ED_ENV_PAPER, True),
        ("eq6", f"eq. 6 gain (lam = 1), C = {C_:g}, D = {D_:g}, nominal plant (contrast)",
         "smc-paper", {"eta": 0.0, "lam": 1.0, "C": C_, "D": D_}, ED_ENV_IDEAL, False),
    )
    runs: dict[str, dict[str, Any]] = {}
    for key, run_label, ctrl, run_ov, env, judged in runs_spec:
        traj = run_episode(TASK, ctrl, SCENARIO, seed, {**env, **timing}, run_ov)
        t, e, e_init, de_init = _measured_error(traj)
        pred = _predict(C_, D_, Q_CODE, e_init, de_init, control_dt, len(t) - 1)
        first_order = e_init * np.exp(-(C_ / Q_CODE) * t)
        u_max = float(traj.meta["nominal"]["u_max"])
        u_peak = float(np.max(np.abs(traj.signals["u"])))
        failure = str(traj.meta["failure"])
        finite = bool(np.isfinite(e).all())
        rel = float(np.max(np.abs(e - pred)) / abs(e_init)) if finite else None
        rel_first = float(np.max(np.abs(e - first_order)) / abs(e_init)) if finite else None
        saturated = bool(u_peak >= u_max * (1 - 1e-9))
        runs[key] = {"label": run_label, "controller": ctrl, "controller_overrides": run_ov,
                     "env_overrides": {**env, **timing}, "judged": judged, "failure": failure,
                     "t": t.tolist(), "e_measured": e.tolist(), "e_predicted": pred.tolist(),
                     "e_first_order": first_order.tolist(), "e0": e_init, "de0": de_init,
                     "rel_err": rel, "rel_err_first_order": rel_first, "u_peak": u_peak,
                     "u_max": u_max, "saturated": saturated,
                     "ok": bool(rel is not None and not failure and not saturated
                                and rel <= tol)}
    judged_runs = [k for k, *_, j in runs_spec if j]
    holds = bool(has_D and all(runs[k]["ok"] for k in judged_runs))
    verdict = "holds" if holds else "does not hold"

    def pct(x: float | None) -> str:
        return "n/a" if x is None else f"{100 * x:.2g} %"

    def err(key: str) -> str:
        run = runs[key]
        return pct(run["rel_err"]) + (" (saturated)" if run["saturated"] else "") + \
            (f" (failed: {run['failure']})" if run["failure"] else "")

    main = runs["nominal"]
    measured = (f"{verdict}: max |e_measured - e_predicted| / |e0| with e0 = {e0 * 1e3:g} mm, "
                f"T = {control_dt:g} s, C = {C_:g}, D = {D_:g}: {err('nominal')} for {label} "
                f"on the nominal plant (peak |u| = {main['u_peak']:.3g} of {main['u_max']:g}), "
                f"{err('paper-plant')} on the Sec. 3.2 plant (target {pct(tol)} on both); "
                f"{err('eq6')} with eq. 6's gain; the first-order e' = -C e misses by "
                f"{pct(main['rel_err_first_order'])}"
                + ("" if has_D else f"; {controller} has no D (its Psi is not D sigma), "
                                    f"predicted with the paper's D = {D_:g}"))
    return {
        "claim": "With Psi(sigma) = D sigma the tracking error obeys Q e'' + (C + D Q) e' + C D e "
                 "= 0: an impedance of mass Q, damping C + D Q and spring C D.",
        "where": "Sec. 2.4, second paragraph (with Sec. 2.2's sigma' = -Psi(sigma) and eq. 6)",
        "measured": measured,
        "holds": holds,
        "verdict": verdict,
        "conditions": f"{label}; tolerance {pct(tol)} of |e0| on the nominal and the Sec. 3.2 "
                      f"plant; no saturation",
        "controller": controller, "controller_overrides": ov,
        "Q": Q_CODE, "C": C_, "D": D_, "psi_is_D_sigma": has_D,
        "roots": [-C_ / Q_CODE, -D_],
        "impedance": {"mass": Q_CODE, "damping": C_ + D_ * Q_CODE, "spring": C_ * D_},
        "e0": float(e0), "control_dt": float(control_dt), "duration": n_steps * control_dt,
        "tol": float(tol), "scenario": SCENARIO, "seed": int(seed), "judged": "nominal",
        "judged_runs": judged_runs,
        "plots": {"sec2.4_error_dynamics.png": "sec2.4"},
        "runs": runs,
    }


def plot_error_dynamics(result: dict[str, Any], path: str | Path) -> None:
    """Measured e(t) against the Sec. 2.4 prediction (top) and their difference in % of |e0|
    (bottom), for every run of :func:`error_dynamics`."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 6.5), constrained_layout=True)
    ax = fig.subplots(2, 1, sharex=True)
    colors = ("tab:blue", "tab:orange", "tab:purple", "tab:green")
    main = result["runs"][result["judged"]]
    t = np.asarray(main["t"]) * 1e3
    ax[0].plot(t, np.asarray(main["e_predicted"]) * 1e3, "--", color="k", lw=1.5,
               label="predicted: Q e'' + (C + DQ) e' + CD e = 0")
    ax[0].plot(t, np.asarray(main["e_first_order"]) * 1e3, ":", color="0.5",
               label="ideal sliding e' = -(C/Q) e (contrast)")
    for (name, run), color in zip(result["runs"].items(), colors):
        tt = np.asarray(run["t"]) * 1e3
        e, pred = np.asarray(run["e_measured"]), np.asarray(run["e_predicted"])
        rel = "n/a" if run["rel_err"] is None else f"{100 * run['rel_err']:.2g} %"
        ax[0].plot(tt, e * 1e3, color=color, lw=1, label=f"measured, {run['label']}")
        ax[1].plot(tt, 100 * (e - pred) / abs(run["e0"]), color=color, lw=1,
                   label=f"{name}: max {rel}")
    ax[0].set_ylabel("e = x - x_ref [mm]")
    ax[0].set_title(f"Error dynamics with Psi = D sigma (paper Sec. 2.4), C = {result['C']:g}, "
                    f"D = {result['D']:g}, T = {result['control_dt']:g} s: "
                    f"{result.get('verdict', result['holds'])}", fontsize=10)
    ax[0].legend(fontsize=7, loc="upper right")
    ax[1].axhline(100 * result["tol"], color="0.6", lw=0.8, ls="--")
    ax[1].axhline(-100 * result["tol"], color="0.6", lw=0.8, ls="--", label="tolerance")
    ax[1].set_ylabel("(e_measured - e_predicted) / |e0| [%]")
    ax[1].set_xlabel("time [ms]")
    ax[1].legend(fontsize=7, loc="upper right")
    for a in ax:
        a.grid(alpha=0.3)
    _save(fig, path)
