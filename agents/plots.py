"""Plots of recorded episodes (matplotlib, no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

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
