"""Named scenarios: fixed parameter values plus per-episode sampling ranges.

A scenario belongs to a task. ``Scenario.sample(rng, overrides)`` returns the parameters of one
episode: the task defaults, then the scenario's fixed values, then every sampled range (in the
order they are listed), then the user's overrides. An override pins a field, so a sampled field
that is overridden is no longer sampled. A scenario with a ``has_work`` check draws again, from
the same generator, while a draw leaves the controller nothing to do.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

import numpy as np

from smc_gym.config import ConfigError, coerce, replace_fields, suggest

P = TypeVar("P")
#: draws of one episode before a scenario whose draws all have nothing to do is refused
_MAX_REDRAWS = 100


@dataclass(frozen=True)
class Uniform:
    low: float
    high: float

    def affine(self) -> tuple[float, float]:
        """(offset, span): a draw is ``offset + span * rng.random()``."""
        return float(self.low), float(self.high) - float(self.low)

    def sample(self, rng: np.random.Generator) -> float:
        # rng.uniform(low, high) computes the same in C; written out so that a batch of
        # draws (``_SamplePlan``) is this expression on rng.random(k), bit for bit everywhere
        offset, span = self.affine()
        return offset + span * rng.random()

    def describe(self) -> str:
        return f"U[{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class LogUniform:
    low: float
    high: float

    def affine(self) -> tuple[float, float]:
        """(offset, span) of the log: a draw is ``exp(offset + span * rng.random())``."""
        lo, hi = float(np.log(self.low)), float(np.log(self.high))
        return lo, hi - lo

    def sample(self, rng: np.random.Generator) -> float:
        offset, span = self.affine()
        return float(np.exp(offset + span * rng.random()))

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
    #: ``has_work(params) -> bool``: False for a draw that leaves the controller nothing to do
    #: (every command could score a cost of 0); such a draw is drawn again from the same
    #: generator, so an episode always has something to do.
    has_work: Callable[[P], bool] | None = None

    def base(self, overrides: Mapping[str, Any] | None = None) -> P:
        """Fixed values and overrides applied, nothing sampled (ranges at their defaults)."""
        params = replace_fields(self.defaults, self.fixed, what=f"{self.task} env field")
        return replace_fields(params, dict(overrides or {}), what=f"{self.task} env field")

    @functools.cached_property
    def _fixed_params(self) -> P:
        # every reset of every env starts from this; building it once saves ~30% of sample()
        return replace_fields(self.defaults, self.fixed, what=f"{self.task} env field")

    def sample(self, rng: np.random.Generator, overrides: Mapping[str, Any] | None = None) -> P:
        """Parameters of one episode drawn from ``rng`` (see the module docstring)."""
        # Every reset of every sub-env of a vector env calls this, so a per-overrides plan
        # (:class:`_SamplePlan`) does the checking once; it draws the same numbers from ``rng``
        # and returns the same parameters as ``_sample_checked``, which handles the rest.
        try:
            key = tuple(sorted((overrides or {}).items()))
            plan = self._plans.get(key)
        except TypeError:  # an unhashable override value
            return self._sample_checked(rng, overrides)
        if plan is None:
            plan = self._plans[key] = _SamplePlan.build(self, dict(overrides or {}))
        draw = ((lambda: self._sample_checked(rng, overrides)) if plan is False else
                (lambda: plan.sample(rng)))
        params = draw()
        if self.has_work is not None and self.ranges:
            for _ in range(_MAX_REDRAWS):
                if self.has_work(params):
                    return params
                params = draw()
            raise ConfigError(f"{self.task} scenario {self.name!r}: {_MAX_REDRAWS} draws in a "
                              f"row left nothing to do; widen its ranges or overrides")
        return params

    def _sample_checked(self, rng: np.random.Generator,
                        overrides: Mapping[str, Any] | None = None) -> P:
        overrides = dict(overrides or {})
        params = self._fixed_params
        # Always draw every range, so an override does not shift the draws of other fields.
        drawn = {name: dist.sample(rng) for name, dist in self.ranges.items()}
        drawn.update(overrides)
        return replace_fields(params, drawn, what=f"{self.task} env field")

    @functools.cached_property
    def _plans(self) -> dict[tuple, Any]:
        return {}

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


class _SamplePlan:
    """``Scenario.sample`` for one set of overrides, with every check done once.

    Consecutive ``Uniform``/``LogUniform`` ranges are drawn by one ``rng.random(k)`` call, the
    same doubles as k calls of ``rng.random()``, and mapped by the same Python expression as
    their ``sample`` (``tests/test_scenarios_sampling.py``). The drawn values have
    the field types already (floats for float fields, pre-coerced ``Choice`` values), so the
    parameters are built from the checked base values without ``dataclasses.replace``; the
    dataclass's own ``__post_init__`` validation still runs on every sample.
    """

    def __init__(self, base: Any, groups: list, keep: frozenset[str], what: str) -> None:
        self.base_items = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
        self.cls = type(base)
        self.groups = groups
        self.keep = keep  # names drawn but pinned by an override: the draw is discarded
        self.what = what
        self.post_init = getattr(self.cls, "__post_init__", None)

    @classmethod
    def build(cls, scenario: Scenario, overrides: dict[str, Any]) -> _SamplePlan | bool:
        """The plan, or False where only the general path is exact (it then raises or not)."""
        what = f"{scenario.task} env field"
        base = replace_fields(scenario._fixed_params, overrides, what=what)
        fields = {f.name for f in dataclasses.fields(base)}
        groups: list = []
        for name, dist in scenario.ranges.items():
            if name not in fields:
                return False
            default = getattr(base, name)
            if isinstance(dist, Uniform | LogUniform):
                if isinstance(dist, LogUniform) and not (dist.low > 0 and dist.high > 0):
                    return False
                offset, span = dist.affine()
                if type(default) is not float or not (np.isfinite(offset)
                                                      and np.isfinite(span)):
                    return False
                if not groups or groups[-1][0] != "u":
                    groups.append(("u", [], [], [], []))
                g = groups[-1]
                g[1].append(name)
                g[2].append(offset)
                g[3].append(span)
                g[4].append(isinstance(dist, LogUniform))
            elif isinstance(dist, Choice):
                try:
                    values = tuple(coerce(f"{what} {name!r}", v.item() if isinstance(
                        v, np.generic) else v, default) for v in dist.values)
                except ConfigError:
                    return False
                groups.append(("c", name, values))
            else:
                return False
        return cls(base, groups, frozenset(overrides), what)

    def sample(self, rng: np.random.Generator) -> Any:
        drawn: dict[str, Any] = {}
        for g in self.groups:
            if g[0] == "u":
                # k calls of rng.random() are rng.random(k); then Uniform/LogUniform.sample
                for name, offset, span, log, r in zip(g[1], g[2], g[3], g[4],
                                                      rng.random(len(g[1])).tolist()):
                    x = offset + span * r
                    drawn[name] = float(np.exp(x)) if log else x
            else:
                drawn[g[1]] = g[2][int(rng.integers(len(g[2])))]
        for name in self.keep:
            drawn.pop(name, None)
        params = object.__new__(self.cls)
        params.__dict__.update(self.base_items)
        params.__dict__.update(drawn)
        if self.post_init is not None:
            try:
                self.post_init(params)
            except ValueError as exc:
                raise ConfigError(str(exc)) from None
        return params


class ScenarioRegistry(Generic[P]):
    def __init__(self, task: str) -> None:
        self.task = task
        self._items: dict[str, Scenario[P]] = {}

    def add(self, scenario: Scenario[P]) -> Scenario[P]:
        self._items[scenario.name] = scenario
        return scenario

    def get(self, name: str) -> Scenario[P]:
        if not isinstance(name, str) or name not in self._items:
            hint = suggest(name, self._items) if isinstance(name, str) else ""
            raise ConfigError(f"unknown {self.task} scenario {name!r}{hint}; accepted: "
                              f"{', '.join(self._items)}")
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


# --- supports: what a scenario can produce, the training support, coverage ------------------------

#: The name of every task's held-out scenario: evaluation only, never trained or tuned on.
HELDOUT = "heldout"


def _plain(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _same(a: Any, b: Any) -> bool:
    """A number equals a number (1 == 1.0), a string a string, a bool a bool."""
    if _is_number(a) and _is_number(b):
        return a == b
    return type(a) is type(b) and a == b


@dataclass(frozen=True)
class Support:
    """The values one field can take: closed intervals ``(low, high)`` and single values.

    A ``Uniform`` or ``LogUniform`` range is its closed interval (a draw never reaches ``high``
    exactly; a set of measure zero is ignored), a ``Choice`` its values, a fixed, default or
    overridden field its one value. Intervals that overlap or touch are merged, and values
    inside an interval are dropped, so two supports of the same set compare equal.
    """

    intervals: tuple[tuple[float, float], ...] = ()
    values: tuple = ()

    @classmethod
    def of(cls, intervals=(), values=()) -> Support:
        merged: list[list[float]] = []
        for lo, hi in sorted((float(a), float(b)) for a, b in intervals):
            if lo == hi:
                values = (*values, lo)
            elif merged and lo <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], hi)
            else:
                merged.append([lo, hi])
        ivs = tuple((lo, hi) for lo, hi in merged)
        out: list = []
        for v in map(_plain, values):
            inside = _is_number(v) and any(lo <= v <= hi for lo, hi in ivs)
            if not inside and not any(_same(v, w) for w in out):
                out.append(v)
        return cls(ivs, tuple(sorted(out, key=repr) if not all(map(_is_number, out))
                              else sorted(out)))

    def contains(self, value: Any) -> bool:
        v = _plain(value)
        if _is_number(v) and any(lo <= v <= hi for lo, hi in self.intervals):
            return True
        return any(_same(v, w) for w in self.values)

    def includes(self, other: Support) -> bool:
        """True iff every value ``other`` can take is in this support."""
        return (all(any(lo <= a and b <= hi for lo, hi in self.intervals)
                    for a, b in other.intervals)
                and all(self.contains(v) for v in other.values))

    def union(self, other: Support) -> Support:
        return Support.of(self.intervals + other.intervals, self.values + other.values)

    def describe(self) -> str:
        parts = [repr(v) if isinstance(v, str) else _fmt_value(v) for v in self.values]
        parts += [f"[{lo:g}, {hi:g}]" for lo, hi in self.intervals]
        return " or ".join(parts) if parts else "nothing"


def field_names(scenario: Scenario) -> list[str]:
    return [f.name for f in dataclasses.fields(scenario.defaults)]


def field_support(scenario: Scenario, name: str,
                  overrides: Mapping[str, Any] | None = None) -> Support:
    """What field ``name`` can take in ``scenario`` with ``overrides`` (an override pins it)."""
    overrides = dict(overrides or {})
    dist = None if name in overrides else scenario.ranges.get(name)
    if dist is None:
        return Support.of(values=(getattr(scenario.base(overrides), name),))
    if isinstance(dist, Choice):
        return Support.of(values=dist.values)
    return Support.of(intervals=((dist.low, dist.high),))


def training_support(registry: ScenarioRegistry, name: str) -> Support:
    """The union over the task's scenarios except ``heldout`` of :func:`field_support`."""
    out = Support()
    for sc in registry:
        if sc.name != HELDOUT:
            out = out.union(field_support(sc, name))
    return out


def heldout_fields(registry: ScenarioRegistry) -> list[str]:
    """The fields the task's ``heldout`` scenario samples or pins (none without one)."""
    if HELDOUT not in registry.names():
        return []
    held = registry.get(HELDOUT)
    return list(dict.fromkeys([*held.ranges, *held.fixed]))


def check_training_scenario(registry: ScenarioRegistry, scenario: str) -> Scenario:
    """The scenario to train or tune on; ``heldout`` (evaluation only) is a ``ConfigError``."""
    others = [n for n in registry.names() if n != HELDOUT]
    if scenario == HELDOUT:
        raise ConfigError(f"scenario {HELDOUT!r} is evaluation only: {registry.task} training and "
                          f"tuning accept {', '.join(others)}")
    if not isinstance(scenario, str) or scenario not in others:
        hint = suggest(scenario, others) if isinstance(scenario, str) else ""
        raise ConfigError(f"unknown {registry.task} scenario {scenario!r}{hint}; training and "
                          f"tuning accept {', '.join(others)}")
    return registry.get(scenario)


def check_training_env(registry: ScenarioRegistry, scenario: str,
                       overrides: Mapping[str, Any] | None = None) -> None:
    """Refuse training or tuning on ``heldout``, and env overrides that put a field the
    ``heldout`` scenario varies outside its training support (:func:`training_support`).

    Other fields (episode length, reward weights, ...) are not restricted here; their own
    validation still applies. Raises a one-line ``ConfigError`` naming the override and what
    training accepts.
    """
    sc = check_training_scenario(registry, scenario)
    overrides = dict(overrides or {})
    params = sc.base(overrides)  # names, types and values of the overrides
    # the episode length is not an effect: a heldout scenario that pins its own window (piezo's
    # 4 s) leaves training free to set another
    held = set(heldout_fields(registry)) - {"time_limit"}
    for name in overrides:
        if name not in held:
            continue
        value = getattr(params, name)
        train = training_support(registry, name)
        if train.contains(value):
            continue
        if field_support(registry.get(HELDOUT), name).contains(value):
            raise ConfigError(f"env.{name}={value!r} is a held-out effect: only scenario "
                              f"{HELDOUT!r} samples it; training accepts {train.describe()}")
        raise ConfigError(f"env.{name}={value!r} is outside the training support of a field "
                          f"that scenario {HELDOUT!r} varies; training accepts "
                          f"{train.describe()}")


def covers(registry: ScenarioRegistry, train_scenario: str, train_env: Mapping[str, Any] | None,
           suite_scenario: str, suite_env: Mapping[str, Any] | None) -> bool:
    """True iff training on ``train_scenario`` (of a task's scenario ``registry``) with
    ``train_env`` can produce every episode of the suite ``suite_scenario`` with ``suite_env``:
    for every field of the task's parameters, the suite's :func:`field_support` lies inside the
    training one (a suite "in distribution").

    Scenario fields are sampled independently, so this per-field test is exact for one training
    scenario. Every field counts, episode length and reward weights included.
    """
    tr, su = registry.get(train_scenario), registry.get(suite_scenario)
    return all(field_support(tr, n, train_env).includes(field_support(su, n, suite_env))
               for n in field_names(tr))


def selected_on_test(registry: ScenarioRegistry, train_scenario: str,
                     train_env: Mapping[str, Any] | None, suite_scenario: str,
                     suite_env: Mapping[str, Any] | None) -> bool:
    """True iff a policy trained on ``train_scenario`` with ``train_env`` had its checkpoint
    chosen on the episodes of the suite ``suite_scenario`` with ``suite_env``: the same
    scenario and overrides, and a scenario that samples no parameter, so validation episodes
    differ from the test's by sensor noise only. Such a score gets no test and no verdict."""
    return (train_scenario == suite_scenario and dict(train_env or {}) == dict(suite_env or {})
            and not registry.get(suite_scenario).ranges)
