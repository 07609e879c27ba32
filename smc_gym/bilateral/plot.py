"""The bilateral task's plot of one recorded episode (``TaskSpec.plot``): positions, forces
and controls of master and slave (paper Fig. 7)."""

from __future__ import annotations

from typing import Any


def _title(traj: Any) -> str:
    m = traj.meta
    return f"{m['task']} / {m['scenario']} / {m['controller']} / seed {m['seed']}"


def plot_bilateral(traj: Any) -> Any:
    """Master and slave positions; operator and environment forces; controls (paper Fig. 7)."""
    from matplotlib.figure import Figure

    s = traj.signals
    p = traj.meta["params"]
    alpha, beta = p["alpha"], p["beta"]
    t = s["t"]
    fig = Figure(figsize=(9, 7.5), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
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


def overlay_bilateral(trajs: list[Any]) -> Any:
    """Two or more controllers on the same seed: positions, forces and the force error (Fig. 7
    style)."""
    from matplotlib.figure import Figure

    from smc_gym.contact.plot import _finish

    fig = Figure(figsize=(9, 7.5), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    for k, tr in enumerate(trajs):
        s, lbl, ls = tr.signals, tr.meta["controller"], "-" if k == 0 else "--"
        t, p = s["t"], tr.meta["params"]
        ax[0].plot(t, s["x_m"] * 1e3, ls, label=f"x_m ({lbl})")
        ax[0].plot(t, p["alpha"] * s["x_s"] * 1e3, ls, lw=0.8, label=f"alpha x_s ({lbl})")
        ax[1].plot(t, s["f_h"], ls, label=f"f_h ({lbl})")
        ax[1].plot(t, p["beta"] * s["f_e"], ls, lw=0.8, label=f"beta f_e ({lbl})")
        ax[2].plot(t, s["f_h"] - p["beta"] * s["f_e"], ls, lw=0.8, label=f"f_h - beta f_e ({lbl})")
    _finish(fig, ax, trajs, ("position [mm]", "force [N]", "force error [N]"))
    return fig
