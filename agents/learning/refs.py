"""References to controllers, turned into ``(task, factory, label)``, so a learned policy, a
residual hybrid, a two-agent team, an outside policy and a baseline all go through
``smc_gym.agents.core.rollout`` the same way::

    task, factory, label = controller_factory("runs/contact_ppo/1")
    metrics = evaluate_batched(task, factory, "heldout", eval_seeds(100))

**How a reference is read** (:func:`reference_kind`), in this order:

1. ``module:callable`` (dotted Python names, no path separator): an outside controller factory
   ``callable(nominal, num_envs)`` (``smc_gym.agents.learning.outside``); needs the task;
2. a bare word (no path separator, not starting with ``.`` or ``~``) that names a baseline of
   any task (``smc_gym.baselines.CONTROLLERS``): that baseline, even when a folder of the same
   name exists; write the folder as a path, ``./smc``;
3. otherwise a path: a directory is a run folder (``runs/<name>/<seed>``), a file ending in
   ``.pt``, ``.pth``, ``.ts``, ``.pt2`` or ``.onnx`` an exported policy with its
   ``<stem>.yaml`` sidecar.

A reference may end in ``#sha256=<digest>`` (what the benchmark records): the content it was
resolved from, checked when it is loaded again.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from smc_gym.agents.core.rollout import ControllerFactory, ControllerRef
from smc_gym.agents.learning import outside
from smc_gym.agents.learning.policy import PolicyController, load_model, read_run_config
from smc_gym.agents.learning.residual import HybridController, base_controller
from smc_gym.agents.learning.scheduled import ScheduledController
from smc_gym.baselines import make_controller
from smc_gym.config import ConfigError

#: what :func:`reference_kind` returns
KINDS = ("baseline", "callable", "run", "file")
ACCEPTED = ("a baseline name, a run folder runs/<name>/<seed>, module:callable, or a policy "
            "file (.pt, .pth, .ts, .pt2, .onnx) with its <stem>.yaml sidecar")


def _baseline_names(task: str | None = None) -> list[str]:
    from smc_gym.baselines import CONTROLLERS

    tables = [CONTROLLERS[task]] if task is not None else list(CONTROLLERS.values())
    return list(dict.fromkeys(n for t in tables for n in t))


def is_bare(ref: str) -> bool:
    """A word, not a path: no separator and no leading ``.`` or ``~``."""
    seps = {"/", os.sep, os.altsep or "/"}
    return not any(s in ref for s in seps) and not ref.startswith((".", "~"))


def reference_kind(ref: str) -> str:
    """``"callable"``, ``"baseline"``, ``"run"`` or ``"file"`` by the rules of the module
    docstring; a reference that is none of them is a one-line ``ConfigError``."""
    if not isinstance(ref, str) or not ref.strip():
        raise ConfigError(f"a controller reference must be a non-empty string, got {ref!r}; "
                          f"accepted: {ACCEPTED}")
    name, _ = outside.split_pin(ref)
    if outside.is_callable_ref(name):
        return "callable"
    if is_bare(name) and name in _baseline_names():
        return "baseline"
    p = Path(name)
    if p.is_dir():
        return "run"
    if outside.is_file_ref(name):
        return "file"
    if p.exists():
        raise ConfigError(f"{name!r} is a file but not a policy file; accepted: {ACCEPTED}")
    raise ConfigError(f"{name!r} is not a baseline name and no such file or folder exists; "
                      f"accepted: {ACCEPTED}")


def policy_factory(cfg: dict[str, Any], model: Any, normalizer: Any | None, label: str):
    """``factory(nominal, num_envs)`` of a policy: the policy alone, or the hybrid on its base
    controller when the run config's ``residual`` or ``schedule`` is enabled."""
    task, res = cfg["task"], cfg.get("residual", {})
    sched = cfg.get("schedule", {})
    if cfg.get("team", {}).get("mode", "none") != "none":
        return team_factory(cfg, model, normalizer, label)

    def factory(nominal: Any, num_envs: int):
        policy = PolicyController(model, normalizer, task, num_envs,
                                  cfg.get("memory", {}).get("history", 0))
        if sched.get("enabled"):
            base = make_controller(task, sched["base"], nominal, num_envs)
            return ScheduledController(base, policy, sched["bound"], sched["hold"],
                                       sched.get("delay_estimate", False), nominal)
        if not res.get("enabled"):
            return policy
        base = base_controller(task, nominal, num_envs, res["base"], res["integrate"])
        return HybridController(base, policy, res["authority"], res["side"])

    factory.label = label  # type: ignore[attr-defined]
    return factory


def run_factory(run_dir: str | Path, which: str = "best"):
    """``(task, factory(nominal, num_envs), label)`` of a trained run (hybrids included)."""
    from smc_gym.agents.learning import team  # SB3 and torch: only for a run folder

    cfg = read_run_config(run_dir)
    model, norm = load_model(run_dir, which, team.custom_objects(cfg))
    label = f"{cfg['name']}/{cfg['train']['seed']}"
    factory = policy_factory(cfg, model, norm, label)
    factory.scenario = cfg["scenario"]  # type: ignore[attr-defined]
    factory.env = dict(cfg.get("env") or {})  # type: ignore[attr-defined]
    return cfg["task"], factory, label


def _run_folder(ref: str) -> tuple[str, Any, str]:
    p = Path(ref)
    if not (p / "config.yaml").is_file():
        also = (f"; the baseline {p.name} is written without a path: {p.name}"
                if p.name in _baseline_names() else
                "; give a run folder such as runs/<name>/<seed> or a baseline name")
        raise ConfigError(f"{ref!r} is a folder but not a run folder (no config.yaml){also}")
    return run_factory(ref)


def controller_factory(ref: str | os.PathLike[str], task: str | None = None
                       ) -> tuple[str, ControllerRef, str]:
    """``(task, controller, label)`` of any reference (module docstring): a baseline name
    (with ``task``; ``controller`` is the name), a ``module:callable`` (with ``task``), a run
    folder or a policy file (their own task, checked against ``task`` if given). A factory
    may carry ``scenario`` and ``env``: the scenario and overrides it was trained on."""
    ref = os.fspath(ref) if isinstance(ref, os.PathLike) else ref
    kind = reference_kind(ref)
    name, _ = outside.split_pin(ref)
    folder = Path(name).is_dir() and is_bare(name)
    if kind == "baseline":
        where = f"; for the folder {name!r} write ./{name}" if folder else ""
        if task is None:
            raise ConfigError(f"{name!r} is a baseline name and needs --task (one of "
                              f"{', '.join(_tasks())}){where}")
        if name not in _baseline_names(task):
            raise ConfigError(f"unknown {task} controller {name!r}; accepted: "
                              f"{', '.join(_baseline_names(task))}{where}")
        return task, name, name
    if kind == "callable":
        if task is None:
            raise ConfigError(f"{name!r} is a module:callable and needs --task (one of "
                              f"{', '.join(_tasks())})")
        return outside.callable_factory(ref, task)
    if kind == "file":
        return outside.file_factory(ref, task)
    run_task, factory, label = _run_folder(name)
    if task is not None and task != run_task:
        raise ConfigError(f"run {name!r} was trained on task {run_task}, not {task}")
    return run_task, factory, label


def _tasks() -> list[str]:
    from smc_gym.tasks import TASK_SPECS

    return list(TASK_SPECS)


def fixed_factory(ref: str) -> ControllerFactory:
    """``factory(nominal, num_envs)`` of a mixed team's fixed side: a bilateral baseline name,
    or any other reference to a bilateral controller (run folder, module:callable, policy
    file)."""
    from smc_gym.agents.learning import team

    name = outside.split_pin(ref)[0] if isinstance(ref, str) else ref
    if not isinstance(name, str) or (is_bare(name) and not outside.is_callable_ref(name) and (
            name in _baseline_names() or not Path(name).is_dir())):
        return team.baseline_factory(name)  # its error lists the bilateral baselines
    _, factory, _ = controller_factory(ref, task=team.TEAM_TASK)
    return factory


def team_factory(cfg: dict[str, Any], model: Any, normalizer: Any | None, label: str):
    """``factory(nominal, num_envs)`` of a team run."""
    from smc_gym.agents.learning import team
    from smc_gym.agents.learning.team import LEARNERS, TeamController, fixed_side

    mode = cfg["team"]["mode"]
    learners = LEARNERS[mode]
    fixed = fixed_factory(cfg["team"]["fixed"]) if fixed_side(mode) else None

    def factory(nominal: Any, num_envs: int) -> TeamController:
        policy = PolicyController(model, normalizer, team.TEAM_TASK, num_envs)
        return TeamController(policy, learners, fixed(nominal, num_envs) if fixed else None,
                              num_envs)

    factory.label = label  # type: ignore[attr-defined]
    return factory
