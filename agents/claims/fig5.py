"""The paper's Fig. 5 as a claim (the keys of its result, the arguments
every claim takes and the notation: :mod:`smc_gym.agents.claims.paper`).

5. Fig. 5: position and force tracking of the PZT stack (Sec. 3.2, the experiment)
----------------------------------------------------------------------------------
What the paper shows: a PSt150/5/60 stack on an SVR150/3 amplifier pressing a load cell, with
``sigma = C dx + dx' - theta_dF``, C = 800, D = 2500, D_F = 1900, eta_F = 0.25; "the position
reference is x_r = 20 + cos(0.5t) micrometers and the force reference is either 11,5 or 21,5 N.
The transitions from position tracking to force tracking and vice versa are clearly shown in
figures. In all situations systems behaves as predicted." Neither the figure nor a plant model
is in the text we have; the plant is the piezo task's (``smc_gym.piezo``, docs/piezo.md), the
paper's load cell (20 N/um) at 19.5 um inside the reference's 19-21 um so both force references
bind every period. The controller checked by default is the paper's own (``smc-paper``: its
constants at its T).

Runs (:data:`FIG5_RUNS`, seed 0, one period of 12.566 s at the paper's T = 1e-4 s): ``paper``
(F_r = 11.5 N) and ``paper-limit21.5`` on the paper's cell, and ``paper-soft`` and
``paper-stiff`` at 11.5 N on cells of half and twice its stiffness, with the controller's
nominal model left at the paper's cell ("In all situations systems behaves as predicted"): a
controller that does not use its force measurement cannot pass all four. Where tracking x_r
would press more than F_r (``k_load (x_r - x_load) > F_r``, the true parameters) the stack
should track the force, and the position elsewhere; the reference passes between the two twice
a period. Not judged for the RMS values: :data:`FIG5_SETTLE` = 0.5 s after the start (the
episode starts at rest at 60 V, pressing 22 N) and :data:`FIG5_SWITCH_SETTLE` = 5 / C after
every switch. The targets are shares of what the paper states, fixed before any run was
measured (:data:`FIG5_SHARE` = 5 %), not the simulated SMC's own values. Checks, per run:

* it finishes without failure;
* position tracking: RMS(x_r - x) over the position-tracking samples <= :data:`FIG5_POS` =
  100 nm, 5 % of the reference's 2 um peak to peak;
* force tracking: RMS(f_env - F_r) over the force-tracking samples <= 5 % of F_r;
* the transitions ("clearly shown"): the largest |f_env - f*| within
  :data:`FIG5_TRANSITION_WINDOW` = 0.5 s either side of every switch <= 5 % of F_r, with
  ``f* = min(F_r, k_load (x_r - x_load)^+)`` the force ideal tracking presses (``f_star`` of the
  env): the force leaves F_r when and as x_r asks and meets F_r without overshoot. A run
  without a switch fails this check (nothing to judge);
* no chattering: the RMS of the command above 50 Hz <= :data:`FIG5_U_HF_RMS` = 0.1 V (the
  reference's content is below 0.1 Hz), Fig. 3's criterion in volts.

Measured (one period, docs/results/paper.md): ``smc-paper`` holds on ``paper``,
``paper-limit21.5`` and ``paper-soft`` (position RMS 5-7 nm, force RMS 0.01-0.013 N, at most
0.25 N at the transitions, 0.011 V above 50 Hz) and overshoots by 0.70 N at a transition on
``paper-stiff`` (target 0.575 N): does not hold. Does not hold either (4 s episodes,
``tests/test_claims.py``): ``zero``; the force loop off; a slow position loop; no force
feedback after the first sample on a target clipped at the contact point (force RMS 2.05 N on
the soft cell, 11.5 N on the stiff one); the paper's SMC plus a +-0.25 V square wave at 5 kHz
(0.33-0.47 V above 50 Hz, 2.2 N at the transitions); eta_F read in um/(s N) on a 200 N/um cell
(force RMS 25.9 N).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from smc_gym.agents.claims.common import (
    FIG_SEED,
    _check,
    _ctrl_label,
    _overrides,
    _record,
    _save,
    _time_limit,
)
from smc_gym.agents.core.rollout import Trajectory, run_episode
from smc_gym.baselines import make_controller
from smc_gym.metrics import HF_CUTOFF
from smc_gym.tasks import TASK_SPECS

#: the task of Fig. 5 (paper Sec. 3.2's experiment) and its runs: (key, scenario, load-cell
#: stiffness of the plant [N/m] or None for the scenario's, label). The controller's nominal
#: model is always the scenario's (a 20 N/um cell): the soft and stiff runs put another cell
#: against the stack without telling the controller ("In all situations systems behaves as
#: predicted"), which a controller that does not use its force measurement cannot pass.
FIG5_TASK = "piezo"
FIG5_RUNS = (("paper", "paper", None, "force reference F_r = 11.5 N"),
             ("paper-limit21.5", "paper-limit21.5", None, "force reference F_r = 21.5 N"),
             ("paper-soft", "paper", 10e6, "F_r = 11.5 N, a load cell of half the stiffness"),
             ("paper-stiff", "paper", 40e6, "F_r = 11.5 N, a load cell of twice the stiffness"))
#: Fig. 5's targets are shares of what the paper states, fixed before any run was measured
#: (module docstring, "Fig. 5"): FIG5_SHARE of the reference's 2 um peak to peak for the
#: position, of F_r for the force and at the transitions
FIG5_SHARE = 0.05
FIG5_REF_PP = 2e-6
FIG5_POS = FIG5_SHARE * FIG5_REF_PP
#: the start-up window [s] (the episode starts at rest at 60 V pressing about 22 N, not in the
#: paper's figure) and the window after each switch of the reference: five time constants of
#: the paper's slowest manifold, 1 / C (sigma = C dx + dx' settles at rate C)
FIG5_SETTLE = 0.5
FIG5_SWITCH_SETTLE = 5.0 / 800.0
#: the transitions: the largest |f_env - f*| within FIG5_TRANSITION_WINDOW [s] either side of
#: every switch of the reference, f* = min(F_r, k_load (x_r - x_load)^+) the force tracking
#: would press
FIG5_TRANSITION_WINDOW = 0.5
#: no chattering: the RMS of the command above HF_CUTOFF (50 Hz, the reference's content is
#: below 0.1 Hz) [V]; 0.1 V moves the free stack 40 nm, 2 % of the reference's peak to peak
FIG5_U_HF_RMS = 0.1


def fig5_analysis(traj: Trajectory) -> dict[str, Any]:
    """Fig. 5's quantities of one piezo episode (module docstring, "Fig. 5"): where the
    reference asks for force tracking, its switches, the RMS position and force errors over the
    judged samples and the largest force error in the transition windows."""
    s, p = traj.signals, traj.meta["params"]
    t, f_ref = s["t"], float(p["force_limit"])
    wants_force = p["k_load"] * (s["x_ref"] - p["x_load"]) > f_ref
    switches = [float(t[k + 1]) for k in np.flatnonzero(np.diff(wants_force.astype(int)))]
    settled = t >= FIG5_SETTLE
    window = np.zeros(t.shape, dtype=bool)
    for ts in switches:
        settled &= ~((t >= ts) & (t < ts + FIG5_SWITCH_SETTLE))
        window |= (t >= ts - FIG5_TRANSITION_WINDOW) & (t < ts + FIG5_TRANSITION_WINDOW)
    pos = (s["x_ref"] - s["x"])[~wants_force & settled]
    force = (s["f_env"] - f_ref)[wants_force & settled]
    dev = np.abs(s["f_env"] - s["f_star"])[window]
    u_hf_rms = _high_passed_rms(np.asarray(s["u"], dtype=np.float64)[t >= FIG5_SETTLE],
                                float(t[1] - t[0]) if t.size > 1 else 1.0)
    return {"F_r": f_ref, "switches": switches, "pos_rms": _rms(pos), "force_rms": _rms(force),
            "transition_max": float(dev.max()) if dev.size else None, "u_hf_rms": u_hf_rms,
            "wants_force": wants_force}


def _high_passed_rms(u: np.ndarray, dt: float) -> float | None:
    """RMS of ``u`` above HF_CUTOFF (a 4th-order Butterworth high-pass, forwards and backwards
    so that its phase does not matter), after the start-up window: the step from the start
    state is not chattering. A filter, not a periodogram: a periodogram of a few seconds of a
    slowly moving command leaks the trend's power above the cutoff."""
    from scipy import signal as sps

    if u.size < 64:
        return None
    sos = sps.butter(4, HF_CUTOFF, btype="highpass", fs=1.0 / dt, output="sos")
    return _rms(sps.sosfiltfilt(sos, u))


def _rms(a: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(a * a))) if a.size else None


def _fig5_run(controller: Any, scenario: str, k_load: float | None, ov: Mapping[str, Any],
              seed: int, env: Mapping[str, Any] | None) -> Trajectory:
    """One Fig. 5 run; with ``k_load`` the plant's load cell differs from the one in the
    controller's nominal model (the scenario's)."""
    nominal = gym.make(TASK_SPECS[FIG5_TASK].env_id, scenario=scenario).unwrapped.nominal

    def factory(_plant_nominal: Any, n: int):
        if isinstance(controller, str):
            return make_controller(FIG5_TASK, controller, nominal, n, **dict(ov))
        return controller(nominal, n)

    plant = {**dict(env or {}), **({} if k_load is None else {"k_load": k_load})}
    return run_episode(FIG5_TASK, factory, scenario, seed, plant or None)


def fig5(controller: Any = "smc-paper", controller_overrides: Mapping[str, Any] | None = None, *,
         time_limit: float | None = None, seed: int = FIG_SEED,
         env: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Fig. 5 (Sec. 3.2, the PZT experiment): the stack tracks x_r = 20 + cos(0.5 t) um away
    from the load cell and the force F_r = 11.5 or 21.5 N where x_r would press more, passing
    between the two where the reference does; ``holds`` only if every check passes.

    ``controller``: a piezo controller of ``smc_gym.baselines.CONTROLLERS`` (default the
    paper's constants, ``smc-paper``), or a ``factory(nominal, num_envs)`` with a ``label``;
    ``controller_overrides``: a named controller's fields; ``time_limit`` [s]: episode length
    (default the scenarios' one period, 12.566 s; a shorter one sees fewer switches, and the
    transition check asks for those it sees); ``env``: plant fields for every run (the soft and
    stiff runs keep their own ``k_load``). Targets and their source in the module docstring
    ("Fig. 5").
    """
    ov = _overrides(controller_overrides)
    name = controller if isinstance(controller, str) else str(
        getattr(controller, "label", type(controller).__name__))
    env = {**_time_limit(time_limit), **_overrides(env, "env")}
    runs: dict[str, dict[str, Any]] = {}
    checks: list[dict[str, Any]] = []
    for key, scenario, k_load, label in FIG5_RUNS:
        tr = _fig5_run(controller, scenario, k_load, ov, seed, env)
        m = tr.metrics()
        a = fig5_analysis(tr)
        run = {"label": label, "scenario": scenario, "k_load": k_load,
               "failed": bool(m["failed"]), "failure": str(tr.meta["failure"]),
               **{k: a[k] for k in ("F_r", "switches", "pos_rms", "force_rms",
                                    "transition_max", "u_hf_rms")},
               **{k: m[k] for k in ("track_rmse", "force_exceed_rms", "force_deficit_rms",
                                    "u_hf")}}
        runs[key] = run
        share = FIG5_SHARE * a["F_r"]
        checks.append({"name": f"{key}: finished without failure", "value": None,
                       "bound": None, "unit": "", "ok": not run["failed"],
                       "why": run["failure"]})
        checks.append(_check(f"{key}: position RMS", a["pos_rms"], FIG5_POS, "m"))
        checks.append(_check(f"{key}: force RMS", a["force_rms"], share, "N"))
        checks.append({**_check(f"{key}: transitions", a["transition_max"], share, "N"),
                       "why": f"largest |f_env - f*| within {FIG5_TRANSITION_WINDOW:g} s of the "
                              f"{len(a['switches'])} switches of the reference"})
        checks.append({**_check(f"{key}: no chattering", a["u_hf_rms"], FIG5_U_HF_RMS, "V"),
                       "why": "RMS of the command above 50 Hz"})
    failed = [c["name"] for c in checks if not c["ok"]]
    holds = not failed
    verdict = "holds" if holds else "does not hold"

    def num(v: float | None, scale: float, fmt: str) -> str:
        return "n/a" if v is None else format(v * scale, fmt)

    measured = (f"{verdict}: " + "; ".join(
        f"{key} (F_r = {r['F_r']:g} N): position RMS {num(r['pos_rms'], 1e9, '.3g')} nm "
        f"(target {1e9 * FIG5_POS:g}), force RMS {num(r['force_rms'], 1, '.3g')} N (target "
        f"{FIG5_SHARE * r['F_r']:.3g}), largest force error at the {len(r['switches'])} "
        f"transitions {num(r['transition_max'], 1, '.3g')} N (target "
        f"{FIG5_SHARE * r['F_r']:.3g}), command above 50 Hz {num(r['u_hf_rms'], 1, '.2g')} V "
        f"RMS (target {FIG5_U_HF_RMS:g})"
        for key, r in runs.items()) + (f"; fails: {', '.join(failed)}" if failed else ""))
    label = _ctrl_label(name, ov)
    length = f"{env['time_limit']:g} s" if "time_limit" in env else "one period (12.566 s)"
    return {"claim": "The SMC with the force loop tracks the position reference x_r = 20 + "
                     "cos(0.5 t) um and the force references 11.5 and 21.5 N on the PZT stack "
                     "with its hysteresis, with the transitions from position to force "
                     "tracking and back.",
            "where": "Sec. 3.2, Figs. 4-5", "measured": measured, "holds": bool(holds),
            "verdict": verdict,
            "conditions": f"{label}, seed {seed}, T = 1e-4 s, {length}; the plant of "
                          f"smc_gym.piezo (docs/piezo.md); targets in "
                          f"agents/claims/fig5.py",
            **_record(name, ov, seed, env, checks, failed, runs),
            "plots": {f"fig5_{k}.png": f"fig5:{k}" for k in runs}}


def plot_fig5(traj: Trajectory, analysis: Mapping[str, Any], title: str) -> Any:
    """Position and force against their references, the force-tracking intervals of the
    reference shaded, its switches dashed, the force f* that tracking would press dotted."""
    from matplotlib.figure import Figure

    s, um = traj.signals, 1e6
    t = s["t"]
    fig = Figure(figsize=(9, 6), layout="constrained")
    ax = fig.subplots(2, 1, sharex=True)
    ax[0].plot(t, s["x_ref"] * um, "--", color="k", lw=1, label="x_r = 20 + cos(0.5 t)")
    ax[0].plot(t, s["x"] * um, color="tab:blue", lw=1, label="x")
    ax[0].axhline(traj.meta["params"]["x_load"] * um, color="0.5", lw=0.8,
                  label="load-cell surface")
    ax[0].set_ylabel("position [um]")
    ax[1].plot(t, s["f_star"], ":", color="tab:green", lw=1.2,
               label="f* = min(F_r, k_load (x_r - x_load)+)")
    ax[1].plot(t, s["f_env"], color="tab:red", lw=1, label="f_env (load cell)")
    ax[1].axhline(analysis["F_r"], ls="--", color="k", lw=1, label=f"F_r = {analysis['F_r']:g} N")
    ax[1].set_ylabel("force [N]")
    ax[1].set_xlabel("time [s]")
    wf = np.asarray(analysis["wants_force"], dtype=bool)
    for a in ax:
        a.fill_between(t, 0, 1, where=wf, color="tab:orange", alpha=0.12,
                       transform=a.get_xaxis_transform(), label="force tracking (reference)")
        for k, ts in enumerate(analysis["switches"]):
            a.axvline(ts, color="tab:orange", ls="--", lw=1,
                      label="switch of the reference" if k == 0 else None)
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=7)
    ax[0].set_title(title, fontsize=10)
    return fig


def _plot_fig5(result: dict[str, Any], path: str | Path, key: str) -> None:
    r = result["runs"][key]
    controller = result.get("controller", "smc-paper")
    tr = _fig5_run(controller, r["scenario"], r["k_load"],
                   result.get("controller_overrides") or {}, result.get("seed", FIG_SEED),
                   result.get("env_overrides"))
    who = _ctrl_label(controller, result.get("controller_overrides") or {})
    title = (f"Fig. 5, {r['label']}: {who}, seed {result.get('seed', FIG_SEED)}: "
             f"{result.get('verdict')}")
    _save(plot_fig5(tr, fig5_analysis(tr), title), path)
