"""Plots of recorded episodes: the task's own plot (``TaskSpec.plot``) written atomically
(matplotlib, no display needed)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from smc_gym.agents.core.io import atomic_write_bytes  # noqa: E402
from smc_gym.agents.core.rollout import Trajectory  # noqa: E402
from smc_gym.tasks import TASK_SPECS  # noqa: E402


def write_plot(traj: Trajectory, dest: str | Path, fmt: str = "png") -> None:
    """The task's plot of ``traj`` in format ``fmt`` (``png``, ``pdf``, ``svg``) at ``dest``."""
    fig = TASK_SPECS[traj.meta["task"]].plot(traj)
    try:
        fig.savefig(dest, dpi=110, format=fmt)
    finally:
        plt.close(fig)


def save_plot(traj: Trajectory, path: Path) -> None:
    """:func:`write_plot` to ``path``, atomically, in the format its suffix names."""
    fmt = Path(path).suffix.lower().lstrip(".") or "png"
    atomic_write_bytes(Path(path), lambda tmp: write_plot(traj, tmp, fmt))


def save_figure(fig: Any, path: Path) -> None:
    """``fig`` as PNG at ``path``, atomically; the figure is closed."""
    try:
        atomic_write_bytes(Path(path), lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    finally:
        plt.close(fig)


def label_log_axis(axis, lo: float, hi: float) -> None:
    """Ticks a reader can read on a log axis spanning ``lo`` to ``hi``: within less than a
    factor of 5 (where 1-2-5 ticks would leave one label or none) about five evenly
    spaced values; else 1-2-5 per decade up to 1.5 decades, 1-3 up to 3, 1 beyond (so that
    labels do not run into each other); minor ticks unlabelled."""
    import math

    from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

    decades = math.log10(hi / lo) if lo > 0 and hi > lo else 1.0
    if decades < math.log10(5):
        axis.set_major_locator(MaxNLocator(nbins=5))
    else:
        subs = (1.0, 2.0, 5.0) if decades <= 1.5 else (1.0, 3.0) if decades <= 3 else (1.0,)
        axis.set_major_locator(LogLocator(base=10, subs=subs))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())
