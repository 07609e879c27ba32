"""The paper's claims as measurements: Fig. 3, Fig. 5, Fig. 7 and two analytic claims of Sec. 2.

Each measurement is a pure function that runs short episodes of the env's physics with the
``baselines`` controllers (nothing re-implemented; the metrics are those of
``smc_gym.metrics``) and returns a plain JSON-able dict with the keys ``claim`` (what the paper
says), ``where`` (its place in the paper), ``measured`` (one sentence with the numbers, led by
the verdict), ``holds`` (bool), ``verdict`` (a string), ``conditions`` (the table's "under"
column), ``plots`` and the raw data. ``smc-gym benchmark configs/benchmark/paper.yaml`` puts
each one in a row of its table.

Every claim function takes the controller it checks as its first argument (a name of
``smc_gym.baselines.CONTROLLERS``, default the shipped ``smc``) and its field overrides as the
second
(what ``--set controller.X=`` sets), so a deliberately broken controller runs through the same
check; ``tests/test_claims.py`` runs the shipped SMC and broken ones through each. A claim
``holds`` only if every part of it holds; ``checks`` (Figs. 3, 5, 7) lists each judged
quantity with its bound and ``failed_checks`` the ones that failed.

Notation: the code's sliding function (``baselines/contact.py``) is
``sigma = C (x_ref - x) + (v_ref - v)`` [m/s], the paper's ``sigma_q = Q q' + C q - (Q q_ref' +
C q_ref)`` (eq. 2, Sec. 2.4) with the sign flipped (reference minus actual) and ``Q = 1``. The
SMC's increment law ``u(k) = u(k-1) + eta ((1 + D T) sigma(k) - sigma(k-1))`` is eq. 6 with
``Psi(sigma) = D sigma`` (the docstring of ``baselines/contact.py`` derives it and the sign);
eq. 6's gain ``M Q^-1 T^-1`` is ``eta = m0 / (T kt0)``, i.e. ``lam = 1`` in ``SMCParams``.

Each claim is a module of its own, with its constants, helpers, plots and the part of this
description that is its own: ``boundary_layer`` (1, Sec. 2.3), ``error_dynamics`` (2, Sec. 2.4),
``fig3`` (3), ``fig5`` (5) and ``fig7`` (4); what more than one of them uses is in ``common``.
This module is their registry, :data:`CLAIM_FUNCTIONS` and :data:`PLOTTERS`, and re-exports
every name it held before the claims had modules of their own.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

# re-exported: every name that was importable from here before the split
from smc_gym.agents.claims.boundary_layer import (  # noqa: F401
    BL_CONTRAST,
    BL_D_T,
    BL_ENV,
    BL_FINE,
    BL_R_MIN,
    BL_T_VALUES,
    BL_WINDOW,
    PAPER_ORDER_RELAY,
    PAPER_ORDER_SMC,
    RELAY_U,
    SLOPE_TOL_RELAY,
    SLOPE_TOL_SMC,
    Overrides,
    _layer_run,
    boundary_layer,
    plot_boundary_layer,
)
from smc_gym.agents.claims.common import BL_SUBSTEPS, FIG_SEED, SCENARIO, TASK  # noqa: F401
from smc_gym.agents.claims.error_dynamics import (  # noqa: F401
    ED_DURATION,
    ED_E0,
    ED_ENV_IDEAL,
    ED_ENV_PAPER,
    ED_T,
    ED_TOL,
    Q_CODE,
    error_dynamics,
    plot_error_dynamics,
)
from smc_gym.agents.claims.fig3 import (  # noqa: F401
    FIG3_DEFICIT_RMS,
    FIG3_EXCEED_MAX,
    FIG3_EXCEED_RMS,
    FIG3_RUNS,
    FIG3_TRACK_RMSE,
    FIG3_U_HF,
    _plot_fig3,
    fig3,
)
from smc_gym.agents.claims.fig5 import (  # noqa: F401
    FIG5_POS,
    FIG5_REF_PP,
    FIG5_RUNS,
    FIG5_SETTLE,
    FIG5_SHARE,
    FIG5_SWITCH_SETTLE,
    FIG5_TASK,
    FIG5_TRANSITION_WINDOW,
    FIG5_U_HF_RMS,
    _plot_fig5,
    fig5,
    fig5_analysis,
    plot_fig5,
)
from smc_gym.agents.claims.fig7 import FIG7_FORCE, FIG7_POS, FIG7_RUNS, _plot_fig7, fig7  # noqa: F401

#: ``smc-gym benchmark`` claims by name (configs/benchmark/paper.yaml); each called with no
#: arguments checks the shipped controller, and takes the controller to check as its first
CLAIM_FUNCTIONS: dict[str, Callable[..., dict[str, Any]]] = {
    "fig3": fig3, "fig5": fig5, "fig7": fig7, "sec2.3": boundary_layer,
    "sec2.4": error_dynamics}
#: plot specs ``name[:arg]`` of a claim's ``plots`` -> ``fn(result, path, arg)``
PLOTTERS: dict[str, Callable[..., None]] = {
    "fig3": _plot_fig3, "fig5": _plot_fig5, "fig7": _plot_fig7,
    "sec2.3": lambda r, p, _: plot_boundary_layer(r, p),
    "sec2.4": lambda r, p, _: plot_error_dynamics(r, p)}


__all__ = ["BL_T_VALUES", "BL_WINDOW", "CLAIM_FUNCTIONS", "PLOTTERS", "boundary_layer",
           "error_dynamics", "fig3", "fig5", "fig5_analysis", "fig7", "plot_boundary_layer",
           "plot_error_dynamics", "plot_fig5"]
