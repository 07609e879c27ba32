"""The paper's Fig. 7 as a claim (the keys of its result, the arguments
every claim takes and the notation: :mod:`smc_gym.agents.claims.paper`).

4. Fig. 7: transparency of the bilateral system (Sec. 3.4)
----------------------------------------------------------
What the paper shows: positions of master and slave (a) and their forces (b) in contact with a
soft (sponge) and a hard (steel rod) environment; the text: the controller "is capable of
handling both" and "guaranties the functional relation between master and slave system
(equality of positions and forces)". The figure is not in the text we have, and the paper
gives no controller constants for it, so the targets are a reading of "equal" curves. Runs
(:data:`FIG7_RUNS`, seed 0, the scenarios' 3.6 s): ``sponge`` and ``steel``. Checks, on the
metrics of ``smc_gym.metrics.bilateral_metrics`` over fixed scales of the scenario (the ones
the metrics' own normalisation is moving to), computed here from its parameters: the
commanded travel x_hold = alpha x_w + op_depth (60 mm on both) and the nominal operator force
k_h |op_depth| (10 N on both):

* both runs finish without failure ("capable of handling both");
* positions equal: ``pos_rmse`` = RMS(x_m - alpha x_s) <= :data:`FIG7_POS` = 0.25 % of the
  travel (0.15 mm). Reading: two curves on an axis spanning the travel look like one when they
  differ by less than a line width, about 0.5 % of the span; the RMS gap at half of that.
  Measured: the shipped ``smc`` 0.047 % and 0.071 % (margin 3.5x); ``force-reflect`` (slave PD
  on the master) 0.32 % and 0.49 %, the SMC with both gains cut to a tenth (``lam_x`` =
  ``lam_F`` = 0.05) 0.49 % and 0.73 %.
* forces equal: ``force_rmse`` = RMS(f_h - beta f_e) over contact <= :data:`FIG7_FORCE` = 5 %
  of the nominal operator force (0.5 N). Reading: a force difference the operator cannot tell
  apart (force discrimination thresholds of the hand are commonly put at 5-10 %), the impact
  transients of the hard wall included (``impact_force_err`` is reported beside it). Measured:
  the shipped ``smc`` 1.4 % and 3.2 % (margin 1.6x, set by steel's impact); ``dob`` 4.9 % and
  8.7 %, the force gain cut to a tenth (``lam_F`` = 0.05) 3.8 % and 7.1 %, ``smc-sponge`` on
  steel 250 % (it chatters).

The fixed scales make the targets independent of the pending change of ``pos_nrmse`` and
``force_nrmse`` (today over RMS(x_m) and RMS(beta f_e) in contact); both are reported. With the
force error over all samples instead of the contact ones (the announced ``force_nrmse``) the
verdicts are the same: the shipped SMC 1.5 % and 2.4 %, ``dob`` 6.3 % and the force gain cut
5.8 % on steel.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from smc_gym.agents.claims.common import (
    FIG_SEED,
    _check,
    _ctrl_label,
    _overrides,
    _record,
    _time_limit,
)
from smc_gym.agents.core.rollout import run_episode

#: Fig. 7 (Sec. 3.4): contact with a soft (sponge) and a hard (steel rod) environment
FIG7_RUNS = (("sponge", "soft environment (sponge)"), ("steel", "hard environment (steel rod)"))
#: Fig. 7 targets (module docstring, "Fig. 7"): pos_rmse over the commanded travel
#: x_hold = alpha x_w + op_depth, force_rmse over the nominal operator force k_h |op_depth|
FIG7_POS = 0.0025
FIG7_FORCE = 0.05


def _fig7_scales(params: Mapping[str, Any]) -> tuple[float, float]:
    """The fixed scales of a bilateral scenario, those the metrics divide by
    (:func:`smc_gym.bilateral.params.normalisers`): the operator's commanded travel |alpha x_w
    + op_depth| [m] and the nominal operator force k_h |op_depth| [N]."""
    from smc_gym.bilateral.params import normalisers

    return normalisers(params["alpha"], params["x_w"], params["op_depth"], params["k_h"])


def fig7(controller: str = "smc", controller_overrides: Mapping[str, Any] | None = None, *,
         time_limit: float | None = None, seed: int = FIG_SEED) -> dict[str, Any]:
    """Fig. 7 (Sec. 3.4): positions and forces of master and slave equal on the soft and on the
    hard environment; ``holds`` only if both runs finish and both transparency targets pass.

    ``controller``: a bilateral controller of ``smc_gym.baselines.CONTROLLERS`` (default the shipped
    ``smc``); ``controller_overrides``: its fields; ``time_limit`` [s]: episode length (default
    the scenarios' 3.6 s). Targets and their source in the module docstring ("Fig. 7").
    """
    ov = _overrides(controller_overrides)
    env = _time_limit(time_limit)
    runs: dict[str, dict[str, Any]] = {}
    checks: list[dict[str, Any]] = []
    for scenario, label in FIG7_RUNS:
        tr = run_episode("bilateral", controller, scenario, seed, dict(env) or None, dict(ov))
        m = tr.metrics()
        x_hold, f_nom = _fig7_scales(tr.meta["params"])
        run = {"label": label, "failed": bool(m["failed"]), "failure": str(tr.meta["failure"]),
               "x_hold": x_hold, "f_nom": f_nom,
               **{k: m[k] for k in ("pos_rmse", "force_rmse", "pos_nrmse", "force_nrmse",
                                    "impact_force_err", "free_force_rms", "passivity_min",
                                    "contact_frac")}}
        runs[scenario] = run
        checks.append({"name": f"{scenario}: finished without failure", "value": None,
                       "bound": None, "unit": "", "ok": not run["failed"],
                       "why": run["failure"]})
        checks.append(_check(f"{scenario}: pos_rmse", m["pos_rmse"], FIG7_POS * x_hold, "m"))
        checks.append(_check(f"{scenario}: force_rmse", m["force_rmse"], FIG7_FORCE * f_nom,
                             "N"))
    failed = [c["name"] for c in checks if not c["ok"]]
    holds = not failed
    verdict = "holds" if holds else "does not hold"

    def frac(r: Mapping[str, Any], key: str, scale: str, digits: int = 2) -> str:
        return "n/a" if r[key] is None else f"{100 * r[key] / r[scale]:.{digits}g} %"

    measured = (f"{verdict}: " + "; ".join(
        f"{r['label']}: pos_rmse {1e3 * r['pos_rmse']:.2g} mm = {frac(r, 'pos_rmse', 'x_hold')}"
        f" of the travel {1e3 * r['x_hold']:g} mm, force_rmse "
        + ("n/a (no contact)" if r["force_rmse"] is None else f"{r['force_rmse']:.2g} N")
        + f" = {frac(r, 'force_rmse', 'f_nom')} of {r['f_nom']:g} N"
        for r in runs.values())
        + f" (targets {100 * FIG7_POS:g} % and {100 * FIG7_FORCE:g} %)"
        + (f"; fails: {', '.join(failed)}" if failed else ""))
    label = _ctrl_label(controller, ov)
    return {"claim": "The bilateral SMC keeps master and slave positions and forces equal "
                     "(x_m = alpha x_s, f_h = beta f_e) in contact with a soft and with a hard "
                     "environment.",
            "where": "Sec. 3.4, Fig. 7", "measured": measured, "holds": bool(holds),
            "verdict": verdict,
            "conditions": f"{label}, seed {seed}, control_dt = 1 ms; pos_rmse over the "
                          f"commanded travel alpha x_w + op_depth, force_rmse over k_h "
                          f"|op_depth| (agents/claims/fig7.py)",
            **_record(controller, ov, seed, env, checks, failed, runs),
            "plots": {f"fig7_{k}.png": f"fig7:{k}" for k in runs}}


def _plot_fig7(result: dict[str, Any], path: str | Path, key: str) -> None:
    from smc_gym.agents.core.plots import save_plot

    save_plot(run_episode("bilateral", result.get("controller", "smc"), key,
                          result.get("seed", FIG_SEED), result.get("env_overrides") or None,
                          result.get("controller_overrides") or None), Path(path))
