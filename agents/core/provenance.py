"""What a result depends on, as one digest: the source of the modules its code imports.

A stored cell, a cached baseline evaluation or a finished training run is reused only while
the code that computed it is unchanged. "The code" is read off the import graph, not off whole
folders, so an edit reaches only what it can change:

- a task's episodes depend on the modules reachable from the rollout engine, the task's
  package (``smc_gym.<task>``) and its controllers (``smc_gym.baselines.<task>``). The
  packages of the *other* tasks are left out (``smc_gym.tasks`` and the controller registry
  import every task, but run none of the others' code), unless the task's own modules import
  them (the piezo SMC is the contact SMC's compiled law, so piezo depends on
  ``smc_gym.baselines.contact``);
- modules that only describe a result (:data:`REPORT_ONLY`: the verdict statistics, the
  plots) are left out: they never change an episode or a trained model;
- every ``import`` in a module counts, lazy ones inside functions included.

The digest hashes each module's name (the same in a checkout and in the wheel) and its bytes,
plus the versions of the libraries that compute episodes (:func:`smc_gym.agents.core.io.
versions`).
"""

from __future__ import annotations

import ast
import hashlib
import json
import sys
from collections.abc import Iterable, Mapping
from functools import cache
from pathlib import Path

import smc_gym

#: modules whose edits change what is written about a result, never the result itself
REPORT_ONLY = ("smc_gym.agents.core.stats",)
#: module names ending so only draw (``smc_gym.contact.plot``, ``smc_gym.agents.core.plots``)
_DRAWING = ("plot", "plots")

#: what a task's episodes run: the engine, the task's envs, its controllers and their registry
EPISODE_ROOTS = ("smc_gym.agents.core.rollout", "smc_gym.tasks", "smc_gym.baselines",
                 "smc_gym.{task}", "smc_gym.{task}.env", "smc_gym.{task}.vector_env",
                 "smc_gym.baselines.{task}")
#: what trains a run and what loads it back as a controller
LEARNING_ROOTS = ("smc_gym.agents.learning.train", "smc_gym.agents.learning.refs",
                  "smc_gym.agents.learning.policy")


@cache
def _package_dirs() -> dict[str, Path]:
    """Where each top package lives: ``smc_gym.baselines`` and ``smc_gym.agents`` are folders
    of their own in a checkout and inside ``smc_gym`` in the wheel."""
    import smc_gym.agents
    import smc_gym.baselines

    return {"smc_gym.baselines": Path(smc_gym.baselines.__file__).parent,
            "smc_gym.agents": Path(smc_gym.agents.__file__).parent,
            "smc_gym": Path(smc_gym.__file__).parent}


def module_file(name: str) -> Path | None:
    """The source file of module ``name`` of this project, or ``None`` (not a module: an
    attribute in ``from m import x``, or outside the project)."""
    for prefix, folder in _package_dirs().items():  # the longest prefix first
        if name == prefix or name.startswith(prefix + "."):
            rest = name[len(prefix):].lstrip(".").split(".") if name != prefix else []
            base = folder.joinpath(*rest)
            for candidate in (base / "__init__.py", base.with_suffix(".py")):
                if rest or candidate.name == "__init__.py":
                    if candidate.is_file():
                        return candidate
            return None
    return None


def _imports(name: str, path: Path) -> set[str]:
    """Every project module ``name`` imports (at module level or inside a function)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_bytes(), filename=str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1])
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module or ""
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)
    return {m for m in out if m == "smc_gym" or m.startswith("smc_gym.")}


def _parents(name: str) -> list[str]:
    """The packages Python imports before ``name`` (their ``__init__`` runs first)."""
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def task_of(name: str) -> str | None:
    """The task a module belongs to (``smc_gym.contact.physics``, ``smc_gym.baselines.piezo``),
    or ``None`` for shared code."""
    for task in smc_gym.TASKS:
        for prefix in (f"smc_gym.{task}", f"smc_gym.baselines.{task}"):
            if name == prefix or name.startswith(prefix + "."):
                return task
    return None


def _left_out(name: str) -> bool:
    return name in REPORT_ONLY or name.rpartition(".")[2] in _DRAWING


def module_closure(roots: Iterable[str], task: str | None = None) -> dict[str, Path]:
    """The project modules ``roots`` import, transitively, with their files. With ``task``, an
    import from shared code into another task's package is not followed (see the module
    docstring); an import from task code is."""
    found: dict[str, Path] = {}
    stack = [(r, None) for r in roots]
    while stack:
        name, importer = stack.pop()
        if name in found or _left_out(name):
            continue
        owner = task_of(name)
        if task is not None and owner not in (None, task) and task_of(importer or "") is None:
            continue  # shared code (the registries) naming another task
        path = module_file(name)
        if path is None:
            continue
        found[name] = path
        stack.extend((p, importer) for p in _parents(name))
        stack.extend((m, name) for m in _imports(name, path))
    return found


#: the bytes of each imported module's file as this process first read them for a digest
_READ: dict[Path, bytes] = {}


def _source_bytes(name: str, path: Path) -> bytes:
    """A module's bytes for the digest. For a module this process has imported from ``path``:
    the bytes the first digest read, kept for the process's life, so that a file edited while
    a long run goes on does not stamp that run's results with code it is not running. Other
    files (not imported, or another copy) are read as they are now."""
    module = sys.modules.get(name)
    loaded = getattr(module, "__file__", None) if module is not None else None
    if loaded is None or Path(loaded).resolve() != path.resolve():
        return path.read_bytes()
    key = path.resolve()
    if key not in _READ:
        _READ[key] = path.read_bytes()
    return _READ[key]


def source_digest(modules: Mapping[str, Path], extra: Mapping[str, str] | None = None) -> str:
    """A 16-hex digest of the modules' names and bytes, the versions of the libraries that
    compute episodes and ``extra`` (more versions)."""
    from smc_gym.agents.core.io import versions

    h = hashlib.sha256()
    for name in sorted(modules):
        h.update(name.encode() + b"\0")
        h.update(_source_bytes(name, modules[name]))
    h.update(json.dumps({**versions(), **(extra or {})}, sort_keys=True).encode())
    return h.hexdigest()[:16]


def roots_for(task: str | None, roots: Iterable[str] = EPISODE_ROOTS) -> list[str]:
    """``roots`` with ``{task}`` filled in (every task's when ``task`` is ``None``)."""
    tasks = smc_gym.TASKS if task is None else (task,)
    return sorted({r.format(task=t) for r in roots for t in tasks})
