"""The paper's Fig. 3 as a claim (the keys of its result, the arguments
every claim takes and the notation: :mod:`smc_gym.agents.claims.paper`).

3. Fig. 3: tracking, compliance and force limit on the contact task (Sec. 3.2)
------------------------------------------------------------------------------
What the paper shows. The figure itself is not in the text we have, only its caption and the
text around it: the 1-DOF plant of eq. 10 with m(t), K_t(t), F_dis(t) and stiction, T = 1e-4
s, x_ref = 0.35 sin(2 pi t), an obstacle at x_e = 0.15 (1 + 0.3 sin 8 pi t) with F_e = 1000
(x - x_e) + 5 (x' - x_e'), run with compliance alpha = 0.25 and no limit, and with the force
limited by F_e^ref = F0 (1 + 0.25 sin 10 pi t), F0 = 40 and 12 N. The text: "despite large
changes of the system parameters and disturbance, the motion of the system is tracking the
reference", the force is held at the (time-varying) limit, compliance yields to the obstacle,
and the structure keeps "stability of the system under different control tasks and smooth
transition between them". A figure at print resolution would show overlapping position curves
for any error below about 1 % of the 0.35 m amplitude, which every controller tried meets
(the relay, the paper's constants, a gain cut to a tenth: 0.2-0.4 mm), so the tracking level
is taken from the paper's own discrete-time analysis instead, and the other parts from the
text's numbers. Runs (:data:`FIG3_RUNS`, seed 0, the scenarios' 2 s): ``paper`` (no limit),
``paper`` with alpha = 0.25, ``paper-limit40``, ``paper-limit12``. Checks, all on the metrics
of ``smc_gym.metrics.contact_metrics``:

* every run finishes without failure ("keeps stability");
* tracking: ``track_rmse`` <= :data:`FIG3_TRACK_RMSE` = 0.2 mm on the three runs without
  compliance (compliance moves the mass off the reference by design; its track_rmse is
  reported). Source: eq. 8, sigma' + D sigma = -Q M^-1 (F_eq(k) - F_eq(k-1)) ~ -T w, puts the
  steady layer at |sigma| ~ T w / D and the tracking error at |sigma| / C. With the paper's
  C = 100, D = 250, T = 1e-4 s and the rate w of the equivalent control on the Sec. 3.2 plant
  (|F_dis'| <= 15 (4 pi + 12 pi) = 754 N/s and |K_t'| u_eq up to ~1400 N/s on m = 0.1 kg: w ~
  1e4 m/s^3 typical, 2.2e4 at most) this is e ~ 0.04 mm (0.09 mm at most). Margin: 5x the
  typical estimate, for the contact transitions the estimate leaves out. Measured: the shipped
  ``smc`` 0.045, 0.045, 0.14 mm (the 12 N run is limited by its force-loop transitions);
  the gain cut to a tenth 0.38-0.40 mm, the paper's constants 0.22-0.51 mm, the relay 0.23 mm.
* force held at the limit, not above it: ``force_exceed_rms`` <= :data:`FIG3_EXCEED_RMS` =
  5 % of F0 (2 N at 40 N, 0.6 N at 12 N). Source: the limit's own modulation, 0.25 F0; the
  force follows it only if the exceedance is well inside it; we take a fifth. Measured: 2.0 %
  and 2.5 % (margin 2x); the paper's constants 24 % and 92 %, the relay and the force loop off
  66 % and 390 %.
* smooth transition into force control: ``force_exceed_max`` <= :data:`FIG3_EXCEED_MAX` =
  25 % of F0, the contact-onset overshoot within the limit's modulation. Measured: 16 % and
  8 % (margin 1.5x); the gain cut 19 % and 17 %; the paper's constants 62 % and 210 %.
* force held at the limit, not below it: ``force_deficit_rms`` <= :data:`FIG3_DEFICIT_RMS` =
  25 % of F0, a deficit below the force tracking would press with (capped at the limit and the
  actuator) within the limit's modulation. Looser than the exceedance because the metric's
  f_star = k_env (x_ref - x_env) leaves out the contact damping b (x' - x_e'): a mass that
  tracks x_ref perfectly while the reference leaves the obstacle (x' ~ -2 m/s) shows a deficit
  of ~10 N there, and the saturated actuator cannot always follow the obstacle. Measured: 8.9 %
  and 11 % (margin 2.3x); a controller that yields too much (``alpha`` = 1 under the limit) 50 %
  and 32 %; the paper's constants 14 % and 62 %.
* no chattering: ``u_hf`` (share of u's power above 50 Hz) <= :data:`FIG3_U_HF` = 0.1 on every
  run: every printed frequency of the plant is below 21 Hz (K_t(t) at 128 rad/s), and Sec. 2.3
  contrasts the discrete SMC with the chattering relay. Measured: at most 0.021 (margin 5x);
  the relay 0.76, eq. 6's full gain (lam = 1) with the shipped force loop 0.52.
* compliance yields: the compliant run's peak contact force below the stiff run's (88.6 N ->
  72.8 N). A controller without ``alpha`` (the relay) cannot yield and fails this check.

Does not hold (the margins above): the gain cut to a tenth (tracking), the force loop off
(``eta_F`` = 0: exceedance), the relay (tracking, exceedance, u_hf, no compliance), the
paper's constants (tracking, exceedance, and the deficit at 12 N), ``alpha`` = 1 (deficit,
tracking, u_hf).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from smc_gym.agents.claims.common import (
    FIG_SEED,
    _check,
    _ctrl_label,
    _overrides,
    _record,
    _time_limit,
)
from smc_gym.agents.core.rollout import Trajectory, run_episode
from smc_gym.config import ConfigError

#: Fig. 3 (Sec. 3.2): the tracking run (no force limit), the compliant run (alpha = 0.25, no
#: force limit) and the force limits F0 = 40 N and 12 N, on the paper's plant and sample time
#: (seed 0, as the demo): (key, scenario, controller overrides of the run, label)
FIG3_RUNS = (("paper", "paper", {}, "tracking, no force limit"),
             ("paper-alpha0.25", "paper", {"alpha": 0.25}, "compliance alpha = 0.25"),
             ("paper-limit40", "paper-limit40", {}, "force limit F0 = 40 N"),
             ("paper-limit12", "paper-limit12", {}, "force limit F0 = 12 N"))
#: Fig. 3 targets (module docstring, "Fig. 3"): track_rmse [m] on every run
FIG3_TRACK_RMSE = 2e-4
#: force_exceed_rms, force_exceed_max and force_deficit_rms as fractions of F0 (limit runs)
FIG3_EXCEED_RMS = 0.05
FIG3_EXCEED_MAX = 0.25
FIG3_DEFICIT_RMS = 0.25
#: u_hf, the share of u's power above 50 Hz, on every run (no chattering)
FIG3_U_HF = 0.1


def _fig3_run(controller: str, scenario: str, ctrl: Mapping[str, Any], seed: int = FIG_SEED,
              env: Mapping[str, Any] | None = None) -> Trajectory:
    return run_episode("contact", controller, scenario, seed, dict(env or {}) or None,
                       dict(ctrl))


def fig3(controller: str = "smc", controller_overrides: Mapping[str, Any] | None = None, *,
         time_limit: float | None = None, seed: int = FIG_SEED) -> dict[str, Any]:
    """Fig. 3 (Sec. 3.2): the controller tracks, yields under compliance, holds the force at
    the limit and passes between the tasks smoothly; ``holds`` only if every check passes.

    ``controller``: a contact controller of ``smc_gym.baselines.CONTROLLERS`` (default the shipped
    ``smc``); ``controller_overrides``: its fields (``--set controller.X=``); each run adds its
    own (``alpha = 0.25`` for the compliant one; a controller without ``alpha`` cannot yield,
    and that check fails). ``time_limit`` [s]: episode length (default the scenarios' 2 s).
    Targets and their source in the module docstring ("Fig. 3").
    """
    ov = _overrides(controller_overrides)
    env = _time_limit(time_limit)
    runs: dict[str, dict[str, Any]] = {}
    checks: list[dict[str, Any]] = []
    for key, scenario, run_ov, label in FIG3_RUNS:
        try:
            tr = _fig3_run(controller, scenario, {**ov, **run_ov}, seed, env)
        except ConfigError as exc:
            if not run_ov:
                raise
            runs[key] = {"label": label, "scenario": scenario, "controller_overrides":
                         {**ov, **run_ov}, "ran": False, "error": str(exc)}
            checks.append({"name": f"{key}: yields (compliance)", "value": None, "bound": None,
                           "unit": "", "ok": False, "why": str(exc)})
            continue
        m = tr.metrics()
        f0 = float(tr.meta["params"]["force_limit"])
        run = {"label": label, "scenario": scenario, "controller_overrides": {**ov, **run_ov},
               "ran": True, "failed": bool(m["failed"]), "failure": str(tr.meta["failure"]),
               "F0": f0, "f_env_peak": float(np.max(tr.signals["f_env"])),
               **{k: m[k] for k in ("track_rmse", "track_max", "force_exceed_rms",
                                    "force_exceed_max", "force_deficit_rms", "force_rms",
                                    "impact_peak", "u_tv", "u_hf", "sat_frac")}}
        runs[key] = run
        checks.append({"name": f"{key}: finished without failure", "value": None,
                       "bound": None, "unit": "", "ok": not run["failed"],
                       "why": run["failure"]})
        if not run_ov:  # compliance moves the mass off the reference by design
            checks.append(_check(f"{key}: track_rmse", m["track_rmse"], FIG3_TRACK_RMSE, "m"))
        checks.append(_check(f"{key}: u_hf", m["u_hf"], FIG3_U_HF))
        if f0 > 0:
            checks.append(_check(f"{key}: force_exceed_rms", m["force_exceed_rms"],
                                 FIG3_EXCEED_RMS * f0, "N"))
            checks.append(_check(f"{key}: force_exceed_max", m["force_exceed_max"],
                                 FIG3_EXCEED_MAX * f0, "N"))
            checks.append(_check(f"{key}: force_deficit_rms", m["force_deficit_rms"],
                                 FIG3_DEFICIT_RMS * f0, "N"))
    comp, stiff = runs["paper-alpha0.25"], runs["paper"]
    if comp["ran"]:
        checks.append({"name": "paper-alpha0.25: yields (peak f_env below the stiff run's)",
                       "value": comp["f_env_peak"], "bound": stiff["f_env_peak"], "unit": "N",
                       "ok": bool(not comp["failed"]
                                  and comp["f_env_peak"] < stiff["f_env_peak"])})
    failed = [c["name"] for c in checks if not c["ok"]]
    holds = not failed
    verdict = "holds" if holds else "does not hold"

    def mm(key: str) -> str:
        r = runs[key]
        return "n/a" if not r.get("ran") or r["track_rmse"] is None else \
            f"{1e3 * r['track_rmse']:.3g}"

    def pct(key: str, metric: str) -> str:
        r = runs[key]
        v = r.get(metric)
        return "n/a" if v is None else f"{100 * v / r['F0']:.2g} %"

    limits = [k for k in ("paper-limit40", "paper-limit12")]
    u_hf = max((r["u_hf"] for r in runs.values() if r.get("ran")), default=float("nan"))
    measured = (f"{verdict}: track_rmse {mm('paper')}, {mm('paper-limit40')}, "
                f"{mm('paper-limit12')} mm without limit, F0 = 40, 12 N (target "
                f"{1e3 * FIG3_TRACK_RMSE:g} mm; {mm('paper-alpha0.25')} mm with compliance, not "
                f"judged); of F0 = 40 and 12 N: force above the "
                f"limit RMS {pct(limits[0], 'force_exceed_rms')}, "
                f"{pct(limits[1], 'force_exceed_rms')} (target {100 * FIG3_EXCEED_RMS:g} %), "
                f"max {pct(limits[0], 'force_exceed_max')}, {pct(limits[1], 'force_exceed_max')}"
                f" (target {100 * FIG3_EXCEED_MAX:g} %), deficit RMS "
                f"{pct(limits[0], 'force_deficit_rms')}, {pct(limits[1], 'force_deficit_rms')} "
                f"(target {100 * FIG3_DEFICIT_RMS:g} %); u_hf max {u_hf:.2g} (target "
                f"{FIG3_U_HF:g}); peak contact force {stiff['f_env_peak']:.3g} N without and "
                + (f"{comp['f_env_peak']:.3g} N with compliance alpha = 0.25" if comp["ran"]
                   else "no compliance run (the controller has no alpha)")
                + (f"; fails: {', '.join(failed)}" if failed else ""))
    label = _ctrl_label(controller, ov)
    return {"claim": "The SMC with the force loop tracks the position reference, yields under "
                     "compliance and keeps the contact force at the limit F0 = 40 and 12 N "
                     "against a moving obstacle, with smooth transitions between the tasks.",
            "where": "Sec. 3.2, Fig. 3", "measured": measured, "holds": bool(holds),
            "verdict": verdict,
            "conditions": f"{label}, seed {seed}, T = 1e-4 s, "
                          f"{'2 s' if not env else format(env['time_limit'], 'g') + ' s'};"
                          f" targets from Sec. 3.2 and eq. 8 (agents/claims/fig3.py)",
            **_record(controller, ov, seed, env, checks, failed, runs),
            "plots": {f"fig3_{k}.png": f"fig3:{k}" for k in runs if runs[k]["ran"]}}


def _plot_fig3(result: dict[str, Any], path: str | Path, key: str) -> None:
    from smc_gym.agents.core.plots import save_plot

    r = result["runs"][key]
    save_plot(_fig3_run(result.get("controller", "smc"), r["scenario"],
                        r["controller_overrides"], result.get("seed", FIG_SEED),
                        result.get("env_overrides")), Path(path))
