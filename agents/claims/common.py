"""What more than one of the paper's claims uses: the contact task and scenario of Secs. 2.3
and 2.4, the substeps per control step, a contact controller's parameters, the checks of the
controller overrides and of the episode length, labels, checks, the record of a figure claim and
the atomic PNG writer."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from smc_gym.agents.core.io import atomic_write_bytes
from smc_gym.baselines import CONTROLLERS
from smc_gym.config import ConfigError, replace_fields

TASK = "contact"
SCENARIO = "paper"

#: physics substeps per control step in the sweep (sim_dt = T / BL_SUBSTEPS)
BL_SUBSTEPS = 10

FIG_SEED = 0


def _contact_params(controller: str, ov: Mapping[str, Any]) -> Any:
    """The parameter set of contact controller ``controller`` with ``ov`` applied (the checks
    ``make_controller`` makes: a bad name or field is a one-line ``ConfigError``)."""
    table = CONTROLLERS[TASK]
    if controller not in table:
        raise ConfigError(f"unknown {TASK} controller {controller!r}; accepted: "
                          f"{', '.join(table)}")
    return replace_fields(table[controller].params, ov, what=f"{controller} controller field")


def _save(fig: Any, path: str | Path) -> None:
    """Write ``fig`` as PNG to ``path`` atomically (Agg canvas; pyplot's state is untouched)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    write: Callable[[str], Any] = lambda tmp: fig.savefig(tmp, dpi=110, format="png")  # noqa: E731
    atomic_write_bytes(Path(path), write)


def _overrides(ov: Mapping[str, Any] | None, what: str = "controller_overrides"
               ) -> dict[str, Any]:
    if ov is None:
        return {}
    if not isinstance(ov, Mapping):
        raise ValueError(f"{what} must be a mapping of controller fields, got {ov!r}")
    return dict(ov)


def _ctrl_label(controller: str, ov: Mapping[str, Any]) -> str:
    if not ov:
        return controller
    return controller + " (" + ", ".join(f"{k} = {v:g}" if isinstance(v, int | float)
                                         and not isinstance(v, bool) else f"{k} = {v}"
                                         for k, v in ov.items()) + ")"


def _time_limit(time_limit: float | None) -> dict[str, Any]:
    if time_limit is None:
        return {}
    if (not isinstance(time_limit, int | float) or isinstance(time_limit, bool)
            or not math.isfinite(time_limit) or time_limit <= 0):
        raise ValueError(f"time_limit must be a finite number > 0 [s], got {time_limit!r}")
    return {"time_limit": float(time_limit)}


def _check(name: str, value: float | None, bound: float, unit: str = "") -> dict[str, Any]:
    """One judged quantity: ``value <= bound`` (``None``, a metric without samples, fails)."""
    ok = value is not None and math.isfinite(value) and value <= bound
    return {"name": name, "value": value, "bound": float(bound), "unit": unit, "ok": bool(ok)}


def _record(controller, ov, seed, env, checks, failed, runs) -> dict[str, Any]:
    """What a figure claim ran and judged: the controller, its overrides, the seed, the env
    overrides, every check with the ones that failed, and the runs."""
    return {"controller": controller, "controller_overrides": ov, "seed": int(seed),
            "env_overrides": env, "checks": checks, "failed_checks": failed, "runs": runs}
