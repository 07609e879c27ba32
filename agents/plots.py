"""Plots of recorded episodes (matplotlib, no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from agents.rollout import Trajectory, atomic_write_bytes  # noqa: E402


def _title(traj: Trajectory) -> str:
    m = traj.meta
    return f"{m['task']} / {m['scenario']} / {m['controller']} / seed {m['seed']}"


def plot_contact(traj: Trajectory) -> plt.Figure:
    """Position, reference and obstacle; force and force limit; control u (paper Fig. 3)."""
    s = traj.signals
    t = s["t"]
    fig, ax = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True, constrained_layout=True)
    ax[0].plot(t, s["x_ref"], "--", color="tab:green", label="x_ref")
    ax[0].plot(t, s["x"], color="tab:blue", label="x")
    ax[0].plot(t, s["x_env"], color="0.5", label="x_env (obstacle)")
    ax[0].set_ylabel("position [m]")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(t, s["f_env"], color="tab:red", label="f_env")
    if np.isfinite(s["f_ref"]).any():
        ax[1].plot(t, s["f_ref"], "--", color="k", label="f_ref (limit)")
    ax[1].set_ylabel("contact force [N]")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[2].plot(t, s["u"], color="tab:purple", lw=0.8, label="u")
    ax[2].set_ylabel("control u [unit]")
    ax[2].set_xlabel("time [s]")
    ax[0].set_title(_title(traj))
    for a in ax:
        a.grid(alpha=0.3)
    return fig


def plot_bilateral(traj: Trajectory) -> plt.Figure:
    """Master and slave positions; operator and environment forces; controls (paper Fig. 7)."""
    s = traj.signals
    p = traj.meta["params"]
    alpha, beta = p["alpha"], p["beta"]
    t = s["t"]
    fig, ax = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True, constrained_layout=True)
    ax[0].plot(t, s["x_d"] * 1e3, ":", color="tab:green", label="x_d (operator intent)")
    ax[0].plot(t, s["x_m"] * 1e3, color="tab:blue", label="x_m (master)")
    ax[0].plot(t, alpha * s["x_s"] * 1e3, "--", color="tab:orange",
               label=f"alpha x_s (slave, alpha={alpha:g})")
    if p.get("wall"):
        ax[0].axhline(alpha * p["x_w"] * 1e3, color="0.5", lw=0.8, label="alpha x_w (wall)")
    ax[0].set_ylabel("position [mm]")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(t, s["f_h"], color="tab:blue", label="f_h (operator on master)")
    ax[1].plot(t, beta * s["f_e"], "--", color="tab:red",
               label=f"beta f_e (slave on environment, beta={beta:g})")
    ax[1].set_ylabel("force [N]")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[2].plot(t, s["u_m"], color="tab:blue", lw=0.8, label="u_m")
    ax[2].plot(t, s["u_s"], color="tab:orange", lw=0.8, label="u_s")
    ax[2].set_ylabel("actuator force [N]")
    ax[2].set_xlabel("time [s]")
    ax[2].legend(loc="upper right", fontsize=8)
    ax[0].set_title(_title(traj))
    for a in ax:
        a.grid(alpha=0.3)
    return fig


PLOTTERS = {"contact": plot_contact, "bilateral": plot_bilateral}


def write_plot(traj: Trajectory, dest: str | Path, fmt: str = "png") -> None:
    """The task's plot of ``traj`` in format ``fmt`` (``png``, ``pdf``, ``svg``) at ``dest``."""
    fig = PLOTTERS[traj.meta["task"]](traj)
    try:
        fig.savefig(dest, dpi=110, format=fmt)
    finally:
        plt.close(fig)


def save_plot(traj: Trajectory, path: Path) -> None:
    """:func:`write_plot` to ``path``, atomically, in the format its suffix names."""
    fmt = Path(path).suffix.lower().lstrip(".") or "png"
    atomic_write_bytes(Path(path), lambda tmp: write_plot(traj, tmp, fmt))


# --- benchmark plots -----------------------------------------------------------------------------

def _save(fig: plt.Figure, path: Path) -> None:
    try:
        atomic_write_bytes(Path(path), lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    finally:
        plt.close(fig)


#: colour of a verdict in the score plots
VERDICT_COLORS = {"better": "tab:blue", "worse": "tab:red", "no difference": "0.45",
                  "n = 1": "tab:orange", "reference": "k"}


def plot_scores(rows: list[dict], task: str, path: Path) -> None:
    """Geometric-mean score with its 95 % interval per entry, one panel per suite (log axis;
    1 = SMC), coloured by verdict; an n = 1 cell is a hollow marker without interval."""
    rows = [r for r in rows if r["task"] == task and "score" in r]
    suites = list(dict.fromkeys(r["suite"] for r in rows))
    entries = list(dict.fromkeys(r["entry"] for r in rows))
    fig, axes = plt.subplots(1, len(suites), figsize=(3.2 * len(suites) + 1.5,
                                                       0.45 * len(entries) + 2.1),
                             sharey=True, squeeze=False, constrained_layout=True)
    for ax, suite in zip(axes[0], suites, strict=True):
        for y, e in enumerate(entries):
            r = next((r for r in rows if r["suite"] == suite and r["entry"] == e), None)
            if r is None:
                continue
            sc = r["score"]
            value, color = sc["score_geomean"], VERDICT_COLORS.get(sc["verdict"], "0.45")
            if sc.get("score_ci") is None or sc["verdict"] == "n = 1":
                ax.plot([value], [y], "o", mfc="none", color=color)
                continue
            lo, hi = sc["score_ci"]
            ax.errorbar([value], [y], xerr=[[value - lo], [hi - value]], fmt="o", color=color,
                        capsize=3)
        ax.axvline(1.0, color="k", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(suite, fontsize=10)
        ax.set_xlabel("geometric mean of cost_SMC / cost")
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_yticks(range(len(entries)), entries, fontsize=8)
    axes[0][0].invert_yaxis()
    fig.suptitle(f"{task}: score against the SMC, 95 % paired bootstrap CI\n(blue better, red "
                 f"worse, grey no difference, Holm over the table; hollow: n = 1, not tested)",
                 fontsize=10)
    _save(fig, path)


def plot_profiles(rows: list[dict], task: str, path: Path) -> None:
    """Performance profiles: fraction of episodes (all suites of the task) with score > tau."""
    rows = [r for r in rows if r["task"] == task and r.get("episode_scores")]
    entries = list(dict.fromkeys(r["entry"] for r in rows))
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    taus = np.logspace(-3, 1, 200)
    for e in entries:
        s = np.concatenate([r["episode_scores"] for r in rows if r["entry"] == e])
        ax.plot(taus, [(s > t).mean() for t in taus], label=f"{e} ({s.size} ep.)")
    ax.axvline(1.0, color="k", lw=0.8, ls="--")
    ax.set_xscale("log")
    ax.set_xlabel("tau (score = cost_SMC / cost)")
    ax.set_ylabel("fraction of episodes with score > tau")
    ax.set_title(f"{task}: performance profiles over all suites")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    _save(fig, path)


def plot_degradation(sweep: dict, path: Path) -> None:
    """Geometric-mean score with its 95 % interval as a band against one parameter, per entry;
    filled markers where the verdict is better or worse (Holm over the sweep), the training
    range shaded."""
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for c in sweep["curves"]:
        pts = [p for p in c["points"] if p.get("score_geomean") is not None]
        if not pts:
            continue
        x = np.array([float(p["value"]) for p in pts])
        y = np.array([p["score_geomean"] for p in pts])
        ci = [p.get("score_ci") or [np.nan, np.nan] for p in pts]
        lo, hi = np.array([b[0] for b in ci]), np.array([b[1] for b in ci])
        line, = ax.plot(x, y, "-", label=c["entry"])
        tested = np.array([p.get("verdict") in ("better", "worse") for p in pts])
        ax.plot(x[tested], y[tested], "o", color=line.get_color())
        ax.plot(x[~tested], y[~tested], "o", mfc="white", color=line.get_color())
        ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.15)
    if sweep.get("train_range"):
        ax.axvspan(*sweep["train_range"], color="0.85", alpha=0.5, label="training range")
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.set_yscale("log")
    values = [float(v) for v in sweep["values"]]
    if min(values) > 0 and max(values) >= 100 * min(values):  # e.g. stiffness over decades
        ax.set_xscale("log")
    ax.set_xlabel(sweep["field"])
    ax.set_ylabel("geometric mean of cost_SMC / cost")
    ax.set_title(f"{sweep['task']} {sweep['scenario']}: degradation in {sweep['field']} "
                 f"({sweep.get('episodes', '?')} episodes per point; 95 % CI band;\nfilled: "
                 f"better or worse, Holm over the sweep)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    _save(fig, path)


def plot_overlay(trajs: list[Trajectory], path: Path) -> None:
    """Two or more controllers on the same seed (paper Fig. 3 / Fig. 7 style)."""
    task = trajs[0].meta["task"]
    fig, ax = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True, constrained_layout=True)
    for k, tr in enumerate(trajs):
        s, lbl, ls = tr.signals, tr.meta["controller"], "-" if k == 0 else "--"
        t = s["t"]
        if task == "contact":
            if k == 0:
                ax[0].plot(t, s["x_ref"], ":", color="k", label="x_ref")
                ax[0].plot(t, s["x_env"], color="0.6", label="x_env (obstacle)")
                if np.isfinite(s["f_ref"]).any():
                    ax[1].plot(t, s["f_ref"], ":", color="k", label="f_ref (limit)")
            ax[0].plot(t, s["x"], ls, label=f"x ({lbl})")
            ax[1].plot(t, s["f_env"], ls, label=f"f_env ({lbl})")
            ax[2].plot(t, s["u"], ls, lw=0.8, label=f"u ({lbl})")
            units = ("position [m]", "contact force [N]", "control u [unit]")
        else:
            p = tr.meta["params"]
            ax[0].plot(t, s["x_m"] * 1e3, ls, label=f"x_m ({lbl})")
            ax[0].plot(t, p["alpha"] * s["x_s"] * 1e3, ls, lw=0.8, label=f"alpha x_s ({lbl})")
            ax[1].plot(t, s["f_h"], ls, label=f"f_h ({lbl})")
            ax[1].plot(t, p["beta"] * s["f_e"], ls, lw=0.8, label=f"beta f_e ({lbl})")
            ax[2].plot(t, s["f_h"] - p["beta"] * s["f_e"], ls, lw=0.8,
                       label=f"f_h - beta f_e ({lbl})")
            units = ("position [mm]", "force [N]", "force error [N]")
    for a, u in zip(ax, units, strict=True):
        a.set_ylabel(u)
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=7)
    ax[2].set_xlabel("time [s]")
    m = trajs[0].meta
    ax[0].set_title(f"{task} / {m['scenario']} / seed {m['seed']}: "
                    + " vs ".join(tr.meta["controller"] for tr in trajs))
    _save(fig, path)
