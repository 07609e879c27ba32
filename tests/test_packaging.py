"""The wheel holds the whole source tree, under the installed names.

The source folders ``smc_gym/``, ``baselines/`` and ``agents/`` install as ``smc_gym``,
``smc_gym.baselines`` and ``smc_gym.agents`` (pyproject's ``package-dir``), and
``[tool.setuptools] packages`` lists the packages by hand (``packages.find`` cannot add the
``smc_gym.`` prefix). So these tests walk the folders and check that the configuration covers
every package (a folder with an ``__init__.py``) and every file: every module, and every other
file beside them (the shipped agents, the benchmark configs, the train defaults; the code reads
them next to itself, through ``Path(__file__)``). setuptools itself says what its ``build_py``
would put in the wheel, in this process and without building anything.

Run as a script on built distributions, it checks the real files (scripts/wheel_smoke.sh)::

    python tests/test_packaging.py dist/smc_gym-0.1.0-py3-none-any.whl dist/smc_gym-0.1.0.tar.gz

The script mode needs the standard library only.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: source folder -> installed package (design.md, "Layout")
SOURCE_ROOTS = {"smc_gym": "smc_gym", "baselines": "smc_gym.baselines",
                "agents": "smc_gym.agents"}
#: Python's caches (numba's ``cache=True`` files live in ``__pycache__`` too): never shipped
CACHE_DIRS = {"__pycache__"}
CACHE_SUFFIXES = (".pyc", ".pyo")


def _pyproject() -> dict:
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _walk(top: Path):
    """``(folder, file names)`` of ``top`` and its subfolders, caches left out, in a fixed
    order."""
    for folder, dirs, files in os.walk(top):
        dirs[:] = sorted(d for d in dirs if d not in CACHE_DIRS)
        yield Path(folder), sorted(f for f in files if not f.endswith(CACHE_SUFFIXES))


def source_packages(root: Path = ROOT) -> dict[str, Path]:
    """Installed package name -> source folder, for every folder with an ``__init__.py``."""
    out = {}
    for src, pkg in SOURCE_ROOTS.items():
        for folder, files in _walk(root / src):
            if "__init__.py" in files:
                rel = folder.relative_to(root / src).parts
                out[".".join((pkg, *rel))] = folder
    return out


def source_files(root: Path = ROOT) -> dict[str, Path]:
    """Path inside the wheel (``smc_gym/agents/cli/list.py``) -> source file, for every file
    of the source folders: what a complete wheel holds, nothing more and nothing less."""
    out = {}
    for src, pkg in SOURCE_ROOTS.items():
        base = pkg.replace(".", "/")
        for folder, files in _walk(root / src):
            rel = folder.relative_to(root / src)
            for name in files:
                out[(Path(base) / rel / name).as_posix()] = folder / name
    return out


def configured_files(root: Path = ROOT) -> set[str]:
    """The paths setuptools' ``build_py`` would write into the wheel from pyproject.toml (its
    modules and package data), computed in this process: nothing is built or written."""
    from setuptools.dist import Distribution

    cwd = os.getcwd()
    os.chdir(root)  # build_py takes the package folders relative to the working directory
    try:
        dist = Distribution({"script_name": "setup.py"})
        dist.parse_config_files(["pyproject.toml"])
        cmd = dist.get_command_obj("build_py")
        cmd.ensure_finalized()
        out = {f"{pkg.replace('.', '/')}/{mod}.py" for pkg, mod, _ in cmd.find_all_modules()}
        for pkg, _src, _build, names in cmd.data_files:
            out |= {f"{pkg.replace('.', '/')}/{Path(n).as_posix()}" for n in names}
    finally:
        os.chdir(cwd)
    return out


def _diff(expected: set[str], got: set[str], what: str, limit: int = 15) -> list[str]:
    lines = []
    for label, names in (("missing from", sorted(expected - got)),
                         ("not in the source tree but in", sorted(got - expected))):
        if names:
            more = f" (and {len(names) - limit} more)" if len(names) > limit else ""
            lines.append(f"{len(names)} files {label} {what}: {', '.join(names[:limit])}{more}")
    return lines


# -- the configuration ---------------------------------------------------------------------------

def test_package_dir_is_the_layout():
    cfg = _pyproject()["tool"]["setuptools"]
    assert cfg["package-dir"] == {pkg: src for src, pkg in SOURCE_ROOTS.items() if src != pkg}


def test_packages_are_the_package_folders():
    listed = _pyproject()["tool"]["setuptools"]["packages"]
    assert len(listed) == len(set(listed)), "pyproject.toml lists a package twice"
    found = source_packages()
    missing, stale = sorted(set(found) - set(listed)), sorted(set(listed) - set(found))
    assert not missing and not stale, (
        f"pyproject.toml [tool.setuptools] packages: add {missing}, remove {stale} (a package is "
        f"a folder with an __init__.py under {', '.join(f'{s}/' for s in SOURCE_ROOTS)})")


def test_every_folder_of_modules_is_a_package():
    """A folder of modules without ``__init__.py`` imports from the checkout (a namespace
    package) but is not in the list, so the wheel would drop it without a word."""
    bare = []
    for src in SOURCE_ROOTS:
        for folder, files in _walk(ROOT / src):
            if any(f.endswith(".py") for f in files) and "__init__.py" not in files:
                bare.append(folder.relative_to(ROOT).as_posix())
    assert not bare, f"folders of modules without an __init__.py: {bare}"


def test_links_point_at_files():
    """The shipped benchmark configs and the train defaults are links into configs/; the sdist
    and the wheel hold copies of their targets, so a dangling link is a missing file."""
    dangling = [p.relative_to(ROOT).as_posix() for p in source_files().values()
                if p.is_symlink() and not p.resolve().is_file()]
    assert not dangling, f"links to nothing: {dangling}"


def test_the_wheel_would_hold_every_source_file():
    expected = set(source_files())
    assert any(p.endswith(".zip") for p in expected)  # the shipped agents were found
    problems = _diff(expected, configured_files(), "what pyproject.toml puts in the wheel")
    assert not problems, ("\n".join(problems) + "\nfix [tool.setuptools] packages or "
                          "package-data in pyproject.toml")


def test_the_data_read_at_run_time_is_in_a_package_folder():
    """What the code reads beside itself (``Path(__file__)``) lies in a package folder, so the
    test above covers it; a file outside them would not be in the wheel at all."""
    from smc_gym.agents.benchmark import config as suite
    from smc_gym.agents.learning import config

    agents = ROOT / "agents"
    assert suite.SHIPPED_DIR == agents / "shipped"
    assert suite.BENCHMARKS_DIR == agents / "benchmark" / "configs"
    assert suite.shipped_agents() and suite.shipped_benchmarks()
    # DEFAULTS_PATH is resolved, so in the checkout it names the link's target
    assert config.DEFAULTS_PATH == (agents / "learning" / "train_defaults.yaml").resolve()


# -- script mode: the built distributions --------------------------------------------------------

def check_wheel(wheel: Path) -> list[str]:
    import zipfile

    with zipfile.ZipFile(wheel) as z:
        names = {n for n in z.namelist() if not n.endswith("/")}
        info = [n for n in names if n.endswith(".dist-info/entry_points.txt")]
        entry = z.read(info[0]).decode() if info else ""
    files = {n for n in names if not n.split("/")[0].endswith(".dist-info")}
    problems = _diff(set(source_files()), files, wheel.name)
    if "smc-gym = smc_gym.agents.cli:main" not in entry:
        problems.append(f"{wheel.name}: no console script smc-gym = smc_gym.agents.cli:main")
    return problems


def check_sdist(sdist: Path) -> list[str]:
    """The sdist holds every source file as a regular file (a link's target is copied: a link
    would point outside the sdist), and the files a build needs."""
    import tarfile

    with tarfile.open(sdist) as t:
        members = {m.name.split("/", 1)[1]: m for m in t.getmembers() if "/" in m.name}
    need = {p.relative_to(ROOT).as_posix() for p in source_files().values()}
    need |= {"pyproject.toml", "README.md", "LICENSE"}
    problems = _diff(need, set(members) & need, sdist.name)
    links = sorted(n for n in need & set(members) if not members[n].isfile())
    if links:
        problems.append(f"{sdist.name}: not regular files: {links[:15]}")
    return problems


def summary() -> str:
    files = source_files()
    lines = []
    for pkg in SOURCE_ROOTS.values():
        base = pkg.replace(".", "/") + "/"
        own = [p for p in files if p.startswith(base)
               and not any(p.startswith(o.replace(".", "/") + "/")
                           for o in SOURCE_ROOTS.values() if o != pkg and o.startswith(pkg))]
        py = [p for p in own if p.endswith(".py")]
        data = sorted(p for p in own if not p.endswith(".py"))
        shipped = [p for p in data if p.startswith("smc_gym/agents/shipped/")]
        others = [p.removeprefix(base) for p in data if p not in shipped]
        agents = sorted({p.split("/")[3] for p in shipped})
        lines.append(f"  {pkg}: {len(py)} modules, {len(data)} data files"
                     + (f" ({len(shipped)} in shipped/: {len(agents)} agents)" if shipped else "")
                     + (f"; {', '.join(others)}" if others else ""))
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    if not argv:
        print("usage: python tests/test_packaging.py WHEEL [SDIST]", file=sys.stderr)
        return 2
    problems = []
    for arg in map(Path, argv):
        if arg.suffix == ".whl":
            problems += check_wheel(arg)
        elif arg.name.endswith(".tar.gz"):
            problems += check_sdist(arg)
        else:
            problems.append(f"neither a wheel nor an sdist: {arg}")
    if problems:
        print("\n".join(problems), file=sys.stderr)
        return 1
    packages = source_packages()
    print(f"{', '.join(a.name for a in map(Path, argv))}: {len(source_files())} files, "
          f"{len(packages)} packages, as in the source tree:\n{summary()}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
