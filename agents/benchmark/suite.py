"""The benchmark: does a learned controller beat the SMC here, how sure are we, what did it cost?

    smc-gym benchmark configs/benchmark/quick.yaml [--jobs 2] [--executor ray --address auto]

A benchmark config names **entries** (baselines, shipped agents, run folders, train configs
trained on demand and outside policies), **suites** (task, scenario, env overrides, episodes),
**sweeps** (one parameter at a time, for degradation curves) and the paper's **claims** to
reproduce. Reading order of a run:

1. :func:`load_config` validates the YAML (one-line errors, like every config) and resolves
   every entry to its strata: one per training seed of a learned entry (a baseline has one);
2. the work is a list of independent **cells** (:func:`run_cell`): train one config with one
   seed, evaluate one stratum on one suite (or one sweep point) on the fixed evaluation seeds,
   or measure one claim. Cells run on an executor (:mod:`smc_gym.agents.core.executors`: a
   local process
   pool, or Ray), each in a fresh process state with one torch thread, so the same config gives
   the same numbers, bit for bit, on either. A finished cell is stored in
   ``results/<name>/cells/`` and a rerun resumes from it; a cell that fails is reported with its
   error and the others finish;
3. :func:`aggregate` scores every (entry, suite) against the reference (the SMC) on the same
   seeds with :mod:`smc_gym.agents.core.stats` (geometric mean of ``cost_SMC / cost_entry`` with a
   95 %
   paired bootstrap interval, two-level over training seeds; share of seeds won; failures and
   the ratio of mean costs), and makes each table (a task's suites, a sweep) one Holm family
   for the verdicts better / worse / no difference / n = 1; :func:`rival_rows` scores every
   learned entry against each of the config's ``rivals`` the same way, one family per task;
4. :mod:`smc_gym.agents.benchmark.report` writes ``results.json``, ``results.csv``, ``results.md``
and the plots.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import jsonschema

from smc_gym.agents.core.seeds import MAX_BENCHMARK_TRAIN_SEED
from smc_gym.config import ConfigError, read_yaml
from smc_gym.metrics import COST_BOUND
from smc_gym.tasks import TASK_SPECS

SCHEMA_VERSION = 1
#: where the shipped agents live (run folders inside the installed package)
SHIPPED_DIR = Path(__file__).resolve().parent.parent / "shipped"
#: the shipped benchmark configs (``configs/benchmark/*.yaml``, also inside the installed
#: package), so ``smc-gym benchmark quick`` works without a clone
BENCHMARKS_DIR = Path(__file__).resolve().parent / "configs"
#: the claims of ``smc_gym.agents.claims.paper.CLAIM_FUNCTIONS`` (literal so that loading a config
#: does not import the claims; tests/test_benchmark.py holds the two equal)
CLAIMS = ("fig3", "fig5", "fig7", "sec2.3", "sec2.4")
MIN_EPISODES = 10

_env = {"type": "object"}
_SUITE = {"type": "object", "additionalProperties": False, "required": ["task", "scenario"],
          "properties": {
              "name": {"type": "string", "pattern": r"^[A-Za-z0-9][A-Za-z0-9_.+-]{0,63}$"},
              "task": {"enum": list(TASK_SPECS)},
              "scenario": {"type": "string", "minLength": 1},
              "env": _env,
              "episodes": {"type": "integer", "minimum": MIN_EPISODES, "maximum": 1000}}}
_SWEEP = {"type": "object", "additionalProperties": False,
          "required": ["task", "scenario", "field", "values"],
          "properties": {
              "task": {"enum": list(TASK_SPECS)},
              "scenario": {"type": "string", "minLength": 1},
              "field": {"type": "string", "minLength": 1},
              "values": {"type": "array", "minItems": 2, "maxItems": 20},
              "train_range": {"type": "array", "items": {"type": "number"}, "minItems": 2,
                              "maxItems": 2},
              "env": _env,
              "episodes": {"type": "integer", "minimum": MIN_EPISODES, "maximum": 1000}}}
_ENTRY = {"type": "object", "additionalProperties": False, "properties": {
    "baseline": {"type": "string", "minLength": 1},
    "agent": {"type": "string", "minLength": 1},
    "run": {"oneOf": [{"type": "string", "minLength": 1},
                      {"type": "array", "items": {"type": "string", "minLength": 1},
                       "minItems": 1}]},
    "train": {"type": "string", "minLength": 1},
    # an outside policy: module:callable or a policy file with its sidecar
    # (smc_gym.agents.learning.outside); ``task`` is needed for a callable, checked for a file
    "policy": {"type": "string", "minLength": 1},
    "task": {"enum": list(TASK_SPECS)},
    # training seeds above MAX_BENCHMARK_TRAIN_SEED are the tuning trials'
    "seeds": {"type": "array", "items": {"type": "integer", "minimum": 0,
                                         "maximum": MAX_BENCHMARK_TRAIN_SEED},
              "minItems": 1, "uniqueItems": True},
    "set": {"type": "array", "items": {"type": "string"}},
    "label": {"type": "string", "minLength": 1, "maxLength": 64},
}}
SCHEMA: dict[str, Any] = {
    "type": "object", "additionalProperties": False, "required": ["name", "entries"],
    "properties": {
        "name": {"type": "string", "pattern": r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"},
        "description": {"type": "string"},
        "reference": {"type": "string", "minLength": 1},
        "episodes": {"type": "integer", "minimum": MIN_EPISODES, "maximum": 1000},
        "entries": {"type": "array", "items": _ENTRY},
        "suites": {"type": "array", "items": _SUITE},
        "sweeps": {"type": "array", "items": _SWEEP},
        "claims": {"type": "array", "items": {"enum": list(CLAIMS)}, "uniqueItems": True},
        "timeseries": {"type": "boolean"},
        # labels of baseline entries (a re-tuned SMC, say) that every learned entry is also
        # tested against head to head, on the same seeds
        "rivals": {"type": "array", "items": {"type": "string", "minLength": 1},
                   "uniqueItems": True},
    },
}
DEFAULTS = {"description": "", "reference": "smc", "episodes": 100, "suites": [], "sweeps": [],
            "claims": [], "timeseries": True, "rivals": []}


# --- config --------------------------------------------------------------------------------------

def _validate(raw: Any) -> None:
    from smc_gym.agents.learning.config import _one_line

    validator = jsonschema.Draft202012Validator(SCHEMA)
    errors = sorted(validator.iter_errors(raw), key=lambda e: (len(e.absolute_path), e.path))
    if errors:
        raise ConfigError(_one_line(errors[0], SCHEMA))


def shipped_agents() -> list[str]:
    """Names of the agents shipped inside the package (``agents/shipped/<name>/<seed>/``)."""
    if not SHIPPED_DIR.is_dir():
        return []
    return sorted(p.name for p in SHIPPED_DIR.iterdir() if p.is_dir() and shipped_runs(p.name))


def shipped_runs(name: str) -> list[Path]:
    """The run folders of a shipped agent, one per training seed (``agents/shipped/<name>/
    <seed>/``), in seed order."""
    root = SHIPPED_DIR / name
    if not root.is_dir():
        return []
    return sorted((p for p in root.iterdir()
                   if p.name.isdigit() and (p / "config.yaml").is_file()),
                  key=lambda p: int(p.name))


def _resolve_path(ref: str, base: Path) -> Path:
    """A path of the config: as given if it exists (relative to the working directory), else
    relative to the config file's folder."""
    p = Path(ref)
    return p if p.is_absolute() or p.exists() else base / p


def _entry(raw: Mapping[str, Any], i: int, base: Path, runs_dir: Path) -> dict[str, Any]:
    """One entry resolved to ``{label, kind, task(s), strata}``; a stratum is
    ``{"ref": baseline name, run folder or pinned outside policy, "seed": training seed or
    None, "train": ...}``."""
    from smc_gym.agents.learning.policy import read_run_config
    from smc_gym.baselines import CONTROLLERS

    kinds = [k for k in ("baseline", "agent", "run", "train", "policy") if k in raw]
    where = f"entries[{i}]"
    if len(kinds) != 1:
        raise ConfigError(f"{where}: give exactly one of baseline, agent, run, train, policy; "
                          f"got {', '.join(kinds) or 'none'}")
    kind = kinds[0]
    if kind not in ("train", "agent") and "seeds" in raw:
        raise ConfigError(f"{where}: seeds apply to train and agent entries only")
    if kind not in ("train", "baseline") and "set" in raw:
        raise ConfigError(f"{where}: set applies to train entries (config keys) and baseline "
                          f"entries (controller.<field>=value) only")
    if kind not in ("policy", "baseline") and "task" in raw:
        raise ConfigError(f"{where}: task applies to policy and baseline entries only (a run "
                          f"runs on its config's task)")
    if kind == "policy":
        return _policy_entry(raw, where, base)
    if kind == "baseline":
        name = raw["baseline"]
        tasks = [t for t in TASK_SPECS if name in CONTROLLERS[t]]
        if not tasks:
            accepted = sorted({n for t in CONTROLLERS.values() for n in t})
            raise ConfigError(f"{where}: unknown baseline {name!r}; accepted: "
                              f"{', '.join(accepted)}")
        if "task" in raw:
            if raw["task"] not in tasks:
                raise ConfigError(f"{where}: baseline {name!r} has no task {raw['task']!r}; "
                                  f"accepted: {', '.join(tasks)}")
            tasks = [raw["task"]]
        stratum: dict[str, Any] = {"ref": name, "seed": None}
        if raw.get("set"):  # a tuned baseline: smc-gym tune writes such an entry as best.yaml
            if len(tasks) != 1:
                raise ConfigError(f"{where}: controller overrides are fields of one task's "
                                  f"{name!r}; name it with task: ({', '.join(tasks)})")
            stratum["controller"] = _controller_set(raw["set"], name, tasks, where)
        return {"label": raw.get("label", name), "kind": kind, "tasks": tasks,
                "strata": [stratum]}
    if kind == "agent":
        name = raw["agent"]
        if name not in shipped_agents():
            raise ConfigError(f"{where}: unknown shipped agent {name!r}; accepted: "
                              f"{', '.join(shipped_agents()) or 'none shipped'}")
        runs = {read_run_config(p)["train"]["seed"]: p for p in shipped_runs(name)}
        seeds = raw.get("seeds", sorted(runs))
        missing = [s for s in seeds if s not in runs]
        if missing:
            raise ConfigError(f"{where}: shipped agent {name!r} has no training seed "
                              f"{missing[0]}; accepted: {', '.join(map(str, sorted(runs)))}")
        cfg = read_run_config(runs[seeds[0]])
        return {"label": raw.get("label", name), "kind": kind, "tasks": [cfg["task"]],
                "strata": [{"ref": str(runs[s]), "seed": s} for s in seeds]}
    if kind == "run":
        refs = raw["run"] if isinstance(raw["run"], list) else [raw["run"]]
        strata, tasks, names = [], set(), set()
        for ref in refs:
            p = _resolve_path(ref, base)
            cfg = read_run_config(p)  # a one-line error if it is not a run folder
            tasks.add(cfg["task"])
            names.add(cfg["name"])
            strata.append({"ref": _as_path(str(p)), "seed": cfg["train"]["seed"]})
        if len(tasks) != 1:
            raise ConfigError(f"{where}: the run folders of one entry must share a task")
        return {"label": raw.get("label", "/".join(sorted(names))), "kind": kind,
                "tasks": sorted(tasks), "strata": strata}
    from smc_gym.agents.learning import config as train_config
    from smc_gym.agents.learning.train import run_dir_for

    path = _resolve_path(raw["train"], base)
    sets = list(raw.get("set", []))
    cfg = train_config.load(path, sets)
    seeds = raw.get("seeds", [cfg["train"]["seed"]])
    strata = []
    for s in seeds:
        c = train_config.load(path, [*sets, f"train.seed={s}"])
        strata.append({"ref": str(run_dir_for(c, runs_dir)), "seed": s,
                       "train": {"config": str(path), "set": [*sets, f"train.seed={s}"]}})
    return {"label": raw.get("label", cfg["name"]), "kind": kind, "tasks": [cfg["task"]],
            "strata": strata}


def _as_path(ref: str) -> str:
    """A folder written as a path (``./smc``), so that a reference never reads as the baseline
    of the same name (``smc_gym.agents.learning.refs``)."""
    from smc_gym.agents.learning.refs import is_bare

    return f".{os.sep}{ref}" if is_bare(ref) else ref


def _policy_entry(raw: Mapping[str, Any], where: str, base: Path) -> dict[str, Any]:
    """An outside policy, loaded (and a file probed) now so that a bad one is a config error;
    its stratum is the reference pinned to the content it was loaded from, so the stored cells
    of an earlier file never stand for a new one."""
    from smc_gym.agents.learning import outside

    ref, task = raw["policy"], raw.get("task")
    try:
        if outside.is_callable_ref(ref):
            if task is None:
                raise ConfigError(f"policy {ref!r} is a module:callable and needs task (one "
                                  f"of {', '.join(TASK_SPECS)})")
            pinned, label = outside.pin_callable(ref), outside.split_pin(ref)[0]
        elif outside.is_file_ref(ref):
            policy = outside.load_policy_file(_resolve_path(outside.split_pin(ref)[0], base),
                                              task)
            pinned, label, task = policy.pinned, policy.path.name, policy.task
        else:
            raise ConfigError(f"policy {ref!r} is neither module:callable nor a policy file "
                              f"({', '.join(outside.POLICY_SUFFIXES)})")
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    return {"label": raw.get("label", label), "kind": "policy", "tasks": [task],
            "strata": [{"ref": pinned, "seed": None}]}


def _controller_set(sets: list[str], name: str, tasks: list[str], where: str
                    ) -> dict[str, Any]:
    """A baseline entry's ``controller.<field>=value`` overrides, checked on every task."""
    import gymnasium as gym

    from smc_gym.baselines import make_controller
    from smc_gym.config import parse_assignments

    over = {}
    for key, value in parse_assignments(sets).items():
        field = key.removeprefix("controller.")
        if field == key:
            raise ConfigError(f"{where}: a baseline entry's set takes controller.<field>=value, "
                              f"got {key!r}")
        over[field] = value
    for task in tasks:
        env = gym.make(TASK_SPECS[task].env_id)
        try:
            make_controller(task, name, env.unwrapped.nominal, 1, **over)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        finally:
            env.close()
    return over


def shipped_benchmarks() -> list[str]:
    """Names of the benchmark configs shipped in the package (``quick``, ``paper``, ...)."""
    return sorted(p.stem for p in BENCHMARKS_DIR.glob("*.yaml"))


def config_path(ref: str | Path) -> Path:
    """A benchmark config file, or the shipped config of that name (``quick``)."""
    p = Path(ref)
    if not p.exists() and p.suffix == "" and len(p.parts) == 1:
        shipped = BENCHMARKS_DIR / f"{p.name}.yaml"
        if shipped.is_file():
            return shipped
        raise ConfigError(f"benchmark config {str(ref)!r} does not exist; give a YAML file or a "
                          f"shipped config: {', '.join(shipped_benchmarks())}")
    return p


def load_config(path: str | Path, runs_dir: str | Path = "runs") -> dict[str, Any]:
    """Read, validate and resolve a benchmark config (``ConfigError``: one line): a file or a
    shipped config by name."""
    p = config_path(path)
    raw = read_yaml(p, "benchmark config")
    # relative paths inside follow the real file (a shipped config links into configs/)
    return resolve(raw, base=p.resolve().parent, runs_dir=runs_dir)


def resolve(raw: Any, base: str | Path = ".", runs_dir: str | Path = "runs") -> dict[str, Any]:
    """Validate a raw benchmark config and resolve its entries, suites and sweeps."""
    if not isinstance(raw, Mapping):
        raise ConfigError(f"a benchmark config must be a YAML mapping, got "
                          f"{type(raw).__name__}")
    _validate(dict(raw))
    cfg = {**copy.deepcopy(DEFAULTS), **copy.deepcopy(dict(raw))}
    base = Path(base)
    from smc_gym.baselines import CONTROLLERS

    for t in TASK_SPECS:
        if cfg["reference"] not in CONTROLLERS[t]:
            raise ConfigError(f"reference: {cfg['reference']!r} is not a controller of task {t}")
    suites = []
    for i, s in enumerate(cfg["suites"]):
        spec = TASK_SPECS[s["task"]]
        if s["scenario"] not in spec.scenarios.names():
            raise ConfigError(f"suites[{i}]: unknown {s['task']} scenario {s['scenario']!r}; "
                              f"accepted: {', '.join(spec.scenarios.names())}")
        try:
            spec.scenarios.get(s["scenario"]).base(s.get("env", {}))
        except ConfigError as exc:
            raise ConfigError(f"suites[{i}].env: {exc}") from None
        suites.append({"name": s.get("name", s["scenario"]), "task": s["task"],
                       "scenario": s["scenario"], "env": dict(s.get("env", {})),
                       "episodes": s.get("episodes", cfg["episodes"])})
    names = [(s["task"], s["name"]) for s in suites]
    if len(set(names)) != len(names):
        raise ConfigError("suites: two suites of one task have the same name; give them names")
    sweeps = []
    for i, s in enumerate(cfg["sweeps"]):
        spec = TASK_SPECS[s["task"]]
        if s["scenario"] not in spec.scenarios.names():
            raise ConfigError(f"sweeps[{i}]: unknown {s['task']} scenario {s['scenario']!r}")
        if any(isinstance(v, bool) or not isinstance(v, int | float) for v in s["values"]):
            raise ConfigError(f"sweeps[{i}]: a degradation curve in {s['field']!r} needs "
                              f"numeric values, got {s['values']!r}")
        for v in s["values"]:  # names and ranges, as every env override
            try:
                spec.scenarios.get(s["scenario"]).base({**s.get("env", {}), s["field"]: v})
            except ConfigError as exc:
                raise ConfigError(f"sweeps[{i}]: {exc}") from None
        sweeps.append({"id": f"{s['task']}_{s['scenario']}_{s['field']}_{i + 1}",
                       "task": s["task"], "scenario": s["scenario"], "field": s["field"],
                       "values": list(s["values"]), "env": dict(s.get("env", {})),
                       "train_range": s.get("train_range"),
                       "episodes": s.get("episodes", cfg["episodes"])})
    entries = [_entry(e, i, base, Path(runs_dir)) for i, e in enumerate(cfg["entries"])]
    for i, e in enumerate(entries):
        if e["label"] == cfg["reference"] and not (
                e["kind"] == "baseline" and e["strata"][0]["ref"] == cfg["reference"]
                and not e["strata"][0].get("controller")):
            raise ConfigError(f"entries[{i}]: label {e['label']!r} is the reference's; give "
                              f"this entry another label")
    labels = [e["label"] for e in entries]
    if len(set(labels)) != len(labels):
        dup = next(x for x in labels if labels.count(x) > 1)
        raise ConfigError(f"entries: two entries are labelled {dup!r}; give one a label")
    _check_rivals(cfg["rivals"], entries, cfg["reference"])
    cfg.update(suites=suites, sweeps=sweeps, entries=entries)
    return cfg


def _check_rivals(rivals: Sequence[str], entries: Sequence[Mapping[str, Any]],
                  reference: str) -> None:
    """A rival is the label of a baseline entry other than the reference."""
    baselines = [e["label"] for e in entries
                 if e["kind"] == "baseline" and e["label"] != reference]
    for i, r in enumerate(rivals):
        if r == reference:
            raise ConfigError(f"rivals[{i}]: {r!r} is the reference, which every entry is "
                              f"scored against already; name another baseline entry")
        if r not in baselines:
            raise ConfigError(f"rivals[{i}]: {r!r} is not the label of a baseline entry; "
                              f"accepted: {', '.join(baselines) or 'none (add one to entries)'}")


# --- cells ---------------------------------------------------------------------------------------

def cell_key(cell: Mapping[str, Any]) -> str:
    """A stable name for a cell: a hash of what it computes. Its ``version`` (the code and
    model it depends on) is not part of the name: a stored cell of another version has the
    same name and is computed again (:class:`CellStore` compares the whole cell)."""
    what = {k: v for k, v in cell.items() if k != "version"}
    blob = json.dumps(what, sort_keys=True, default=str).encode()
    return f"{cell['kind']}-{hashlib.sha256(blob).hexdigest()[:16]}"


def train_cells(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    out = []
    for e in cfg["entries"]:
        for s in e["strata"]:
            if "train" in s:
                out.append({"kind": "train", "run_dir": s["ref"], **s["train"]})
    return out


def eval_cells(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every (stratum, suite) and (stratum, sweep point), the reference's included."""
    from smc_gym.agents.core.seeds import eval_seeds

    ref = {"label": cfg["reference"], "kind": "baseline", "tasks": list(TASK_SPECS),
           "strata": [{"ref": cfg["reference"], "seed": None}]}
    entries = [ref] + [e for e in cfg["entries"] if e["label"] != cfg["reference"]]
    out = []
    for e in entries:
        for s in e["strata"]:
            # controller overrides only when there are some: older cells keep their keys
            over = {"controller": s["controller"]} if s.get("controller") else {}
            for suite in cfg["suites"]:
                if suite["task"] in e["tasks"]:
                    out.append({"kind": "eval", "task": suite["task"], "ref": s["ref"],
                                "scenario": suite["scenario"], "env": suite["env"],
                                "seeds": list(eval_seeds(suite["episodes"])), **over})
            for sw in cfg["sweeps"]:
                if sw["task"] not in e["tasks"]:
                    continue
                for v in sw["values"]:
                    out.append({"kind": "eval", "task": sw["task"], "ref": s["ref"],
                                "scenario": sw["scenario"], "env": {**sw["env"], sw["field"]: v},
                                "seeds": list(eval_seeds(sw["episodes"])), **over})
    version = _ref_versions({c["ref"] for c in out})
    for c in out:
        c["version"] = version[c["ref"]]
    unique = {cell_key(c): c for c in out}
    return list(unique.values())


def _ref_versions(refs: Iterable[str]) -> dict[str, str]:
    """Each reference's version (what its episodes depend on): the code for a baseline; the
    learning code too for an outside policy (whose content its pin holds); the learning code
    and the model files for a run folder (``smc_gym.agents.learning.policy.run_version``). A
    stored cell of another version is computed again, so a retrained run or changed code is
    never scored from an old cell."""
    from smc_gym.agents.core.rollout import code_version
    from smc_gym.agents.learning.refs import reference_kind

    agents = Path(__file__).resolve().parent.parent
    out, code, learning = {}, code_version(), None
    for r in refs:
        try:
            kind = reference_kind(r)
        except ConfigError:
            kind = "missing"  # a training that failed: its cells fail with its error
        if kind == "baseline":
            out[r] = code
        elif kind == "run":
            from smc_gym.agents.learning.policy import learning_code_version, run_version

            learning = learning or learning_code_version()
            out[r] = run_version(r, learning)
        else:  # an outside policy (pinned by content), or a run folder not trained yet
            out[r] = code_version(agents / "core", agents / "learning")
    return out


def claim_cells(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    from smc_gym.agents.core.rollout import code_version

    agents = Path(__file__).resolve().parent.parent
    code = code_version(agents / "core", agents / "claims")
    return [{"kind": "claim", "claim": c, "version": code} for c in cfg["claims"]]


def run_cell(cell: Mapping[str, Any]) -> dict[str, Any]:
    """Compute one cell; deterministic (fixed seeds, one torch thread). Never raises: a failure
    is returned as ``{"error": ...}`` so the other cells finish."""
    t0 = time.perf_counter()
    try:
        out = _CELL_KINDS[cell["kind"]](cell)
        return {"ok": True, "result": out, "seconds": time.perf_counter() - t0}
    except Exception as exc:  # reported in the results with its cell; the benchmark goes on
        return {**_failure(exc), "seconds": time.perf_counter() - t0}


def _failure(exc: Exception) -> dict[str, Any]:
    """A failed cell's record: its error in one line (type and first line) and the traceback."""
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return {"ok": False, "error": f"{type(exc).__name__}: {msg}",
            "traceback": traceback.format_exc()}


#: rows of one lockstep rollout of evaluation cells (:func:`group_cells`): five suites of 100
#: episodes, the size of a chunk of ``rollout_batched``
GROUP_ROWS = 512


def group_cells(cells: Sequence[Mapping[str, Any]]) -> list[list[dict[str, Any]]]:
    """The cells in groups that one lockstep rollout computes
    (``smc_gym.agents.core.rollout.evaluate_group``): evaluation cells of one reference (a
    baseline or a run folder, whose rows are independent), task, controller overrides and
    version, at most :data:`GROUP_ROWS` episodes a group; every other cell alone. A group's
    cells are each what they would be alone, bit for bit (``tests/test_eval_engine.py``); a
    group only loads the policy once and runs one forward pass per step for all its suites."""
    from smc_gym.agents.learning.refs import reference_kind

    groups: dict[str, list[list[dict[str, Any]]]] = {}
    out: list[list[dict[str, Any]]] = []
    for c in cells:
        kind = None
        if c["kind"] == "eval":
            try:
                kind = reference_kind(c["ref"])
            except ConfigError:
                kind = None
        if kind not in ("baseline", "run"):
            out.append([dict(c)])
            continue
        key = json.dumps([c["task"], c["ref"], c.get("controller"), c["version"]],
                         sort_keys=True, default=str)
        chunks = groups.setdefault(key, [[]])
        if chunks[-1] and sum(len(x["seeds"]) for x in chunks[-1]) + len(c["seeds"]) > GROUP_ROWS:
            chunks.append([])
        chunks[-1].append(dict(c))
    for chunks in groups.values():
        out.extend(chunks)
    return out


def _group_cost(cells: Sequence[Mapping[str, Any]]) -> float:
    """Physics substeps of a group's episodes (what its cost scales with); 0 where unknown."""
    total = 0.0
    for c in cells:
        if c["kind"] != "eval":
            continue
        try:
            p = TASK_SPECS[c["task"]].scenarios.get(c["scenario"]).base(c["env"])
            total += len(c["seeds"]) * p.max_steps * p.n_substeps
        except Exception:  # a cell that will fail: it reports its own error when it runs
            continue
    return total


def run_group(cells: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """:func:`run_cell` of every cell of a group of :func:`group_cells`, in one rollout. Never
    raises: a failure is every cell's ``{"error": ...}``."""
    if len(cells) == 1 or cells[0]["kind"] != "eval":
        return [run_cell(c) for c in cells]
    t0 = time.perf_counter()
    try:
        rows = _eval_group(cells)
    except Exception as exc:  # reported with each of its cells; the benchmark goes on
        err = _failure(exc)
        return [{**err, "seconds": (time.perf_counter() - t0) / len(cells)} for _ in cells]
    # a group's time is shared by its cells in proportion to their episodes
    total = sum(len(c["seeds"]) for c in cells)
    dt = time.perf_counter() - t0
    return [{"ok": True, "result": {"metrics": r}, "seconds": dt * len(c["seeds"]) / total}
            for c, r in zip(cells, rows)]


def _eval_group(cells: Sequence[Mapping[str, Any]]) -> list[list[dict[str, Any]]]:
    from smc_gym.agents.core.rollout import evaluate_group
    from smc_gym.agents.learning.refs import controller_factory

    _torch_one_thread()
    first = cells[0]
    task, controller, _ = controller_factory(first["ref"], task=first["task"])
    return evaluate_group(task, controller,
                          [(c["scenario"], c["env"], c["seeds"]) for c in cells],
                          controller_overrides=first.get("controller"))


def _torch_one_thread() -> None:
    try:
        import torch
    except ImportError:  # baselines only
        return
    torch.set_num_threads(1)


def _eval_cell(cell: Mapping[str, Any]) -> dict[str, Any]:
    from smc_gym.agents.core.rollout import evaluate_batched
    from smc_gym.agents.learning.refs import controller_factory

    _torch_one_thread()
    task, controller, _ = controller_factory(cell["ref"], task=cell["task"])
    rows = evaluate_batched(task, controller, cell["scenario"], cell["seeds"],
                            env_overrides=cell["env"],
                            controller_overrides=cell.get("controller"))
    return {"metrics": rows}


def _train_cell(cell: Mapping[str, Any]) -> dict[str, Any]:
    from smc_gym.agents.learning import config as train_config
    from smc_gym.agents.learning.policy import read_run_config
    from smc_gym.agents.learning.train import final_evaluation, train

    _torch_one_thread()
    cfg = train_config.load(cell["config"], cell["set"])
    run_dir = Path(cell["run_dir"])
    if (run_dir / "compute.json").is_file() and (run_dir / "model.zip").is_file():
        old = train_config.resolve(read_run_config(run_dir))
        if old != cfg:
            raise ConfigError(f"run folder {str(run_dir)!r} holds a run with another config; "
                              f"move it away to retrain")
        stale = trained_by_other_code(run_dir)
        if stale and not cell.get("keep_runs"):
            raise ConfigError(f"run folder {str(run_dir)!r} was trained by other code "
                              f"({stale}); move it away to retrain, or pass --keep-runs to "
                              f"score it as it is")
        return {"run_dir": str(run_dir), "reused": True, "stale": stale,
                "compute": json.loads((run_dir / "compute.json").read_text())}
    resume = (run_dir / "checkpoint" / "state.json").is_file()
    command = f"smc-gym benchmark (train {cell['config']} {' '.join(cell['set'])})"
    compute = train(cfg, run_dir, command=command, resume=resume, force=not resume,
                    progress=False)
    final_evaluation(cfg, run_dir, progress=False)
    return {"run_dir": str(run_dir), "reused": False, "compute": compute}


def trained_by_other_code(run_dir: Path) -> str:
    """Why the code that trained ``run_dir`` is not today's (its ``versions.json`` records the
    digest of :func:`smc_gym.agents.learning.policy.learning_code_version`), or ``""``."""
    from smc_gym.agents.learning.policy import learning_code_version

    try:
        recorded = json.loads((run_dir / "versions.json").read_text()).get("code")
    except (OSError, ValueError, AttributeError):
        recorded = None
    now = learning_code_version()
    if recorded == now:
        return ""
    return (f"code {recorded}, today {now}" if recorded else
            f"it records no code version; today {now}")


def _claim_cell(cell: Mapping[str, Any]) -> dict[str, Any]:
    from smc_gym.agents.claims import paper as claims

    return claims.CLAIM_FUNCTIONS[cell["claim"]]()


_CELL_KINDS: dict[str, Callable[[Mapping[str, Any]], dict[str, Any]]] = {
    "eval": _eval_cell, "train": _train_cell, "claim": _claim_cell,
    "level": lambda cell: _level_cell(cell)}


class CellStore:
    """Finished cells as JSON files in ``<out>/cells/``: a rerun resumes from them."""

    def __init__(self, root: Path) -> None:
        self.root = root / "cells"

    def get(self, cell: Mapping[str, Any]) -> dict[str, Any] | None:
        p = self.root / f"{cell_key(cell)}.json"
        if not p.is_file():
            return None
        try:
            data = json.loads(p.read_text())
        except (OSError, json.JSONDecodeError):
            return None  # a damaged cache file is recomputed, never trusted
        if not isinstance(data, dict):
            return None
        return data if data.get("cell") == json.loads(json.dumps(cell, default=str)) else None

    def put(self, cell: Mapping[str, Any], out: Mapping[str, Any]) -> None:
        from smc_gym.agents.core.io import atomic_write_bytes, strict_json

        self.root.mkdir(parents=True, exist_ok=True)
        text = strict_json({"cell": cell, **out})
        atomic_write_bytes(self.root / f"{cell_key(cell)}.json",
                           lambda tmp: Path(tmp).write_text(text))


def run_cells(cells: list[dict[str, Any]], store: CellStore, executor: Any,
              progress: bool = True, desc: str = "cells") -> dict[str, dict[str, Any]]:
    """Every cell's output by key: stored ones are read, the rest computed on ``executor``."""
    out: dict[str, dict[str, Any]] = {}
    todo = []
    for c in cells:
        got = store.get(c)
        if got is not None:
            out[cell_key(c)] = got
        else:
            todo.append(c)
    bar = None
    if progress and cells:
        from tqdm import tqdm

        bar = tqdm(total=len(cells), initial=len(cells) - len(todo), desc=desc, unit="cell",
                   dynamic_ncols=True)
    # the longest first, so that no long group is left running alone at the end
    groups = sorted(group_cells(todo), key=_group_cost, reverse=True)
    for group, results in executor.map(run_group, groups):
        for cell, result in zip(group, results):
            key = cell_key(cell)
            if result["ok"]:
                store.put(cell, result)
            out[key] = {"cell": cell, **result}
            if bar is not None:
                bar.update(1)
                if not result["ok"]:
                    bar.write(f"cell {key} failed: {result['error']}")
    if bar is not None:
        bar.close()
    return out


# --- scoring -------------------------------------------------------------------------------------

#: the raw metrics the tables show per task (besides the cost)


def _eval_key(task: str, ref: str, scenario: str, env: Mapping[str, Any],
              seeds: list[int], controller: Mapping[str, Any] | None = None) -> str:
    over = {"controller": dict(controller)} if controller else {}
    return cell_key({"kind": "eval", "task": task, "ref": ref, "scenario": scenario,
                     "env": dict(env), "seeds": list(seeds), **over})


#: the cost of every episode of an evaluation that raised: a failure at the first step
#: (``smc_gym.metrics.failure_cost(1, N)``, the highest cost a failure has)
CRASH_COST = 2.0 * COST_BOUND


def _stratum_name(stratum: Mapping[str, Any]) -> str:
    ref = stratum["ref"]
    return ref if isinstance(ref, str) and "/" not in ref else \
        f"training seed {stratum.get('seed')} ({Path(str(ref)).name})"


def _score_block(cfg: Mapping[str, Any], outputs: Mapping[str, Any], entry: Mapping[str, Any],
                 task: str, scenario: str, env: Mapping[str, Any], n: int,
                 against: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """One entry on one suite (or sweep point): pooled metrics and the score against the
    reference on the same seeds, across the entry's strata (a family of one test until
    :func:`aggregate` makes the table's family); against the baseline stratum ``against``
    (a rival) instead of the reference if given."""
    from smc_gym.agents.core.seeds import eval_seeds
    from smc_gym.agents.core.stats import compare, describe

    seeds = list(eval_seeds(n))
    base = against or {"ref": cfg["reference"]}
    ref_out = outputs.get(_eval_key(task, base["ref"], scenario, env, seeds,
                                    base.get("controller")))
    strata, errors = [], []
    for s in entry["strata"]:
        o = outputs.get(_eval_key(task, s["ref"], scenario, env, seeds, s.get("controller")))
        if o is None:
            errors.append("not computed")
        elif not o.get("ok"):
            # an evaluation that raised is failed on every episode, at the first step (the
            # highest cost a failure has): a crash never costs less than a failure
            errors.append(f"{_stratum_name(s)}: {o['error']} (counted as failed on every "
                          f"episode)")
            strata.append([{"seed": seed, "cost": CRASH_COST, "failed": 1.0} for seed in seeds])
        else:
            strata.append(o["result"]["metrics"])
    block: dict[str, Any] = {"n_strata": len(strata), "n_episodes": sum(map(len, strata)),
                             "errors": errors}
    if not strata or ref_out is None or not ref_out.get("ok"):
        if ref_out is not None and not ref_out.get("ok"):
            block["errors"].append(f"reference: {ref_out['error']}")
        return block
    ref_rows = ref_out["result"]["metrics"]
    pooled = [m for rows in strata for m in rows]
    keys = list(dict.fromkeys(k for rows in strata for k in rows[0] if k not in ("seed",
                                                                              "failed")))
    block["metrics"] = {k: describe([m.get(k) for m in pooled]) for k in keys}
    block["failures"] = int(sum(m["failed"] for m in pooled))
    ref_cost = [m["cost"] for m in ref_rows]
    ref_failed = [float(m["failed"]) for m in ref_rows]
    is_reference = against is None and entry["kind"] == "baseline" \
        and entry["strata"][0]["ref"] == cfg["reference"] \
        and not entry["strata"][0].get("controller")
    try:
        block["score"] = compare(
            [[m["cost"] for m in rows] for rows in strata], [ref_cost] * len(strata),
            entry_failed=[[float(m["failed"]) for m in rows] for rows in strata],
            smc_failed=[ref_failed] * len(strata), reference=is_reference,
            selected_on_test=_selected_on_test(entry, task, scenario, env))
    except ValueError as exc:  # the rest of the report is still written; this cell says why
        block["errors"].append(f"not compared: {exc}")
        return block
    block["episode_costs"] = [m["cost"] for m in pooled]
    block["episode_scores"] = [r / max(m["cost"], 1e-12) for rows in strata
                               for m, r in zip(rows, ref_cost, strict=True)]
    return block


#: the score keys a sweep point carries
SWEEP_SCORE_KEYS = ("score_geomean", "score_ci", "p_improve", "p_improve_ci", "wins",
                    "mean_ratio", "deterministic", "distinct_episodes", "n_strata",
                    "failures_entry_only", "p_value", "p_holm", "comparisons", "verdict",
                    "verdict_reason")


def _compute(entry: Mapping[str, Any]) -> dict[str, Any] | None:
    """Training compute of a learned entry, summed over its strata (from ``compute.json``)."""
    if entry["kind"] == "baseline":
        return None
    rows = []
    for s in entry["strata"]:
        p = Path(s["ref"]) / "compute.json"
        if p.is_file():
            rows.append(json.loads(p.read_text()))
    if not rows:
        return None
    total = {k: float(sum(r.get(k, 0.0) for r in rows))
             for k in ("env_steps", "seconds", "cpu_seconds")}
    sims = [r.get("sim_steps", r.get("env_steps", 0)) for r in rows]
    return {**total, "sim_steps": float(sum(sims)), "runs": len(rows),
            "cpu_minutes_per_run": total["cpu_seconds"] / 60 / len(rows)}


def _selected_on_test(entry: Mapping[str, Any], task: str, scenario: str,
                      env: Mapping[str, Any]) -> bool:
    """True for a learned entry every stratum of which trained on this suite's scenario and
    overrides when that scenario samples no parameter: validation episodes differ from the
    test's by sensor noise only, so the checkpoint was chosen on the test episode."""
    from smc_gym.agents.learning.policy import read_run_config

    if entry["kind"] == "baseline":
        return False
    if TASK_SPECS[task].scenarios.get(scenario).ranges:
        return False
    try:
        cfgs = [read_run_config(s["ref"]) for s in entry["strata"]]
    except ConfigError:
        return False
    return all(c["scenario"] == scenario and dict(c.get("env") or {}) == dict(env or {})
               for c in cfgs)


def _in_distribution(entry: Mapping[str, Any], suite: Mapping[str, Any]) -> bool | None:
    """True iff the training distribution of every stratum of a learned entry covers the suite
    (``smc_gym.scenarios.covers``); None for a baseline or a stratum with no run config."""
    from smc_gym.agents.learning.policy import read_run_config
    from smc_gym.scenarios import covers

    if entry["kind"] == "baseline":
        return None
    try:
        cfgs = [read_run_config(s["ref"]) for s in entry["strata"]]
    except ConfigError:
        return None
    registry = TASK_SPECS[suite["task"]].scenarios
    return all(covers(registry, c["scenario"], c.get("env") or {}, suite["scenario"],
                      suite["env"]) for c in cfgs)


def aggregate(cfg: Mapping[str, Any], outputs: Mapping[str, Any]) -> dict[str, Any]:
    """Every (entry, suite) and sweep point scored against the reference, and every rival
    head to head; all the verdicts of the report are one Holm family
    (:func:`smc_gym.agents.core.stats.apply_holm_report`), summarised per table in
    ``tables[task]``, ``sweeps[i]["family"]`` and ``rival_tables[task]``, and as a whole in
    ``family``."""
    from smc_gym.agents.core.stats import apply_holm_report

    ref_entry = {"label": cfg["reference"], "kind": "baseline", "tasks": list(TASK_SPECS),
                 "strata": [{"ref": cfg["reference"], "seed": None}]}
    entries = [ref_entry] + [e for e in cfg["entries"] if e["label"] != cfg["reference"]]
    rows = []
    for e in entries:
        compute = _compute(e)
        for suite in cfg["suites"]:
            if suite["task"] not in e["tasks"]:
                continue
            block = _score_block(cfg, outputs, e, suite["task"], suite["scenario"],
                                 suite["env"], suite["episodes"])
            row = {"task": suite["task"], "suite": suite["name"], "scenario": suite["scenario"],
                   "entry": e["label"], "kind": e["kind"], "reference": cfg["reference"],
                   "training_seeds": [s["seed"] for s in e["strata"]], **block,
                   "in_distribution": _in_distribution(e, suite)}
            if compute is not None:
                row["compute"] = dict(compute)
                if "score" in block and compute["cpu_seconds"] > 0:
                    row["compute"]["score_per_cpu_minute"] = (
                        block["score"]["score_geomean"] / (compute["cpu_minutes_per_run"]))
            rows.append(row)
    # one Holm family for every verdict the report prints: its tables, sweeps and rivals
    families: dict[str, list[dict[str, Any]]] = {}
    for task in dict.fromkeys(r["task"] for r in rows):
        families[f"table {task}"] = [r["score"] for r in rows if r["task"] == task
                                     and "score" in r]
    sweeps = []
    for i, sw in enumerate(cfg["sweeps"]):
        curves, scored = [], []
        for e in entries:
            if sw["task"] not in e["tasks"]:
                continue
            points = []
            for v in sw["values"]:
                b = _score_block(cfg, outputs, e, sw["task"], sw["scenario"],
                                 {**sw["env"], sw["field"]: v}, sw["episodes"])
                if "score" in b:
                    scored.append(b["score"])
                points.append({"value": v, "n_episodes": b["n_episodes"],
                               "cost_mean": b.get("metrics", {}).get("cost", {}).get("mean"),
                               "failures": b.get("failures"), "errors": b["errors"],
                               "_score": b.get("score")})
            curves.append({"entry": e["label"], "points": points})
        families[f"sweep {i}"] = scored
        sweeps.append({**sw, "curves": curves})
    rivals = rival_rows(cfg, outputs)
    for task in dict.fromkeys(r["task"] for r in rivals):
        families[f"rivals {task}"] = [r["score"] for r in rivals
                                      if r["task"] == task and "score" in r]
    summary = apply_holm_report(families)
    tables = {task: summary[f"table {task}"] for task in dict.fromkeys(r["task"] for r in rows)}
    for i, sw in enumerate(sweeps):
        sw["family"] = summary[f"sweep {i}"]
        for c in sw["curves"]:  # the family's verdicts are in place; keep the keys a point shows
            for p in c["points"]:
                sc = p.pop("_score")
                if sc is not None:
                    p.update({k: sc[k] for k in SWEEP_SCORE_KEYS})
    rival_tables = {task: summary[f"rivals {task}"]
                    for task in dict.fromkeys(r["task"] for r in rivals)}
    return {"rows": rows, "tables": tables, "sweeps": sweeps, "rivals": rivals,
            "rival_tables": rival_tables, "family": {
                k: summary[next(iter(summary))][k] for k in ("comparisons", "alpha",
                                                             "correction", "min_effect")}
            if summary else None}


def rival_rows(cfg: Mapping[str, Any], outputs: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every learned entry against every rival (``cfg["rivals"]``: baseline entries such as an
    SMC re-tuned on the entry's training distribution), head to head on the same seeds of each
    suite both are scored on: the score is cost_rival / cost_entry, with the statistics of the
    main tables (their Holm family is the report's, :func:`aggregate`)."""
    by_label = {e["label"]: e for e in cfg["entries"]}
    out = []
    for name in cfg["rivals"]:
        rival = by_label[name]
        (stratum,) = rival["strata"]
        for e in cfg["entries"]:
            if e["kind"] == "baseline":
                continue
            for suite in cfg["suites"]:
                if suite["task"] not in e["tasks"] or suite["task"] not in rival["tasks"]:
                    continue
                block = _score_block(cfg, outputs, e, suite["task"], suite["scenario"],
                                     suite["env"], suite["episodes"], against=stratum)
                out.append({"task": suite["task"], "suite": suite["name"],
                            "scenario": suite["scenario"], "entry": e["label"],
                            "kind": e["kind"], "reference": name,
                            "training_seeds": [s["seed"] for s in e["strata"]],
                            **{k: block[k] for k in ("n_strata", "n_episodes", "errors")},
                            **({"score": block["score"]} if "score" in block else {})})
    return out


# --- the run -------------------------------------------------------------------------------------

def _machine() -> str:
    import os
    import platform

    return f"{platform.machine()}, {os.cpu_count()} logical CPUs, Python " \
           f"{platform.python_version()}"


def _versions() -> dict[str, str]:
    from smc_gym.agents.core.io import versions

    out = versions()
    for mod in ("torch", "stable_baselines3", "pettingzoo", "ray"):
        try:
            out[mod] = __import__(mod).__version__
        except ImportError:
            continue
    return out


def _timeseries_jobs(cfg: Mapping[str, Any], agg: Mapping[str, Any], plots: Path
                     ) -> list[dict[str, Any]]:
    """The reference against the best learned entry, on the first evaluation seed of each suite
    where a learned entry was scored (paper Fig. 3 / Fig. 7 style): one plot job a suite."""
    from smc_gym.agents.core.seeds import EVAL_SEEDS

    learned = {e["label"]: e for e in cfg["entries"] if e["kind"] != "baseline"}
    jobs = []
    for suite in cfg["suites"]:
        rows = [r for r in agg["rows"] if r["task"] == suite["task"]
                and r["suite"] == suite["name"] and r["entry"] in learned and "score" in r]
        if not rows:
            continue
        best = max(rows, key=lambda r: r["score"]["score_geomean"])
        jobs.append({"plot": "timeseries", "task": suite["task"], "reference": cfg["reference"],
                     "ref": learned[best["entry"]]["strata"][0]["ref"], "label": best["entry"],
                     "scenario": suite["scenario"], "env": suite["env"],
                     "seed": int(EVAL_SEEDS[0]),
                     "path": str(plots / f"timeseries_{suite['task']}_{suite['name']}.png")})
    return jobs


def draw(job: Mapping[str, Any]) -> str:
    """Draw one plot job of :func:`write_plots` (in a worker of the benchmark's pool); the
    file's name."""
    from smc_gym.agents.benchmark import plots as pl

    kind, path = job["plot"], Path(job["path"])
    if kind == "scores":
        pl.plot_scores(job["rows"], job["task"], path)
    elif kind == "profiles":
        pl.plot_profiles(job["rows"], job["task"], path)
    elif kind == "degradation":
        pl.plot_degradation(job["sweep"], path)
    elif kind == "learning":
        from smc_gym.agents.benchmark.curves import plot_learning_curves

        plot_learning_curves(job["label"], job["curves"], job["levels"], path)
    elif kind == "timeseries":
        from smc_gym.agents.core.rollout import rollout_batched
        from smc_gym.agents.learning.refs import controller_factory

        _torch_one_thread()
        _, factory, _ = controller_factory(job["ref"], task=job["task"])
        trajs = [rollout_batched(job["task"], c, job["scenario"], [job["seed"]],
                                 env_overrides=job["env"])[0]
                 for c in (job["reference"], factory)]
        trajs[1].meta["controller"] = job["label"]
        pl.plot_overlay(trajs, path)
    else:
        raise ValueError(f"unknown plot job {kind!r}")
    return path.name


def write_plots(cfg: Mapping[str, Any], result: Mapping[str, Any], out_dir: Path,
                learning: Sequence[Mapping[str, Any]] = (), executor: Any = None) -> list[str]:
    """Every plot of a result: the score intervals and profiles of each task, the sweeps'
    degradation curves, the claims' figures, the time series and the learning curves. The
    plots are independent jobs, drawn on ``executor`` (the benchmark's pool) when given."""
    d = out_dir / "plots"
    d.mkdir(parents=True, exist_ok=True)
    jobs: list[dict[str, Any]] = []
    for task in dict.fromkeys(r["task"] for r in result["rows"]):
        if any("score" in r for r in result["rows"] if r["task"] == task):
            rows = [r for r in result["rows"] if r["task"] == task]
            jobs += [{"plot": k, "rows": rows, "task": task, "path": str(d / f"{k}_{task}.png")}
                     for k in ("scores", "profiles")]
    jobs += [{"plot": "degradation", "sweep": sw, "path": str(d / f"degradation_{sw['id']}.png")}
             for sw in result["sweeps"]]
    if cfg.get("timeseries"):
        jobs += _timeseries_jobs(cfg, result, d)
    for c in learning:
        name = f"learning_{c['task']}_{c['label']}.png".replace("/", "_")
        jobs.append({"plot": "learning", "label": c["label"], "curves": c["curves"],
                     "levels": c["levels"], "path": str(d / name)})
    if executor is None or len(jobs) < 2:
        drawn = {job["path"]: draw(job) for job in jobs}
    else:
        drawn = {job["path"]: name for job, name in executor.map(draw, jobs)}
    names = [drawn[job["path"]] for job in jobs if job["plot"] != "learning"]
    for c in result.get("claims", []):
        for name, spec in c.get("plots", {}).items():
            from smc_gym.agents.claims import paper as claims

            fn, _, arg = spec.partition(":")
            claims.PLOTTERS[fn](c, d / name, arg)
            names.append(name)
    return names + [drawn[job["path"]] for job in jobs if job["plot"] == "learning"]


def run_benchmark(cfg: Mapping[str, Any], out_dir: str | Path, executor: Any, command: str = "",
                  progress: bool = True, plots: bool = True, keep_runs: bool = False
                  ) -> dict[str, Any]:
    """Train what is missing, evaluate every cell, score, and write ``out_dir``.

    A finished run folder of the same config is reused if today's code trained it; one that
    other code trained is refused, or with ``keep_runs`` scored as it is and listed in the
    results (``stale_runs``)."""
    import datetime
    import shutil

    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    store = CellStore(out_dir)
    trains = [{**c, "keep_runs": True} if keep_runs else c for c in train_cells(cfg)]
    failed, stale = [], []
    if trains:  # run folders are their own cache: a finished run with the same config is reused
        for cell, res in executor.map(run_cell, trains) if not progress else _bar(
                executor.map(run_cell, trains), len(trains), "train"):
            if not res["ok"]:
                failed.append({"key": cell_key(cell), "cell": cell, "error": res["error"]})
            elif res["result"].get("stale"):
                stale.append({"run_dir": res["result"]["run_dir"],
                              "why": res["result"]["stale"]})
    levels = level_cells(cfg, out_dir)
    outputs = run_cells(eval_cells(cfg) + claim_cells(cfg) + levels, store, executor,
                        progress, desc=f"benchmark {cfg['name']}")
    failed += [{"key": k, "cell": o["cell"], "error": o["error"]} for k, o in outputs.items()
               if not o.get("ok")]
    agg = aggregate(cfg, outputs)
    claims = []
    for c in claim_cells(cfg):
        o = outputs[cell_key(c)]
        claims.append({"name": c["claim"], **(o["result"] if o.get("ok") else
                                             {"ok": False, "error": o["error"]})})
    result: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION, "name": cfg["name"], "command": command,
        "created": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": _machine(), "versions": _versions(), "config": cfg, **agg,
        "claims": claims, "failed_cells": failed, "stale_runs": stale}
    from smc_gym.agents.benchmark import report

    learning = learning_curves(cfg, out_dir)
    result["learning"] = [{k: v for k, v in c.items() if k != "curves"} for c in learning]
    if plots:
        if (out_dir / "plots").is_dir():
            shutil.rmtree(out_dir / "plots")
        result["plots"] = write_plots(cfg, result, out_dir, learning, executor)
    result["seconds"] = time.perf_counter() - t0
    report.write_all(out_dir, result)
    return result


LEARNED_KINDS = ("train", "run", "agent")


def learning_curves(cfg: Mapping[str, Any], out_dir: Path) -> list[dict[str, Any]]:
    """Validation curves of every learned entry whose runs recorded them, with the reference
    and the config's other baselines of that task on the same validation seeds
    (:mod:`smc_gym.agents.benchmark.curves`)."""
    from smc_gym.agents.benchmark.curves import entry_curves

    out = []
    for e, task, lines in _curve_lines(cfg):
        c = entry_curves(e, task, lines, out_dir / "cells" / "reference")
        if c is not None:
            out.append({"task": task, **c})
    return out


def _curve_lines(cfg: Mapping[str, Any]) -> Iterable[tuple[Mapping[str, Any], str, list[Any]]]:
    """(learned entry, task, the baselines drawn as lines on its learning curves)."""
    for e in cfg["entries"]:
        if e["kind"] not in LEARNED_KINDS:
            continue
        for task in e["tasks"]:
            lines: list[Any] = [cfg["reference"]]
            for b in cfg["entries"]:
                s = b["strata"][0]
                if b["kind"] == "baseline" and task in b["tasks"] and b["label"] not in lines:
                    lines.append((b["label"], s["ref"], s.get("controller") or {}))
            yield e, task, lines


def level_cells(cfg: Mapping[str, Any], out_dir: Path) -> list[dict[str, Any]]:
    """The baselines' levels on the learning curves' validation seeds as cells, so the worker
    pool computes them beside the evaluation cells and :func:`learning_curves` reads them from
    their cache (``cells/reference``) instead of evaluating them one after another."""
    from smc_gym.agents.benchmark.curves import level_jobs, read_curve
    from smc_gym.agents.learning.policy import read_run_config

    cells = {}
    for e, task, lines in _curve_lines(cfg):
        runs = [s["ref"] for s in e["strata"] if read_curve(s["ref"]) is not None]
        if not runs:
            continue
        run_cfg = read_run_config(runs[0])
        if run_cfg["task"] != task:
            continue
        for _, job in level_jobs(run_cfg, lines, out_dir / "cells" / "reference"):
            cell = {"kind": "level", **job}
            cells[cell_key(cell)] = cell
    return list(cells.values())


def _level_cell(cell: Mapping[str, Any]) -> dict[str, Any]:
    from smc_gym.agents.core.rollout import evaluate_reference

    job = {k: v for k, v in cell.items() if k != "kind"}
    return {"episodes": len(evaluate_reference(**job))}


def _bar(it, total: int, desc: str):
    from tqdm import tqdm

    with tqdm(total=total, desc=desc, unit="run", dynamic_ncols=True) as bar:
        for item in it:
            bar.update(1)
            yield item
