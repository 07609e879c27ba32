"""The paper's claim of Sec. 2.3 as a measurement (the keys of its result, the arguments
every claim takes and the notation: :mod:`smc_gym.agents.claims.paper`).

1. Boundary layer against the sample time (Sec. 2.3, last paragraph; Sec. 1 and Sec. 4)
---------------------------------------------------------------------------------------
The paper: the discrete-time SMC keeps the motion within an ``o(T^2)`` boundary layer of the
manifold, the relay implementation chatters in an ``o(T)`` one, from ``sigma(kT + tau) -
sigma(kT) = -int_kT^{kT+tau} Psi dt + o(T^2)``: a statement about the motion *between* the
samples, 0 <= tau <= T. We read the little-o as "of the order of" (big-O), the usual meaning in
this literature, and the layer as max |sigma(t)| over continuous time once sliding is reached.

Measurement (:func:`boundary_layer`): free motion on the ``paper`` scenario with the obstacle
off (no contact, so no force loop: theta = 0), friction off, sensor noise and delay pinned to 0
(``noise_x = noise_v = noise_f = 0``, ``delay_steps = 0``; noise would set a T-independent
floor). Friction is off because the claim is made "for systems with smooth disturbances"
(Sec. 1) and the Karnopp/Stribeck friction of Sec. 3.2 jumps with sign(v) at every velocity
reversal. The smooth disturbances stay on: F_dis and the time variation of m and K_t (Sec.
3.2), which the equivalent control has to follow. The reference is the paper's x_ref = 0.35
sin(2 pi t).

Between the samples. The env reports its true signals once per step; its substeps at
``sim_dt`` are internal. So for each T the env steps at ``T / BL_FINE`` (``BL_FINE`` = 5) with
``sim_dt = T / 10`` as in a run at ``control_dt = T`` (two substeps per env step), and the
controller, built with ``control_dt = T``, acts at every fifth step and its output is held in
between: the zero-order hold the env applies over its substeps, so the physics is the same
(positions agree with a run at ``control_dt = T`` to 4e-15 m). The true sigma = C (x_ref - x)
+ (v_ref - v) is computed from the true state and the reference of every step (free motion:
theta = 0 and f_env = 0, so this is the controller's own sliding function; at the sample
instants it agrees with the controller's ``sigma`` diagnostic, which reads the float32
observation, to 5e-6 m/s, recorded as ``sigma_mismatch``). No physics is re-implemented and
none changed. The statistic is max |sigma(t)| over t in :data:`BL_WINDOW` = [0.25, 0.75] s at
all these points (``max_abs_sigma``; at the sample instants alone ``max_abs_sigma_samples``):
the reaching phase ends before 0.05 s in every run, and the window holds one full 0.5 s period
of F_dis (2 Hz and 6 Hz). The slope of log max|sigma| against log T is a least-squares fit
(``scipy.stats.linregress``). Finding: between the samples the layer is no thicker than at the
samples (``between_over_samples`` = 1.000 for every series): with u held, sigma is smooth
between two samples and its extremes fall on the sample instants, where u changes; the
curvature in between is O(T^2) w, far below every layer measured here.

Which gains are held fixed decides the order, so the checked controller is swept as given
(``checked``; eta = lam m0 / (T kt0) follows T where it is derived from ``lam``, as in the
shipped ``smc``), and, if it has a D, with ``D = D_T / T`` (``checked-DT``, D_T = 0.3,
:data:`BL_D_T`: Psi contracts sigma by a fixed fraction per sample), beside ``relay`` (``u = U
sign(sigma)``, U = 100 = u_max of Sec. 3.2, with the checked controller's C so the sigmas are
comparable) and the contrasts of ``contrast`` (default ``smc-paper``, the constants of Sec. 3.2
as printed: eta = 120, D = 250, C = 100, all fixed; reported, not judged).

What to expect. Over one interval ``sigma(k+1) - sigma(k) = T (h - g u(k)) + O(T^2)`` with
g = K_t/m and h the rest of sigma'. Differencing and inserting the increment law gives
``sigma(k+1) = (2 - lam'(1 + D T)) sigma(k) - (1 - lam') sigma(k-1) + T^2 w`` with lam' =
lam (g/g0) and w = d(g u_eq)/dt, the rate of change of the equivalent control: the one-step-old
F_eq(k-1) of eq. 6 leaves the O(T^2) error per sample that the paper's argument names. In
steady state these errors accumulate over the 1/(D T) samples Psi needs to remove them:
``sigma ~ T^2 w / (lam' D T) = T w / (lam' D)``. So

* D T fixed (D = 1/T with lam = 1 is the one-step law): sigma = O(T^2);
* D fixed, eta ~ 1/T (the shipped ``smc``): sigma = O(T), about ten times below the relay;
* eta and D fixed (``smc-paper``): sigma = w / (eta g0 D), independent of T (a continuous PI);
  with D = D_T / T but eta fixed, lam' ~ T and sigma = O(T) again;
* relay: sigma moves by T (g U +- h) per sample and changes sign every few samples: O(T).

Verdict. A series shows an order if its slope is within :data:`SLOPE_TOL_SMC` = 0.3 of 2
(:data:`SLOPE_TOL_RELAY` = 0.2 of 1 for the relay; see there for the margins), its log-log fit
has r >= :data:`BL_R_MIN` = 0.99 (a layer that leaves sliding at the longer T, as with a gain
cut to a tenth, is no power law) and, for the SMC, its layer is below the relay's at every T
(the contrast the paper draws). ``verdict`` is "holds" if ``checked`` shows O(T^2) and the
relay O(T); "holds only if D ∝ 1/T" if only ``checked-DT`` does; "does not hold" otherwise.
``holds`` is True only for "holds": the paper states no condition on D, and its own example
keeps D and eta fixed. Measured on the default sweep (T = 5e-5..1e-3 s): the shipped ``smc``
1.06 as given, 2.04 with D = 0.3/T, relay 0.97, ``smc-paper`` -0.01 (0.99 with D = 0.3/T): the
shipped SMC "holds only if D ∝ 1/T"; the relay (0.98), the paper's constants and the gain cut
to a tenth (``lam`` = 0.03: its layer leaves sliding at T >= 5e-4 s and is above the relay's
at every T) "do not hold".
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import scipy.stats

from smc_gym.agents.claims.common import (
    BL_SUBSTEPS,
    SCENARIO,
    TASK,
    _contact_params,
    _ctrl_label,
    _save,
)
from smc_gym.baselines import make_controller
from smc_gym.tasks import TASK_SPECS

#: Sample times T [s] of the default sweep: 1.3 decades around the paper's 1e-4 s (Sec. 3.2).
BL_T_VALUES: tuple[float, ...] = (5e-5, 1e-4, 2e-4, 5e-4, 1e-3)
#: Steady-state window [s] of max |sigma|: after the reaching phase (< 0.05 s), one period of
#: F_dis (Sec. 3.2: 15 (1 + cos 4 pi t + sin 12 pi t), period 0.5 s).
BL_WINDOW: tuple[float, float] = (0.25, 0.75)
#: D T of the series with D = D_T / T: Psi removes this fraction of sigma per sample.
BL_D_T = 0.3
#: points per sample interval at which sigma is read (every BL_SUBSTEPS / BL_FINE substeps;
#: T / BL_FINE = 1e-5 s at the shortest T, the env's shortest step)
BL_FINE = 5
#: controllers swept as shipped beside the checked one, reported and not judged
BL_CONTRAST: tuple[str, ...] = ("smc-paper",)
#: Orders the paper gives (Sec. 2.3): discrete-time SMC O(T^2), relay O(T).
PAPER_ORDER_SMC = 2.0
PAPER_ORDER_RELAY = 1.0
#: Accepted distance of a fitted slope from the paper's order. The relay's discrete limit
#: cycle changes pattern with T (it turns every 1-3 samples), which moves max|sigma| by up to
#: a factor 2 between neighbouring T; over 1.3 decades that tilts the slope by up to ~0.2. The
#: D ∝ 1/T layer is a smooth forced response, T^2 w / (lam' D T) to leading order; the next
#: terms are smaller by about T times the fastest disturbance frequency (128 rad/s: 0.13 at
#: T = 1 ms) and tilt the slope by less than 0.1: 0.3 leaves room for other sweeps.
SLOPE_TOL_RELAY = 0.2
SLOPE_TOL_SMC = 0.3
#: Least correlation of the log-log fit for a slope to count as an order: a layer that grows
#: out of sliding at the longer T (a gain too small to hold sigma) is no power law.
BL_R_MIN = 0.99
#: Relay amplitude [unit]: the actuator limit of Sec. 3.2 (-100 < u < 100).
RELAY_U = 100.0

#: The free-motion plant of the boundary-layer sweep (module docstring).
BL_ENV: dict[str, Any] = {"obstacle": False, "friction": False, "noise_x": 0.0, "noise_v": 0.0,
                          "noise_f": 0.0, "delay_steps": 0}


#: Overrides of a checked controller: its fields, or a function of the sample time T [s] that
#: returns them (``lambda T: {"D": 0.3 / T}``)
Overrides = Mapping[str, Any] | Callable[[float], Mapping[str, Any]] | None


def _ov_of_T(ov: Overrides) -> Callable[[float], dict[str, Any]]:
    if ov is None:
        return lambda T: {}
    if isinstance(ov, Mapping):
        fixed = dict(ov)
        return lambda T: dict(fixed)
    if callable(ov):
        def of_T(T: float) -> dict[str, Any]:
            out = ov(T)
            if not isinstance(out, Mapping):
                raise ValueError(f"controller_overrides(T) must return a mapping of controller "
                                 f"fields, got {out!r} for T = {T:g} s")
            return dict(out)
        return of_T
    raise ValueError(f"controller_overrides must be a mapping of controller fields or a "
                     f"function of T returning one, got {ov!r}")


@functools.lru_cache(maxsize=512)
def _layer_run(controller: str, ov_items: tuple[tuple[str, Any], ...], T: float, t0: float,
               t1: float, seed: int, n_fine: int) -> tuple[float | None, float | None, float,
                                                          str]:
    """One free-motion run of the sweep, the controller sampling at T with its output held.

    The env steps at ``T / n_fine`` (``sim_dt = T / BL_SUBSTEPS`` as in a run at T, so the
    physics is the same substeps to rounding) and the controller acts at every ``n_fine``-th
    step; the true sigma = C (x_ref - x) + (v_ref - v) is read from the signals of every step.
    Returns (max |sigma| over t in [t0, t1] at every point, the same at the sample instants
    kT only, max |sigma_controller(k) - sigma(kT)| over the run, failure).
    """
    ov = dict(ov_items)
    n_steps = math.ceil(t1 / T - 1e-9) + 1
    spec = TASK_SPECS[TASK]
    env = gym.make(spec.env_id, scenario=SCENARIO, **BL_ENV, control_dt=T / n_fine,
                   sim_dt=T / BL_SUBSTEPS, time_limit=n_steps * T)
    nominal = dataclasses.replace(env.unwrapped.nominal, control_dt=T)
    ctrl = make_controller(TASK, controller, nominal, 1, **ov)
    C = float(ctrl.params.C)
    obs, info = env.reset(seed=seed)
    ctrl.reset()
    keys = ("t", "x", "v", "x_ref", "v_ref")
    rec = np.full((n_steps * n_fine + 1, len(keys)), np.nan)
    rec[0] = [info[k] for k in keys]
    sig_ctrl = np.full(n_steps, np.nan)
    failure, j, done = "", 0, False
    for k in range(n_steps):
        action = ctrl.act(obs[None, :])[0].astype(np.float32)
        sig_ctrl[k] = ctrl.diagnostics()["sigma"][0]
        for _ in range(n_fine):
            obs, _, terminated, truncated, info = env.step(action)
            j += 1
            rec[j] = [info[key] for key in keys]
            if terminated or truncated:
                failure, done = str(env.unwrapped.failures[int(info["failure"])]), True
                break
        if done:
            break
    env.close()
    rec = rec[:j + 1]
    t = rec[:, 0]
    sigma = C * (rec[:, 3] - rec[:, 1]) + (rec[:, 4] - rec[:, 2])
    k_done = min(n_steps, j // n_fine + 1)
    mismatch = float(np.nanmax(np.abs(sig_ctrl[:k_done] - sigma[::n_fine][:k_done])))
    win = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    at_samples = win & (np.arange(t.size) % n_fine == 0)
    if failure or not win.any() or not np.isfinite(sigma[win]).all():
        return None, None, mismatch, failure
    return (float(np.max(np.abs(sigma[win]))), float(np.max(np.abs(sigma[at_samples]))),
            mismatch, failure)


def _check_T_values(T_values: Sequence[float], window: tuple[float, float]) -> list[float]:
    try:
        Ts = [float(T) for T in T_values]
    except (TypeError, ValueError):
        raise ValueError(f"T_values must be a sequence of numbers, got {T_values!r}") from None
    if len(Ts) < 4:
        raise ValueError(f"T_values needs at least 4 sample times for a slope fit, got {len(Ts)}")
    bad = [T for T in Ts if not (math.isfinite(T) and T > 0)]
    if bad:
        raise ValueError(f"sample times must be finite and > 0 s, got {bad[0]!r}")
    if len(set(Ts)) != len(Ts):
        raise ValueError(f"sample times must be distinct, got {sorted(Ts)}")
    t0, t1 = (float(w) for w in window)
    if not (math.isfinite(t0) and math.isfinite(t1) and 0 <= t0 < t1):
        raise ValueError(f"window must be (start, end) with 0 <= start < end [s], got {window!r}")
    too_long = [T for T in Ts if T > (t1 - t0) / 10]
    if too_long:
        raise ValueError(f"sample time {too_long[0]:g} s leaves fewer than 10 samples in the "
                         f"window {t0:g}..{t1:g} s")
    return sorted(Ts)


def _fit(Ts: list[float], ys: list[float | None]) -> dict[str, float | None]:
    pts = [(T, y) for T, y in zip(Ts, ys) if y is not None and y > 0]
    if len(pts) < 2:
        return {"slope": None, "slope_stderr": None, "intercept": None, "r": None}
    fit = scipy.stats.linregress(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]))
    stderr = float(fit.stderr) if len(pts) > 2 else None
    return {"slope": float(fit.slope), "slope_stderr": stderr, "intercept": float(fit.intercept),
            "r": float(fit.rvalue)}


def _layer_series(label: str, controller: str, ov_of_T: Callable[[float], dict[str, Any]],
                  Ts: list[float], window: tuple[float, float], seed: int, n_fine: int,
                  order: float, judged: bool) -> dict[str, Any]:
    t0, t1 = window
    between: list[float | None] = []
    samples: list[float | None] = []
    mismatch: list[float] = []
    failures: list[str] = []
    overrides: list[dict[str, Any]] = []
    for T in Ts:
        ov = ov_of_T(T)
        b, s, mis, fail = _layer_run(controller, tuple(sorted(ov.items())), T, t0, t1, seed,
                                     n_fine)
        between.append(b)
        samples.append(s)
        mismatch.append(mis)
        failures.append(fail)
        overrides.append({k: float(v) if isinstance(v, int | float) and not isinstance(v, bool)
                          else v for k, v in ov.items()})
    fit = _fit(Ts, between)
    tol = SLOPE_TOL_RELAY if order == PAPER_ORDER_RELAY else SLOPE_TOL_SMC
    matches = (fit["slope"] is not None and None not in between
               and abs(fit["slope"] - order) <= tol and fit["r"] >= BL_R_MIN)
    return {"label": label, "controller": controller, "controller_overrides": overrides,
            "judged": judged, "max_abs_sigma": between, "max_abs_sigma_samples": samples,
            "sigma_mismatch": mismatch, "failure": failures, **fit,
            "slope_samples": _fit(Ts, samples)["slope"], "paper_order": order,
            "slope_tol": tol, "matches_paper": bool(matches)}


def _why(sr: Mapping[str, Any], Ts: list[float]) -> str:
    """Why a series of the sweep does not show its order: slope, fit, failures, relay."""
    out = []
    if None in sr["max_abs_sigma"]:
        out.append("failed at T = " + ", ".join(
            f"{T:g} s" for T, y in zip(Ts, sr["max_abs_sigma"]) if y is None))
    if sr["slope"] is not None:
        out.append(f"slope {sr['slope']:.2f}")
        if abs(sr["slope"] - sr["paper_order"]) <= sr["slope_tol"] and sr["r"] < BL_R_MIN:
            out.append(f"log-log fit r = {sr['r']:.3f} < {BL_R_MIN:g}: no power law")
    if sr.get("below_relay") is False and sr["controller"] != "relay":
        above = [f"{T:g}" for T, y, r in zip(Ts, sr["max_abs_sigma"], sr.get("_relay", []))
                 if y is not None and r is not None and y >= r]
        out.append("not below the relay's layer" + (f" at T = {', '.join(above)} s"
                                                    if above else ""))
    return ", ".join(out) or "no fit"


def boundary_layer(controller: str = "smc", controller_overrides: Overrides = None, *,
                   T_values: Sequence[float] = BL_T_VALUES,
                   window: tuple[float, float] = BL_WINDOW, D_T: float = BL_D_T,
                   contrast: Sequence[str] = BL_CONTRAST, n_fine: int = BL_FINE,
                   seed: int = 0) -> dict[str, Any]:
    """Claim 1 (Sec. 2.3): max |sigma(t)| in steady state, between the samples too, against
    the sample time T, for ``controller`` and for the relay.

    ``controller``: a contact controller with a sliding function (``smc``, ``smc-paper``,
    ``relay``, ...; default the shipped ``smc``); ``controller_overrides``: its fields, or a
    function of T returning them; ``T_values`` [s]: at least 4 distinct positive sample times;
    ``window`` [s]: the steady-state window of t; ``D_T``: D T of the series with D = D_T / T;
    ``contrast``: controllers swept as given and reported, not judged; ``n_fine``: points per
    sample interval at which sigma is read (a divisor of ``BL_SUBSTEPS``; T / n_fine >= 1e-5 s,
    the env's shortest step); ``seed``: the episode seed (the settings are deterministic).

    ``verdict``: "holds" if the controller's layer is O(T^2) and the relay's O(T); "holds only
    if D ∝ 1/T" if it is O(T^2) only with D = D_T / T; else "does not hold". ``holds`` is
    ``verdict == "holds"``. A failed episode gives ``None`` in ``max_abs_sigma`` and its reason
    in ``failure``; that series then matches no order. See the module docstring.
    """
    Ts = _check_T_values(T_values, window)
    if not (math.isfinite(D_T) and 0 < D_T < 2):
        raise ValueError(f"D_T must be in (0, 2) (the discrete loop's stable range), got {D_T!r}")
    if not isinstance(n_fine, int) or isinstance(n_fine, bool) or n_fine < 1 \
            or BL_SUBSTEPS % n_fine:
        raise ValueError(f"n_fine must be a divisor of BL_SUBSTEPS = {BL_SUBSTEPS}, got "
                         f"{n_fine!r}")
    if isinstance(contrast, str):
        raise ValueError(f"contrast must be a sequence of controller names, got {contrast!r}")
    t0, t1 = float(window[0]), float(window[1])
    ov_of_T = _ov_of_T(controller_overrides)
    params = _contact_params(controller, ov_of_T(Ts[0]))
    for name in contrast:
        _contact_params(name, {})
    if not hasattr(params, "C"):
        raise ValueError(f"controller {controller!r} has no sliding function (no field C); "
                         f"the boundary layer is measured on sigma = C (x_ref - x) + (v_ref - v)")
    C = float(params.C)
    label = _ctrl_label(controller, {} if callable(controller_overrides) else ov_of_T(Ts[0]))
    if callable(controller_overrides) and not isinstance(controller_overrides, Mapping):
        label += " (overrides as a function of T)"
    series: dict[str, dict[str, Any]] = {}
    series["checked"] = _layer_series(label, controller, ov_of_T, Ts, (t0, t1), seed, n_fine,
                                      PAPER_ORDER_SMC, True)
    has_D = hasattr(params, "D")
    if has_D:
        series["checked-DT"] = _layer_series(
            f"{label}, D = {D_T:g} / T", controller, lambda T: {**ov_of_T(T), "D": D_T / T},
            Ts, (t0, t1), seed, n_fine, PAPER_ORDER_SMC, True)
    series["relay"] = _layer_series(
        f"relay, U = {RELAY_U:g}, C = {C:g}", "relay", lambda T: {"C": C, "U": RELAY_U}, Ts,
        (t0, t1), seed, n_fine, PAPER_ORDER_RELAY, True)
    for name in contrast:
        if name != controller and name not in series:
            series[name] = _layer_series(f"{name} as shipped (contrast)", name, lambda T: {},
                                         Ts, (t0, t1), seed, n_fine, PAPER_ORDER_SMC, False)
    relay = series["relay"]["max_abs_sigma"]
    for sr in series.values():
        if sr is not series["relay"]:
            ys = sr["max_abs_sigma"]
            sr["below_relay"] = bool(None not in ys and None not in relay
                                     and all(y < r for y, r in zip(ys, relay)))
            sr["_relay"] = relay
            sr["meets_claim"] = bool(sr["matches_paper"] and sr["below_relay"])
            sr["between_over_samples"] = max(
                (b / s for b, s in zip(ys, sr["max_abs_sigma_samples"]) if b and s),
                default=None)
    relay_ok = series["relay"]["matches_paper"]
    if series["checked"]["meets_claim"] and relay_ok:
        verdict = "holds"
    elif has_D and series["checked-DT"]["meets_claim"] and relay_ok:
        verdict = "holds only if D ∝ 1/T"
    else:
        verdict = "does not hold"

    def sl(name: str, key: str = "slope") -> str:
        s = series[name][key]
        return "n/a" if s is None else f"{s:.2f}"

    names = [n for n in series if n not in ("checked", "checked-DT", "relay")]
    measured = (f"{verdict}: slope of log max|sigma(t)| over t in [{t0:g}, {t1:g}] s, between "
                f"the samples, against log T for T = {Ts[0]:g}..{Ts[-1]:g} s: {sl('checked')} "
                f"for {label}"
                + (f", {sl('checked-DT')} with D = {D_T:g}/T" if has_D else " (no D to scale)")
                + f", {sl('relay')} for the relay"
                + "".join(f", {sl(n)} for {n}" for n in names)
                + " (paper: 2 for the discrete SMC, 1 for the relay); at the sample instants "
                  "alone " + ", ".join(sl(n, "slope_samples") for n in series))
    if verdict == "holds only if D ∝ 1/T":
        conditions = (f"order T^2 only with D proportional to 1/T (D T = {D_T:g}); as given the "
                      f"layer is order T^{sl('checked')}")
    elif verdict == "holds":
        conditions = "order T^2 as given"
    else:
        conditions = (f"not order T^2 as given ({_why(series['checked'], Ts)})"
                      + (f" nor with D = {D_T:g}/T ({_why(series['checked-DT'], Ts)})"
                         if has_D else "")
                      + ("" if relay_ok else f"; the relay is not order T "
                         f"({_why(series['relay'], Ts)})"))
    conditions += (f"; free motion, sigma from the true state at {n_fine} points per sample "
                   f"interval, seed {seed}")
    for sr in series.values():
        sr.pop("_relay", None)
    return {
        "claim": "The discrete-time SMC of eq. 6 keeps the sliding variable in a boundary layer "
                 "of order T^2 in the sample time T, while the relay implementation chatters "
                 "in a layer of order T.",
        "where": "Sec. 2.3, last paragraph (after eq. 8); also Sec. 1 and Sec. 4",
        "measured": measured,
        "holds": verdict == "holds",
        "verdict": verdict,
        "conditions": conditions,
        "controller": controller,
        "T": Ts,
        "window": [t0, t1],
        "D_T": float(D_T),
        "n_fine": n_fine,
        "scenario": SCENARIO,
        "seed": int(seed),
        "env_overrides": dict(BL_ENV),
        "sim_dt_per_T": 1.0 / BL_SUBSTEPS,
        "plots": {"sec2.3_boundary_layer.png": "sec2.3"},
        "series": series,
    }


def plot_boundary_layer(result: dict[str, Any], path: str | Path) -> None:
    """Log-log max |sigma| (between the samples) against T for every series of
    :func:`boundary_layer`, with reference lines of slope 1 and 2 through the relay's and the
    D ∝ 1/T series' first points."""
    from matplotlib.figure import Figure

    Ts = np.asarray(result["T"])
    fig = Figure(figsize=(7, 5), constrained_layout=True)
    ax = fig.add_subplot()
    styles = {"checked": ("s-", "tab:green"), "checked-DT": ("o-", "tab:blue"),
              "relay": ("D-", "tab:red"), "smc-paper": ("^-", "tab:purple")}
    for name, s in result["series"].items():
        pts = [(T, y) for T, y in zip(Ts, s["max_abs_sigma"]) if y is not None]
        if not pts:
            continue
        fmt, color = styles.get(name, ("x-", "0.3"))
        slope = "n/a" if s["slope"] is None else f"{s['slope']:.2f}"
        ax.loglog(*zip(*pts), fmt, color=color, label=f"{s['label']}: slope {slope}")
    ref2 = "checked-DT" if "checked-DT" in result["series"] else "checked"
    for name, order, ls in (("relay", 1, "--"), (ref2, 2, ":")):
        y = result["series"].get(name, {}).get("max_abs_sigma", [None])
        if y and y[0] is not None:
            ax.loglog(Ts, y[0] * (Ts / Ts[0]) ** order, ls, color="0.5", lw=1,
                      label=f"reference slope {order} (O(T^{order}))")
    w = result["window"]
    ax.set_xlabel("sample time T = control_dt [s]")
    ax.set_ylabel(f"max |sigma(t)| over t in [{w[0]:g}, {w[1]:g}] s [m/s]")
    ax.set_title(f"Boundary layer against T (paper Sec. 2.3), free motion: "
                 f"{result.get('verdict', result['holds'])}", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="best")
    _save(fig, path)
