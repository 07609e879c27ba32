"""One place for turning user input into validated parameters.

``--set key=value`` strings, keyword arguments to ``gym.make`` and YAML mappings all go
through :func:`parse_value` and :func:`replace_fields`, so they fail the same way: a
:class:`ConfigError` whose one-line message names the key and what is accepted. An unknown
key is an :class:`UnknownKeyError`, which is also a ``TypeError``: Python's convention for an
unexpected keyword argument, which libraries that probe optional constructor arguments rely on.
An unknown keyword argument of a constructor is worded as Python words it
(:func:`unexpected_keyword`), because some of those libraries match the text too.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A bad key or value in a config, override or keyword argument (the message is one line)."""


class UnknownKeyError(ConfigError, TypeError):
    """A key or keyword argument that is not accepted; the message lists what is."""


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


def read_yaml(path: str | Path, what: str = "config file") -> Any:
    """The content of a YAML file; a missing, unreadable, invalid or empty file is a
    :class:`ConfigError` naming ``what`` and the path."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{what} {str(p)!r} does not exist")
    try:
        raw = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{p}: not valid YAML: {str(exc).splitlines()[0]}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read {what} {str(p)!r}: {exc}") from None
    if raw is None:
        raise ConfigError(f"{what} {str(p)!r} is empty")
    return raw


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
            raise UnknownKeyError(
                f"unknown key {key!r}: expected <section>.<field> with section one of "
                f"{', '.join(sections)}")
        out[section][name] = value
    return out


def suggest(name: str, choices: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices``, or ``""``."""
    close = difflib.get_close_matches(str(name), [str(c) for c in choices], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_choice(what: str, value: Any, choices: Iterable[str]) -> str:
    """``value`` if it is one of ``choices`` (strings), else a ``ConfigError`` listing them."""
    choices = list(choices)
    if isinstance(value, str) and value in choices:
        return value
    hint = suggest(value, choices) if isinstance(value, str) else ""
    raise ConfigError(f"unknown {what} {value!r}{hint}; accepted: {', '.join(choices)}")


def describe(value: Any) -> str:
    """A value and its type for an error message: ``str 'heavy'``, ``numpy.str_ 'x'``."""
    if value is None:
        return "no value (None)"
    kind = type(value)
    name = kind.__name__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__name__}"
    text = " ".join(repr(value).split())  # an array's repr spans lines
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{name} {text}"


def _finite(name: str, value: Any) -> float:
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        raise ConfigError(f"{name}: expected a finite number, got {value!r}")
    return x


def coerce(name: str, value: Any, default: Any) -> Any:
    """Coerce ``value`` to the type of ``default`` or raise a one-line ``ConfigError``.

    NumPy scalars count as the Python type they stand for (``np.float32(1.2)`` is a float,
    ``np.int64(1)`` an int, ``np.True_`` a bool); the result is always the plain Python type,
    so parameters compare, hash and serialise the same whoever built them.
    """
    kind = type(default)
    is_bool = isinstance(value, bool | np.bool_)
    if kind is bool:
        if is_bool:
            return bool(value)
    elif kind is int:
        if isinstance(value, int | np.integer) and not is_bool:
            return int(value)
        if isinstance(value, float | np.floating):
            x = _finite(name, value)
            if x.is_integer():
                return int(x)
            raise ConfigError(f"{name}: expected an integer, got {value!r}")
    elif kind is float:
        if isinstance(value, int | float | np.integer | np.floating) and not is_bool:
            return _finite(name, value)
    elif kind is str:
        if isinstance(value, str):
            return str(value)
    elif kind is tuple:
        if isinstance(value, list | tuple):
            return tuple(value)
    else:  # pragma: no cover - every field has one of the kinds above
        return value
    raise ConfigError(f"{name}: expected {kind.__name__}, got {describe(value)}")


def unknown_key(what: str, name: Any, accepted: Iterable[str]) -> UnknownKeyError:
    """The error for an unknown key ``name`` of a ``what`` (e.g. ``contact env field``)."""
    accepted = list(accepted)
    hint = suggest(name, accepted) if isinstance(name, str) else ""
    return UnknownKeyError(f"unknown {what} {name!r}{hint}; accepted: {', '.join(accepted)}")


def unexpected_keyword(owner: str, name: str, accepted: Iterable[str],
                       listing: str | None = None) -> UnknownKeyError:
    """The error for an unknown keyword argument ``name`` of the callable ``owner``.

    It starts as Python's own ``TypeError`` does, ``Contact1DEnv.__init__() got an unexpected
    keyword argument 'foo'``: libraries that probe optional keyword arguments match that text to
    drop the one refused (Gymnasium's ``make`` does for ``render_mode``). The closest accepted
    name and what is accepted (``listing``, or ``accepted`` joined) follow on the same line.
    """
    accepted = list(accepted)
    listing = ", ".join(accepted) if listing is None else listing
    return UnknownKeyError(f"{owner}() got an unexpected keyword argument {name!r}"
                           f"{suggest(name, accepted)}; accepted: {listing}")


def replace_fields(obj: T, overrides: Mapping[str, Any], what: str = "field") -> T:
    """``dataclasses.replace`` with key and type checking of every override."""
    fields = {f.name: f for f in dataclasses.fields(obj)}  # type: ignore[arg-type]
    clean = {}
    for name, value in overrides.items():
        if name not in fields:
            raise unknown_key(what, name, fields)
        clean[name] = coerce(f"{what} {name!r}", value, getattr(obj, name))
    try:
        return dataclasses.replace(obj, **clean)  # type: ignore[type-var]
    except ConfigError:
        raise
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
