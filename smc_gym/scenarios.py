"""Named scenarios: fixed parameter values plus per-episode sampling ranges.

A scenario belongs to a task. ``Scenario.sample(rng, overrides)`` returns the parameters of one
episode: the task defaults, then the scenario's fixed values, then every sampled range (in the
order they are listed), then the user's overrides. An override pins a field, so a sampled field
that is overridden is no longer sampled.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

import numpy as np

from smc_gym.config import ConfigError, replace_fields

P = TypeVar("P")


@dataclass(frozen=True)
class Uniform:
    low: float
    high: float

    def sample(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high))

    def describe(self) -> str:
        return f"U[{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class LogUniform:
    low: float
    high: float

    def sample(self, rng: np.random.Generator) -> float:
        return float(np.exp(rng.uniform(np.log(self.low), np.log(self.high))))

    def describe(self) -> str:
        return f"logU[{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class Choice:
    values: tuple

    def sample(self, rng: np.random.Generator) -> Any:
        value = self.values[int(rng.integers(len(self.values)))]
        return value.item() if isinstance(value, np.generic) else value

    def describe(self) -> str:
        return "{" + ", ".join(f"{v:g}" if isinstance(v, float) else str(v)
                               for v in self.values) + "}"


Dist = Uniform | LogUniform | Choice


@dataclass(frozen=True)
class Scenario(Generic[P]):
    """A named parameter distribution of one task."""

    name: str
    task: str
    description: str
    defaults: P
    fixed: Mapping[str, Any] = field(default_factory=dict)
    ranges: Mapping[str, Dist] = field(default_factory=dict)

    def base(self, overrides: Mapping[str, Any] | None = None) -> P:
        """Fixed values and overrides applied, nothing sampled (ranges at their defaults)."""
        params = replace_fields(self.defaults, self.fixed, what=f"{self.task} env field")
        return replace_fields(params, dict(overrides or {}), what=f"{self.task} env field")

    @functools.cached_property
    def _fixed_params(self) -> P:
        # every reset of every env starts from this; building it once saves ~30% of sample()
        return replace_fields(self.defaults, self.fixed, what=f"{self.task} env field")

    def sample(self, rng: np.random.Generator, overrides: Mapping[str, Any] | None = None) -> P:
        overrides = dict(overrides or {})
        params = self._fixed_params
        # Always draw every range, so an override does not shift the draws of other fields.
        drawn = {name: dist.sample(rng) for name, dist in self.ranges.items()}
        drawn.update(overrides)
        return replace_fields(params, drawn, what=f"{self.task} env field")

    def max_of(self, name: str, overrides: Mapping[str, Any] | None = None) -> Any:
        """Largest value field ``name`` can take in this scenario (sizes of delay buffers)."""
        if overrides and name in overrides:
            return getattr(self.base(overrides), name)
        dist = self.ranges.get(name)
        if dist is None:
            return getattr(self.base(), name)
        if isinstance(dist, Choice):
            return max(dist.values)
        return dist.high


class ScenarioRegistry(Generic[P]):
    def __init__(self, task: str) -> None:
        self.task = task
        self._items: dict[str, Scenario[P]] = {}

    def add(self, scenario: Scenario[P]) -> Scenario[P]:
        self._items[scenario.name] = scenario
        return scenario

    def get(self, name: str) -> Scenario[P]:
        if name not in self._items:
            raise ConfigError(
                f"unknown {self.task} scenario {name!r}; accepted: {', '.join(self._items)}")
        return self._items[name]

    def names(self) -> list[str]:
        return list(self._items)

    def __iter__(self):
        return iter(self._items.values())


def _fmt_value(value: Any) -> str:
    return f"{value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) \
        else str(value)


def range_table(scenarios: list[Scenario]) -> str:
    """Markdown table of every field sampled by any of ``scenarios`` (one column each)."""
    import dataclasses

    names = list(dict.fromkeys(n for sc in scenarios for n in sc.ranges))
    units = {f.name: f.metadata.get("unit", "") for f in dataclasses.fields(scenarios[0].defaults)}
    head = "| field | unit | default | " + " | ".join(sc.name for sc in scenarios) + " |"
    rows = [head, "|" + "---|" * (3 + len(scenarios))]
    for name in names:
        cells = [sc.ranges[name].describe() if name in sc.ranges else "default"
                 for sc in scenarios]
        rows.append(f"| `{name}` | {units.get(name, '')} | "
                    f"{_fmt_value(getattr(scenarios[0].defaults, name))} | "
                    + " | ".join(cells) + " |")
    return "\n".join(rows)
