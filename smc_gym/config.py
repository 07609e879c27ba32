"""One place for turning user input into validated parameters.

``--set key=value`` strings, keyword arguments to ``gym.make`` and YAML mappings all go
through :func:`parse_value` and :func:`replace_fields`, so they fail the same way: a
:class:`ConfigError` whose one-line message names the key and what is accepted.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Iterable, Mapping
from typing import Any, TypeVar

import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A bad key or value in a config, override or keyword argument."""


def parse_value(text: str) -> Any:
    """Parse the right-hand side of ``--set key=value`` as a YAML scalar or list."""
    for number in (int, float):  # YAML 1.1 reads "3e-4" as a string
        try:
            return number(text)
        except ValueError:
            pass
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"cannot parse value {text!r}: {str(exc).splitlines()[0]}") from None


def parse_assignments(items: Iterable[str]) -> dict[str, Any]:
    """``["env.m0=0.2", "controller.alpha=0.25"]`` -> ``{"env.m0": 0.2, ...}``."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set expects key=value, got {item!r}")
        out[key.strip()] = parse_value(value.strip())
    return out


def split_sections(assignments: Mapping[str, Any], sections: Iterable[str]) -> dict[str, dict]:
    """Group ``{"env.m0": 1}`` into ``{"env": {"m0": 1}}``; unknown sections are an error."""
    sections = tuple(sections)
    out: dict[str, dict] = {s: {} for s in sections}
    for key, value in assignments.items():
        section, dot, name = key.partition(".")
        if not dot or section not in out or not name:
            raise ConfigError(
                f"unknown key {key!r}: expected <section>.<field> with section one of "
                f"{', '.join(sections)}")
        out[section][name] = value
    return out


def _suggest(name: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(name, list(choices), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def coerce(name: str, value: Any, default: Any) -> Any:
    """Coerce ``value`` to the type of ``default`` or raise a one-line ``ConfigError``."""
    kind = type(default)
    if kind is bool:
        if isinstance(value, bool):
            return value
    elif kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
    elif kind is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = float(value)
            if value != value or value in (float("inf"), float("-inf")):
                raise ConfigError(f"{name}: expected a finite number, got {value}")
            return value
    elif kind is str:
        if isinstance(value, str):
            return value
    elif kind is tuple:
        if isinstance(value, (list, tuple)):
            return tuple(value)
    else:  # pragma: no cover - every field has one of the kinds above
        return value
    raise ConfigError(f"{name}: expected {kind.__name__}, got {type(value).__name__} {value!r}")


def replace_fields(obj: T, overrides: Mapping[str, Any], what: str = "field") -> T:
    """``dataclasses.replace`` with key and type checking of every override."""
    fields = {f.name: f for f in dataclasses.fields(obj)}  # type: ignore[arg-type]
    clean = {}
    for name, value in overrides.items():
        if name not in fields:
            raise ConfigError(
                f"unknown {what} {name!r}{_suggest(name, fields)}; accepted: "
                f"{', '.join(fields)}")
        clean[name] = coerce(f"{what} {name!r}", value, getattr(obj, name))
    try:
        return dataclasses.replace(obj, **clean)  # type: ignore[type-var]
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
