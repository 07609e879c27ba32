"""The layout shows the architecture: imports point one way (``smc_gym`` <- ``baselines`` <-
``agents.core`` <- ``agents.learning`` / ``agents.claims`` <- ``agents.benchmark`` <-
``agents.cli``), no module imports itself back through others (lazy imports included), and no
code outside a task's package branches on a task's name."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: installed package -> folder
FOLDERS = {"smc_gym.baselines": ROOT / "baselines", "smc_gym.agents": ROOT / "agents",
           "smc_gym": ROOT / "smc_gym"}
#: room -> rooms it may import (besides itself); the order of the architecture
ALLOWED = {
    "smc_gym": set(),
    "smc_gym.baselines": {"smc_gym"},
    "smc_gym.agents.core": {"smc_gym", "smc_gym.baselines"},
    "smc_gym.agents.learning": {"smc_gym", "smc_gym.baselines", "smc_gym.agents.core"},
    "smc_gym.agents.claims": {"smc_gym", "smc_gym.baselines", "smc_gym.agents.core"},
    "smc_gym.agents.benchmark": {"smc_gym", "smc_gym.baselines", "smc_gym.agents.core",
                                 "smc_gym.agents.learning", "smc_gym.agents.claims"},
    "smc_gym.agents.cli": {"smc_gym", "smc_gym.baselines", "smc_gym.agents.core",
                           "smc_gym.agents.learning", "smc_gym.agents.claims",
                           "smc_gym.agents.benchmark", "smc_gym.agents"},
    "smc_gym.agents": set(),
}


def _modules() -> dict[str, Path]:
    out = {}
    for pkg, folder in FOLDERS.items():
        for path in folder.rglob("*.py"):
            rel = path.relative_to(folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            name = ".".join([pkg, *parts])
            if pkg == "smc_gym" and name.startswith(("smc_gym.baselines", "smc_gym.agents")):
                continue
            out[name] = path
    return out


MODULES = _modules()


def _room(module: str) -> str:
    for room in sorted(ALLOWED, key=len, reverse=True):
        if module == room or module.startswith(room + "."):
            return room
    raise AssertionError(module)


def _imports(module: str, path: Path) -> set[str]:
    """Every project module ``module`` imports, at module level or inside a function."""
    out: set[str] = set()
    is_pkg = path.name == "__init__.py"
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = module.split(".")
                pkg = pkg if is_pkg else pkg[:-1]
                pkg = pkg[:len(pkg) - node.level + 1]
                base = ".".join(pkg + ([base] if base else []))
            names = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        for n in names:
            while n and n not in MODULES:
                n = n.rpartition(".")[0]
            if n and n != module:
                out.add(n)
    return out


GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}


#: what the repository's top level holds: the rooms, their configs, docs, examples and tests,
#: the files a checkout needs, and the saved state of the studies under way (studies/, so a
#: fresh clone resumes them); a run's log or output left there is not committed
TOP_LEVEL = {".ci", ".gitignore", "LICENSE", "Makefile", "README.md", "agents", "baselines",
             "configs", "docs", "examples", "pyproject.toml", "scripts", "smc_gym", "studies",
             "tests"}


def test_the_top_level_holds_only_what_a_checkout_needs():
    import subprocess

    root = Path(__file__).resolve().parents[1]
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=root, capture_output=True,
                             text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    files = [f for f in out.split("\0") if f]
    assert {f.split("/")[0] for f in files} <= TOP_LEVEL


def test_the_layout_has_the_rooms_it_documents():
    rooms = {_room(m) for m in MODULES}
    assert rooms == set(ALLOWED)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_point_one_way(module):
    room = _room(module)
    for dep in GRAPH[module]:
        dep_room = _room(dep)
        if dep_room == room or dep in ("smc_gym", "smc_gym.agents"):
            continue  # a package's own __init__ (registration) is not a room of its own
        assert dep_room in ALLOWED[room], f"{module} imports {dep} ({room} -> {dep_room})"


def test_no_import_cycles():
    # Tarjan's strongly connected components over every import, lazy ones included
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in GRAPH[v]:
            if w in ("smc_gym", "smc_gym.agents"):
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert not cycles, cycles


#: a task's name as a string literal compared or looked up outside the task's own files
_NAME = r"""["'](contact|bilateral)["']"""
_BRANCH = re.compile(rf"(==|!=|\bin\b)\s*\(?\s*{_NAME}|{_NAME}\s*:")


@pytest.mark.parametrize("folder", ["agents", "baselines/__init__.py", "smc_gym/tasks.py"])
def test_no_code_outside_a_task_branches_on_its_name(folder):
    path = ROOT / folder
    files = [path] if path.is_file() else sorted(path.rglob("*.py"))
    hits = []
    for f in files:
        for i, line in enumerate(f.read_text().splitlines(), 1):
            code = line.split("#", 1)[0]
            if _BRANCH.search(code):
                hits.append(f"{f.relative_to(ROOT)}:{i}: {line.strip()}")
    allowed = {"baselines/__init__.py", "smc_gym/tasks.py"}  # the registries themselves
    hits = [h for h in hits if h.split(":")[0] not in allowed]
    assert not hits, hits


def test_registered_ids_work_beside_a_users_own_agents_and_baselines(tmp_path):
    # a research folder with packages of these common names must not shadow the installed ones
    import subprocess
    import sys

    for name in ("agents", "baselines"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "__init__.py").write_text("MINE = True\n")
    code = ("import agents, baselines, gymnasium as gym, smc_gym\n"
            "assert agents.MINE and baselines.MINE\n"
            "for i in ('smc_gym/Contact1DResidual-v0', 'smc_gym/Bilateral1DResidual-v0'):\n"
            "    gym.make(i).reset(seed=0)\n"
            "    gym.make_vec(i, num_envs=2).reset(seed=0)\n"
            "from smc_gym.agents.core.rollout import run_episode\n"
            "t = run_episode('contact', 'smc', 'nominal', 0, {'time_limit': 0.01})\n"
            "print(t.meta['task'])\n")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0 and p.stdout.strip() == "contact", p.stderr


def test_env_registration_is_derived_from_the_task_table(monkeypatch):
    """A task's Gymnasium ids come from its TASK_SPECS entry alone: its env, native vector env
    and two hybrids, with entry points named after the env id."""
    import dataclasses

    import gymnasium as gym

    from smc_gym import tasks

    for task, spec in tasks.TASK_SPECS.items():
        name = tasks.env_name(spec)
        reg = gym.registry[spec.env_id]
        assert reg.entry_point == f"smc_gym.{task}.env:{name}Env"
        assert reg.vector_entry_point == f"smc_gym.{task}.vector_env:{name}VectorEnv"
        for kind, _ in tasks.HYBRIDS:
            assert gym.registry[f"smc_gym/{name}{kind}-v0"].kwargs == {"task": task}
    # one more entry in the table is one more set of ids, with no other edit
    extra = dataclasses.replace(tasks.TASK_SPECS["contact"], name="contact",
                                env_id="smc_gym/Other1D-v0")
    monkeypatch.setitem(tasks.TASK_SPECS, "contact", extra)
    for new in ("smc_gym/Other1D-v0", "smc_gym/Other1DResidual-v0",
                "smc_gym/Other1DScheduled-v0"):
        monkeypatch.delitem(gym.registry, new, raising=False)
    tasks.register_envs()
    try:
        assert gym.registry["smc_gym/Other1D-v0"].entry_point == "smc_gym.contact.env:Other1DEnv"
        assert gym.registry["smc_gym/Other1DScheduled-v0"].kwargs == {"task": "contact"}
    finally:
        for new in ("smc_gym/Other1D-v0", "smc_gym/Other1DResidual-v0",
                    "smc_gym/Other1DScheduled-v0"):
            gym.registry.pop(new, None)
