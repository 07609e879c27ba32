"""A benchmark config: its schema, its validation and its entries resolved to strata
(:func:`load_config`; the run is :mod:`smc_gym.agents.benchmark.suite`)."""

from __future__ import annotations

import copy
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, TypedDict

import jsonschema

from smc_gym.agents.core.seeds import MAX_BENCHMARK_TRAIN_SEED
from smc_gym.config import ConfigError, read_yaml
from smc_gym.tasks import TASK_SPECS

if TYPE_CHECKING:  # Python 3.10 has no typing.NotRequired; annotations are not evaluated
    from typing_extensions import NotRequired

SCHEMA_VERSION = 1


# --- the resolved records (JSON: a config is recorded in results.json and cells hash them) --------

class TrainSpec(TypedDict):
    """How a stratum's run folder is trained: a train config and its ``--set`` overrides
    (its training seed among them)."""

    config: str
    set: list[str]


class Stratum(TypedDict):
    """One training seed of an entry (a baseline has one stratum): what is scored."""

    #: a baseline name, a run folder or a pinned outside policy
    ref: str
    #: the training seed, or None (a baseline, an outside policy)
    seed: int | None
    #: controller overrides of a tuned baseline entry
    controller: NotRequired[dict[str, Any]]
    #: present when the benchmark trains the run folder itself
    train: NotRequired[TrainSpec]


class Entry(TypedDict):
    """One row of the tables: a label, what kind of entry, the tasks it runs on and its
    strata (pooled as training seeds)."""

    label: str
    kind: Literal["baseline", "agent", "run", "train", "policy"]
    tasks: list[str]
    strata: list[Stratum]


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
        # both sides tuned at several CPU budgets (smc_gym.agents.benchmark.budgets)
        "budgets": {"type": "object"},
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


def resolve_entry(raw: Mapping[str, Any], i: int, base: Path, runs_dir: Path) -> Entry:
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


def _policy_entry(raw: Mapping[str, Any], where: str, base: Path) -> Entry:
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
    entries = [resolve_entry(e, i, base, Path(runs_dir)) for i, e in enumerate(cfg["entries"])]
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
    cfg.update(suites=suites, sweeps=sweeps, entries=entries, pairs=[])
    if "budgets" in cfg:
        from smc_gym.agents.benchmark import budgets
        from smc_gym.agents.learning.config import _validate as validate_block

        validate_block(cfg["budgets"], budgets.SCHEMA, prefix="budgets.")
        cfg["budgets"] = budgets.resolve(cfg["budgets"], cfg["name"], base, Path(runs_dir))
        taken = set(labels)
        for side in cfg["budgets"]["sides"]:
            for m in cfg["budgets"]["cpu_minutes"]:
                if budgets.level_label(side["label"], m) in taken:
                    raise ConfigError(f"budgets.sides: {budgets.level_label(side['label'], m)!r} "
                                      f"is also an entry's label")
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
