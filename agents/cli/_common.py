"""What every verb of the ``smc-gym`` command line shares: the parser, usage errors, checked
output paths, output files written all-or-nothing, strict JSON and plain-text tables."""

from __future__ import annotations

import argparse
import dataclasses
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any, NoReturn

from smc_gym.config import ConfigError, parse_assignments, split_sections

EXIT_OK, EXIT_FAILURE, EXIT_USAGE = 0, 1, 2


#: optional modules -> the extra of ``pyproject.toml`` that installs them
EXTRAS = {"torch": "rl", "stable_baselines3": "rl", "sb3_contrib": "rl", "pettingzoo": "marl",
          "rl_zoo3": "zoo", "ray": "ray", "tensorboard": "tb",
          "optuna": "tune", "onnxruntime": "onnx", "onnx": "onnx-export",
          "onnxscript": "onnx-export"}


def missing_extra(exc: ModuleNotFoundError, what: str = "this command") -> str | None:
    """The one-line message for an optional dependency that is not installed (``what``: who
    needs it, e.g. ``the train command``), or ``None`` if ``exc`` is about another module
    (which would be a bug)."""
    root = (exc.name or "").partition(".")[0]
    extra = EXTRAS.get(root)
    if extra is None:
        return None
    hint = (' (the CPU build of torch first: pip install "torch<2.14" --index-url '
            'https://download.pytorch.org/whl/cpu)' if extra == "rl" else "")
    return (f"{what} needs {root}, which is not installed; install the {extra} extra: "
            f'pip install "smc-gym[{extra}]"{hint}')


#: The unit of every episode metric, by name (SI; ``1`` a dimensionless ratio or share, ``-`` a
#: flag; ``{u}`` the task's actuator command unit, :func:`command_unit`). The metric functions
#: (``smc_gym.metrics``, ``smc_gym.piezo.metrics``) state units in their docstrings only and
#: ``smc_gym.tasks.TaskSpec`` has no field for them, so the command line keeps this one table,
#: by metric name as the tasks share names and units; a test checks that every metric each
#: task reports is in it.
METRIC_UNITS: dict[str, str] = {
    # tracking and force errors
    "track_rmse": "m", "track_max": "m", "pos_rmse": "m", "pos_nrmse": "1", "force_nrmse": "1",
    "force_exceed_rms": "N", "force_exceed_max": "N", "force_deficit_rms": "N",
    "force_rms": "N", "force_rmse": "N", "free_force_rms": "N", "impact_peak": "N",
    "impact_force_err": "N", "passivity_min": "J",
    # the actuator command
    "u_tv": "{u}/s", "u_tv_m": "{u}/s", "u_tv_s": "{u}/s", "u_rms": "{u}", "u_hf": "1",
    "sat_frac": "1", "sat_frac_m": "1", "sat_frac_s": "1",
    # the episode
    "contact_frac": "1", "cost": "1", "failed": "-",
}


def command_unit(task: str) -> str:
    """The unit of ``task``'s actuator command: the unit of the actuator limit its nominal model
    carries, the first field of ``TaskSpec.nominal_cls`` with a ``max`` in its name that is an
    env parameter with a unit (``u_max`` in ``unit``, ``f_max_m`` in N, ``v_max`` in V)."""
    import dataclasses

    from smc_gym.tasks import TASK_SPECS

    spec = TASK_SPECS[task]
    units = {f.name: f.metadata.get("unit", "") for f in dataclasses.fields(spec.params_cls)}
    for f in dataclasses.fields(spec.nominal_cls):
        if "max" in f.name.split("_") and units.get(f.name):
            return units[f.name]
    return "command unit"


def metric_unit(task: str, metric: str) -> str:
    """The unit of ``metric`` of ``task`` (:data:`METRIC_UNITS`; ``""`` if it has none listed,
    e.g. a controller's own diagnostic)."""
    unit = METRIC_UNITS.get(metric, "")
    return unit.replace("{u}", command_unit(task)) if "{u}" in unit else unit


def failure_text(failure: str, t_end: float | None = None) -> str:
    """``FAILED at t = 0.231 s: left the workspace |x| > x_limit`` (``""`` for no failure)."""
    if not failure:
        return ""
    at = f" at t = {t_end:.4g} s" if t_end is not None else ""
    return f"FAILED{at}: {failure}"


def failure_summary(failures: Iterable[tuple[int, str]], limit: int = 3) -> str:
    """What failed, by kind, from ``(seed, failure)`` pairs of the failed episodes:
    ``left the workspace |x| > x_limit (seeds 1000003, 1000007), non-finite state (seed 9)``."""
    by_kind: dict[str, list[int]] = {}
    for seed, failure in failures:
        by_kind.setdefault(failure or "unnamed failure", []).append(int(seed))
    parts = []
    for kind, seeds in by_kind.items():
        shown = ", ".join(str(s) for s in seeds[:limit])
        more = f" and {len(seeds) - limit} more" if len(seeds) > limit else ""
        parts.append(f"{kind} (seed{'s' if len(seeds) > 1 else ''} {shown}{more})")
    return ", ".join(parts)


class UsageError(Exception):
    """Bad user input (exit code 2); the message is one line."""


class Parser(argparse.ArgumentParser):
    """``argparse`` with one-line errors that end with where to find help."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"smc-gym: error: {message} (see `{self.prog} --help`)\n")


def seed_arg(text: str) -> int:
    """An episode seed: a decimal integer >= 0 (argparse ``type``)."""
    try:
        value = int(text, 10)
    except ValueError:
        value = -1
    if value < 0 or not text.strip().isascii():
        raise argparse.ArgumentTypeError(f"invalid seed {text!r}: expected an integer >= 0")
    return value


def overrides(items: Iterable[str], sections: tuple[str, ...] = ("env", "controller")
              ) -> dict[str, dict[str, Any]]:
    """``--set section.key=value`` items grouped by section (``ConfigError`` if malformed)."""
    return split_sections(parse_assignments(items), sections)


def check_env_keys(task: str, env_kw: Mapping[str, Any]) -> None:
    """``--set env.<key>`` must name a parameter field of ``task``: not ``scenario`` (it has
    its own option) nor another ``gym.make`` argument, which would otherwise reach
    ``gym.make`` as a duplicate or wrapper keyword."""
    from smc_gym.config import unknown_key
    from smc_gym.tasks import TASK_SPECS

    if "scenario" in env_kw:
        raise UsageError("choose the scenario with --scenario, not --set env.scenario")
    params = next(iter(TASK_SPECS[task].scenarios)).defaults
    fields = [f.name for f in dataclasses.fields(params)]
    for key in env_kw:
        if key not in fields:
            raise unknown_key(f"{task} env field", key, fields)


def output_path(path: str | None, suffixes: tuple[str, ...], what: str) -> Path | None:
    """``path`` as a ``Path`` if a file of one of ``suffixes`` can be written there.

    ``UsageError`` naming ``path`` otherwise, before any work is done.
    """
    if path is None:
        return None
    if not path or "\0" in path:
        raise UsageError(f"{what} {path!r} is not a file name")
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise UsageError(f"{what} {path!r} must end with one of {', '.join(suffixes)}")
    parent = p.parent
    try:
        name_max = os.pathconf(parent if parent.is_dir() else ".", "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    if len(os.fsencode(p.name)) > name_max:
        raise UsageError(f"{what} {path!r}: file name longer than {name_max} bytes")
    try:
        if p.is_dir():
            raise UsageError(f"{what} {path!r} is a directory; give a file name")
        if not parent.is_dir():
            problem = "is not a directory" if parent.exists() else "does not exist"
            raise UsageError(f"{what} {path!r}: directory {str(parent)!r} {problem}")
        writable = os.access(parent, os.W_OK | os.X_OK) and (
            not p.exists() or os.access(p, os.W_OK))
    except OSError as exc:  # a path the OS refuses to look at (too long, a loop, ...)
        raise UsageError(f"{what} {path!r}: {exc.strerror or exc}") from None
    if not writable:
        raise UsageError(f"{what} {path!r} is not writable")
    return p


def output_dir(path: str, what: str) -> Path:
    """Directory ``path``, created if missing; ``UsageError`` naming it if it cannot be."""
    if not path or "\0" in path:
        raise UsageError(f"{what} {path!r} is not a directory name")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"{what} {path!r} exists and is not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{what} {path!r}: cannot create it: {exc.strerror or exc}") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise UsageError(f"{what} {path!r} is not writable")
    return p


class OutputError(UsageError):
    """An output file could not be written; the message names the user's path."""


class StagedOutputs:
    """The output files of one command, all or nothing.

    ``write(path, what, writer)`` has ``writer`` fill a temporary file beside ``path``; leaving
    the ``with`` block without an exception renames every temporary into place, and any
    exception deletes them, so a command that fails (on its third file, or after writing its
    first) leaves every existing file as it was.
    """

    def __init__(self) -> None:
        self._staged: list[tuple[Path, Path]] = []

    def write(self, path: Path, what: str, writer: Callable[[str], Any]) -> None:
        from smc_gym.agents.core.io import temp_beside

        try:
            tmp = temp_beside(path)
        except OSError as exc:
            raise OutputError(f"cannot write {what} {str(path)!r}: "
                              f"{exc.strerror or exc}") from None
        self._staged.append((tmp, path))
        try:
            writer(str(tmp))
        except OSError as exc:
            raise OutputError(f"cannot write {what} {str(path)!r}: "
                              f"{exc.strerror or exc}") from None

    def commit(self) -> None:
        from smc_gym.agents.core.io import move_into_place

        try:
            for tmp, path in self._staged:
                try:
                    move_into_place(tmp, path)
                except OSError as exc:
                    raise OutputError(f"cannot write {str(path)!r}: {exc.strerror or exc}"
                                      ) from None
        finally:
            self.discard()

    def discard(self) -> None:
        for tmp, _ in self._staged:
            tmp.unlink(missing_ok=True)
        self._staged.clear()

    def __enter__(self) -> StagedOutputs:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.discard()


def fmt(v: Any) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def format_table(rows: list[dict[str, Any]], columns: list[str]) -> str:
    cells = [[fmt(r.get(c)) for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    line = "  ".join(c.ljust(w) for c, w in zip(columns, widths))
    sep = "  ".join("-" * w for w in widths)
    body = ["  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join([line, sep, *body])


__all__ = ["EXIT_FAILURE", "EXIT_OK", "EXIT_USAGE", "METRIC_UNITS", "ConfigError", "OutputError",
           "Parser", "StagedOutputs", "UsageError", "check_env_keys", "command_unit",
           "failure_summary", "failure_text", "format_table", "metric_unit", "output_dir",
           "output_path", "overrides", "seed_arg"]
