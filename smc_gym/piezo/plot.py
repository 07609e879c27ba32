"""The piezo task's plot of one recorded episode (``TaskSpec.plot``): position, reference and
load cell; force and force reference; amplifier command and stack voltage (paper Fig. 5)."""

from __future__ import annotations

from typing import Any

import numpy as np

UM = 1e6  # plotted in micrometres


def _title(traj: Any) -> str:
    m = traj.meta
    return f"{m['task']} / {m['scenario']} / {m['controller']} / seed {m['seed']}"


def plot_piezo(traj: Any) -> Any:
    """Position (um) with reference and load-cell surface; force with reference; command u and
    stack voltage (Fig. 5 of the paper shows the first two)."""
    from matplotlib.figure import Figure

    s = traj.signals
    t = s["t"]
    fig = Figure(figsize=(9, 7.5), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    ax[0].plot(t, s["x_ref"] * UM, "--", color="tab:green", label="x_ref")
    ax[0].plot(t, s["x"] * UM, color="tab:blue", label="x")
    ax[0].plot(t, s["x_env"] * UM, color="0.5", label="x_load (load cell)")
    ax[0].set_ylabel("position [um]")
    ax[1].plot(t, s["f_env"], color="tab:red", label="f_env")
    if np.isfinite(s["f_ref"]).any():
        ax[1].plot(t, s["f_ref"], "--", color="k", label="f_ref")
    ax[1].set_ylabel("force [N]")
    ax[2].plot(t, s["u"], color="tab:purple", lw=0.8, label="u (command)")
    if "v_stack" in s:
        ax[2].plot(t, s["v_stack"], color="tab:orange", lw=0.8, label="v_stack")
    ax[2].set_ylabel("voltage [V]")
    ax[2].set_xlabel("time [s]")
    ax[0].set_title(_title(traj))
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
    return fig


def overlay_piezo(trajs: list[Any]) -> Any:
    """Two or more controllers on the same seed: positions, forces, commands."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 7.5), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    for k, tr in enumerate(trajs):
        s, lbl, ls = tr.signals, tr.meta["controller"], "-" if k == 0 else "--"
        t = s["t"]
        if k == 0:
            ax[0].plot(t, s["x_ref"] * UM, ":", color="k", label="x_ref")
            ax[0].plot(t, s["x_env"] * UM, color="0.6", label="x_load (load cell)")
            if np.isfinite(s["f_ref"]).any():
                ax[1].plot(t, s["f_ref"], ":", color="k", label="f_ref")
        ax[0].plot(t, s["x"] * UM, ls, label=f"x ({lbl})")
        ax[1].plot(t, s["f_env"], ls, label=f"f_env ({lbl})")
        ax[2].plot(t, s["u"], ls, lw=0.8, label=f"u ({lbl})")
    for a, unit in zip(ax, ("position [um]", "force [N]", "command u [V]"), strict=True):
        a.set_ylabel(unit)
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=7)
    ax[2].set_xlabel("time [s]")
    m = trajs[0].meta
    ax[0].set_title(f"{m['task']} / {m['scenario']} / seed {m['seed']}: "
                    + " vs ".join(tr.meta["controller"] for tr in trajs))
    return fig
