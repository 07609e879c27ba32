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


def _is_multiple(a: float, b: float) -> bool:
    n = a / b
    return round(n) >= 1 and abs(n - round(n)) <= 1e-6


def validate_timing(p: EpisodeTiming) -> None:
    """``ValueError`` (one line) unless sim_dt divides control_dt, control_dt divides
    time_limit, and a measurement or channel delay fits in the episode."""
    if p.control_dt <= 0 or p.sim_dt <= 0:
        raise ValueError(f"control_dt and sim_dt must be > 0, got {p.control_dt}, {p.sim_dt}")
    if not _is_multiple(p.control_dt, p.sim_dt):
        raise ValueError(
            f"control_dt ({p.control_dt}) must be an integer multiple of sim_dt ({p.sim_dt})")
    if not _is_multiple(p.time_limit, p.control_dt):
        raise ValueError(f"time_limit ({p.time_limit}) must be a positive integer multiple of "
                         f"control_dt ({p.control_dt})")
    delay = getattr(p, "delay_steps", 0)
    if not 0 <= delay <= p.max_steps:
        raise ValueError(f"delay_steps must be in 0..{p.max_steps} (the episode's steps), "
                         f"got {delay}")


def require(p: Any, positive: tuple[str, ...] = (), nonnegative: tuple[str, ...] = ()) -> None:
    """``ValueError`` naming the first field of ``positive`` not > 0 or ``nonnegative`` < 0."""
    for name in positive:
        if not getattr(p, name) > 0:
            raise ValueError(f"{name} must be > 0, got {getattr(p, name)}")
    for name in nonnegative:
        if getattr(p, name) < 0:
            raise ValueError(f"{name} must be >= 0, got {getattr(p, name)}")


def check_batch_member(p: EpisodeTiming, control_dt: float, n_substeps: int,
                       max_delay: int) -> None:
    """``ValueError`` unless episode parameters ``p`` fit a batched simulator built for
    ``control_dt``, ``n_substeps`` and a delay buffer of ``max_delay`` steps."""
    if p.control_dt != control_dt or p.n_substeps != n_substeps:
        raise ValueError("all envs of a batch must share control_dt and sim_dt")
    delay = getattr(p, "delay_steps", 0)
    if delay > max_delay:
        raise ValueError(f"delay_steps {delay} exceeds the delay buffer ({max_delay})")
