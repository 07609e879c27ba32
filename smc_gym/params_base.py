"""What the parameter sets of every task share: documented fields and episode timing."""

from __future__ import annotations

import dataclasses
from dataclasses import field
from typing import Any


def pfield(default: Any, unit: str, doc: str, source: str = "") -> Any:
    """A dataclass field carrying its unit, meaning and (for paper constants) its source."""
    return field(default=default, metadata={"unit": unit, "doc": doc, "source": source})


def field_table(cls: type) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(cls)}


class EpisodeTiming:
    """Mixed into a task's frozen parameter dataclass that has ``control_dt``, ``sim_dt`` and
    ``time_limit`` [s]."""

    control_dt: float
    sim_dt: float
    time_limit: float

    @property
    def n_substeps(self) -> int:
        return int(round(self.control_dt / self.sim_dt))

    @property
    def max_steps(self) -> int:
        return int(round(self.time_limit / self.control_dt))


def validate_timing(p: EpisodeTiming) -> None:
    """``ValueError`` (one line) unless sim_dt divides control_dt and time_limit >= control_dt."""
    if p.control_dt <= 0 or p.sim_dt <= 0:
        raise ValueError(f"control_dt and sim_dt must be > 0, got {p.control_dt}, {p.sim_dt}")
    n = p.control_dt / p.sim_dt
    if abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise ValueError(
            f"control_dt ({p.control_dt}) must be an integer multiple of sim_dt ({p.sim_dt})")
    if p.time_limit < p.control_dt:
        raise ValueError(f"time_limit must be >= control_dt, got {p.time_limit}")


def require(p: Any, positive: tuple[str, ...] = (), nonnegative: tuple[str, ...] = ()) -> None:
    """``ValueError`` naming the first field of ``positive`` not > 0 or ``nonnegative`` < 0."""
    for name in positive:
        if not getattr(p, name) > 0:
            raise ValueError(f"{name} must be > 0, got {getattr(p, name)}")
    for name in nonnegative:
        if getattr(p, name) < 0:
            raise ValueError(f"{name} must be >= 0, got {getattr(p, name)}")
