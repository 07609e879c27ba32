"""References to controllers, turned into ``(task, factory, label)``: a baseline name
(``"smc"``) or a run folder (``runs/contact_ppo/1``), so a learned policy, a residual hybrid,
a two-agent team and a baseline all go through ``smc_gym.agents.core.rollout`` the same way::

    task, factory, label = controller_factory("runs/contact_ppo/1")
    metrics = evaluate_batched(task, factory, "heldout", eval_seeds(100))
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from smc_gym.agents.learning import team
from smc_gym.agents.learning.policy import PolicyController, load_model, read_run_config
from smc_gym.agents.learning.residual import HybridController, base_controller
from smc_gym.agents.learning.scheduled import ScheduledController
from smc_gym.agents.learning.team import LEARNERS, TeamController, fixed_side
from smc_gym.baselines import make_controller
from smc_gym.config import ConfigError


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
            return ScheduledController(base, policy, sched["bound"], sched["hold"])
        if not res.get("enabled"):
            return policy
        base = base_controller(task, nominal, num_envs, res["base"], res["integrate"])
        return HybridController(base, policy, res["authority"], res["side"])

    factory.label = label  # type: ignore[attr-defined]
    return factory


def run_factory(run_dir: str | Path, which: str = "best"):
    """``(task, factory(nominal, num_envs), label)`` of a trained run (hybrids included)."""
    cfg = read_run_config(run_dir)
    model, norm = load_model(run_dir, which, team.custom_objects(cfg))
    label = f"{cfg['name']}/{cfg['train']['seed']}"
    return cfg["task"], policy_factory(cfg, model, norm, label), label


def controller_factory(ref: str, task: str | None = None):
    """``(task, controller, label)`` of a baseline name (with ``task``) or a run folder."""
    from smc_gym.baselines import CONTROLLERS

    if Path(ref).is_dir():
        run_task, factory, label = run_factory(ref)
        if task is not None and task != run_task:
            raise ConfigError(f"run {ref!r} was trained on task {run_task}, not {task}")
        return run_task, factory, label
    if task is None:
        raise ConfigError(f"{ref!r} is not a run folder; a baseline name needs --task")
    if ref not in CONTROLLERS[task]:
        raise ConfigError(f"unknown {task} controller or run folder {ref!r}; accepted: "
                          f"{', '.join(CONTROLLERS[task])} or a run folder runs/<name>/<seed>")
    return task, ref, ref


def fixed_factory(ref: str):
    """``factory(nominal, num_envs)`` of a mixed team's fixed side: a bilateral baseline name
    or a run folder of a trained bilateral controller."""
    if Path(ref).is_dir():
        _, factory, _ = controller_factory(ref, task=team.TEAM_TASK)
        return factory
    return team.baseline_factory(ref)


def team_factory(cfg: dict[str, Any], model: Any, normalizer: Any | None, label: str):
    """``factory(nominal, num_envs)`` of a team run."""
    mode = cfg["team"]["mode"]
    learners = LEARNERS[mode]
    fixed = fixed_factory(cfg["team"]["fixed"]) if fixed_side(mode) else None

    def factory(nominal: Any, num_envs: int) -> TeamController:
        policy = PolicyController(model, normalizer, team.TEAM_TASK, num_envs)
        return TeamController(policy, learners, fixed(nominal, num_envs) if fixed else None,
                              num_envs)

    factory.label = label  # type: ignore[attr-defined]
    return factory
