"""The contact task's plot of one recorded episode (``TaskSpec.plot``): position and
obstacle, force and limit, control (paper Fig. 3)."""

from __future__ import annotations

from typing import Any

import numpy as np


def _title(traj: Any) -> str:
    m = traj.meta
    return f"{m['task']} / {m['scenario']} / {m['controller']} / seed {m['seed']}"


def plot_contact(traj: Any) -> Any:
    """Position, reference and obstacle; force and force limit; control u (paper Fig. 3)."""
    from matplotlib.figure import Figure

    s = traj.signals
    t = s["t"]
    fig = Figure(figsize=(9, 7.5), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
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


def overlay_contact(trajs: list[Any]) -> Any:
    """Two or more controllers on the same seed: positions, forces, controls (Fig. 3 style)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 7.5), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    for k, tr in enumerate(trajs):
        s, lbl, ls = tr.signals, tr.meta["controller"], "-" if k == 0 else "--"
        t = s["t"]
        if k == 0:
            ax[0].plot(t, s["x_ref"], ":", color="k", label="x_ref")
            ax[0].plot(t, s["x_env"], color="0.6", label="x_env (obstacle)")
            if np.isfinite(s["f_ref"]).any():
                ax[1].plot(t, s["f_ref"], ":", color="k", label="f_ref (limit)")
        ax[0].plot(t, s["x"], ls, label=f"x ({lbl})")
        ax[1].plot(t, s["f_env"], ls, label=f"f_env ({lbl})")
        ax[2].plot(t, s["u"], ls, lw=0.8, label=f"u ({lbl})")
    _finish(fig, ax, trajs, ("position [m]", "contact force [N]", "control u [unit]"))
    return fig


def _finish(fig: Any, ax: Any, trajs: list[Any], units: tuple[str, str, str]) -> None:
    for a, u in zip(ax, units, strict=True):
        a.set_ylabel(u)
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=7)
    ax[2].set_xlabel("time [s]")
    m = trajs[0].meta
    ax[0].set_title(f"{m['task']} / {m['scenario']} / seed {m['seed']}: "
                    + " vs ".join(tr.meta["controller"] for tr in trajs))
