"""What the parameter sets of every task share: documented fields, their accepted ranges and
episode timing.

Every numeric field of a task's parameter dataclass carries a plausible range (``pfield(...,
lo=, hi=)`` or ``gt=``/``lt=`` for an open end). :func:`check_fields` checks a parameter set
against them in one pass, the error messages quote them, and ``smc-gym list --fields`` prints
them. The ranges are wide (every paper value and every scenario lies well inside) but finite,
so no override can make a step or an episode do unbounded work or overflow a reward.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smc_gym.config import ConfigError

#: Upper bound of physics substeps per control step (control_dt / sim_dt).
MAX_SUBSTEPS = 10_000
#: Upper bound of control steps per episode (time_limit / control_dt): 20 s at the paper's
#: 1e-4 s, 200 s at the RL rate; a recorded episode of that length takes seconds, not minutes.
MAX_STEPS = 200_000
#: Upper bound of substeps per episode: seconds of compiled physics.
MAX_EPISODE_SUBSTEPS = 100_000_000


@dataclass(frozen=True)
class Range:
    """Accepted values ``lo <= x <= hi`` (``<`` at an open end); ``None`` is unbounded."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False

    def __contains__(self, x: float) -> bool:
        if self.lo is not None and (x <= self.lo if self.lo_open else x < self.lo):
            return False
        return not (self.hi is not None and (x >= self.hi if self.hi_open else x > self.hi))

    def __str__(self) -> str:
        if self.hi is None:
            return f"{'>' if self.lo_open else '>='} {_num(self.lo)}"
        if self.lo is None:
            return f"{'<' if self.hi_open else '<='} {_num(self.hi)}"
        return (f"{'(' if self.lo_open else '['}{_num(self.lo)}, {_num(self.hi)}"
                f"{')' if self.hi_open else ']'}")


def _num(x: float) -> str:
    """``1e8``, ``1e-5``, ``0.25``: ``:g`` without the exponent's sign and zero padding."""
    mantissa, e, exp = f"{x:g}".partition("e")
    return f"{mantissa}e{int(exp)}" if e else mantissa


def pfield(default: Any, unit: str, doc: str, source: str = "", *, lo: float | None = None,
           hi: float | None = None, gt: float | None = None, lt: float | None = None,
           choices: tuple[str, ...] | None = None) -> Any:
    """A dataclass field carrying its unit, meaning, source (for paper constants) and accepted
    values: ``lo <= x <= hi``, with ``gt``/``lt`` for an open end, or ``choices`` for a string.
    """
    meta: dict[str, Any] = {"unit": unit, "doc": doc, "source": source}
    if lo is not None or hi is not None or gt is not None or lt is not None:
        meta["range"] = Range(lo if gt is None else gt, hi if lt is None else lt,
                              lo_open=gt is not None, hi_open=lt is not None)
    if choices is not None:
        meta["choices"] = tuple(choices)
    return field(default=default, metadata=meta)


def field_table(cls: type) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(cls)}


def field_range(cls: type, name: str) -> Range | None:
    """The accepted range of numeric field ``name`` of ``cls`` (None if it has none)."""
    return field_table(cls)[name].metadata.get("range")


def accepted(cls: type, name: str) -> str:
    """What field ``name`` accepts, for messages and tables: ``[0.001, 100] kg``, ``one of a,
    b``."""
    f = field_table(cls)[name]
    if "choices" in f.metadata:
        return "one of " + ", ".join(f.metadata["choices"])
    r = field_range(cls, name)
    if r is None:
        return "true or false" if type(f.default) is bool else "any"
    unit = f.metadata.get("unit", "")
    return f"{r} {unit}" if unit and unit not in ("-", "1") else str(r)


_CHECKS: dict[type, tuple[list, list]] = {}
_NUMBER = (int, float, np.integer, np.floating)
_BOOL = (bool, np.bool_)


def _checks(cls: type) -> tuple[list, list]:
    """(name, lo, hi, lo_open, hi_open) of every ranged field, (name, choices) of the others;
    a missing bound is an open infinite one, so inf and NaN never pass."""
    if cls not in _CHECKS:
        ranged, choices = [], []
        for f in dataclasses.fields(cls):
            if "choices" in f.metadata:
                choices.append((f.name, f.metadata["choices"]))
            r = field_range(cls, f.name)
            if r is not None:
                ranged.append((f.name, -math.inf if r.lo is None else r.lo,
                               math.inf if r.hi is None else r.hi,
                               r.lo is None or r.lo_open, r.hi is None or r.hi_open))
        _CHECKS[cls] = (ranged, choices)
    return _CHECKS[cls]


def check_fields(p: Any) -> None:
    """``ConfigError`` naming the first field of ``p`` outside its range or choices.

    This runs on every reset of every env, so it is one loop of plain comparisons over
    precomputed bounds.
    """
    cls = type(p)
    ranged, choices = _checks(cls)
    values = p.__dict__
    for name, lo, hi, lo_open, hi_open in ranged:
        x = values[name]
        if type(x) is not float and type(x) is not int and (
                not isinstance(x, _NUMBER) or isinstance(x, _BOOL)):
            raise ConfigError(f"{name} must be a number in {accepted(cls, name)}, got {x!r}")
        if not (lo < x < hi or (x == lo and not lo_open) or (x == hi and not hi_open)):
            raise ConfigError(f"{name} must be in {accepted(cls, name)}, got {x!r}")
    for name, allowed in choices:
        x = values[name]
        if x not in allowed:
            raise ConfigError(f"{name} must be one of {', '.join(allowed)}, got {x!r}")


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
    """``ConfigError`` (one line) unless sim_dt divides control_dt, control_dt divides
    time_limit, the work per step and per episode is bounded (:data:`MAX_SUBSTEPS`,
    :data:`MAX_STEPS`, :data:`MAX_EPISODE_SUBSTEPS`) and a delay fits in the episode.

    Call it after :func:`check_fields`, which keeps the divisions below finite.
    """
    if not _is_multiple(p.control_dt, p.sim_dt):
        raise ConfigError(
            f"control_dt ({p.control_dt}) must be an integer multiple of sim_dt ({p.sim_dt})")
    if not _is_multiple(p.time_limit, p.control_dt):
        raise ConfigError(f"time_limit ({p.time_limit}) must be a positive integer multiple of "
                          f"control_dt ({p.control_dt})")
    if p.n_substeps > MAX_SUBSTEPS:
        raise ConfigError(f"control_dt / sim_dt = {p.n_substeps} substeps per step; at most "
                          f"{MAX_SUBSTEPS} are accepted (raise sim_dt or lower control_dt)")
    if p.max_steps > MAX_STEPS:
        raise ConfigError(f"time_limit / control_dt = {p.max_steps} steps per episode; at most "
                          f"{MAX_STEPS} are accepted (lower time_limit or raise control_dt)")
    if p.max_steps * p.n_substeps > MAX_EPISODE_SUBSTEPS:
        raise ConfigError(f"time_limit / sim_dt = {p.max_steps * p.n_substeps} substeps per "
                          f"episode; at most {MAX_EPISODE_SUBSTEPS} are accepted (lower "
                          f"time_limit or raise sim_dt)")
    delay = getattr(p, "delay_steps", 0)
    if not 0 <= delay <= p.max_steps:
        raise ConfigError(f"delay_steps must be in 0..{p.max_steps} (the episode's steps), "
                          f"got {delay}")


def require(p: Any, positive: tuple[str, ...] = (), nonnegative: tuple[str, ...] = ()) -> None:
    """``ConfigError`` naming the first field of ``positive`` not > 0 or ``nonnegative`` < 0."""
    for name in positive:
        if not getattr(p, name) > 0:
            raise ConfigError(f"{name} must be > 0, got {getattr(p, name)}")
    for name in nonnegative:
        if getattr(p, name) < 0:
            raise ConfigError(f"{name} must be >= 0, got {getattr(p, name)}")


def check_batch_member(p: EpisodeTiming, control_dt: float, n_substeps: int,
                       max_delay: int) -> None:
    """``ValueError`` unless episode parameters ``p`` fit a batched simulator built for
    ``control_dt``, ``n_substeps`` and a delay buffer of ``max_delay`` steps."""
    if p.control_dt != control_dt or p.n_substeps != n_substeps:
        raise ValueError("all envs of a batch must share control_dt and sim_dt")
    delay = getattr(p, "delay_steps", 0)
    if delay > max_delay:
        raise ValueError(f"delay_steps {delay} exceeds the delay buffer ({max_delay})")
