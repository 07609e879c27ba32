"""The bilateral task as a BenchMARL task: master and slave as two agents of one group.

BenchMARL (https://github.com/facebookresearch/BenchMARL) trains multi-agent algorithms (MAPPO,
IPPO, MASAC, ...) on tasks that it reads as TorchRL envs. A task of one's own is a
``TaskClass`` (how to build the env and read its specs) plus a ``Task`` enum naming the tasks;
this file is that pair for ``smc_gym.pz.bilateral_v0``: the PettingZoo parallel env wrapped in
TorchRL's ``PettingZooWrapper``. Nothing here is part of the smc-gym package, and smc-gym does
not depend on BenchMARL::

    pip install "smc-gym[marl]" benchmarl          # benchmarl brings torchrl and torch
    python examples/benchmarl_task.py              # build the env, check its specs, step it
    python examples/benchmarl_task.py --train      # a short MAPPO run (a smoke run, not a result)

In your own code::

    from benchmarl_task import SmcGymTask
    task = SmcGymTask.BILATERAL.get_task(config={"scenario": "randomized", "max_cycles": 2000})
    Experiment(task=task, algorithm_config=MappoConfig.get_from_yaml(), ...).run()

``get_task(config=...)`` is the way in: BenchMARL's ``get_task()`` without a config reads
``benchmarl/conf/task/smc_gym/bilateral.yaml`` from BenchMARL's own install tree, which this
example does not write. The config keys are those of :data:`DEFAULTS`; every other key is an
argument of ``smc_gym.pz.bilateral_v0.parallel_env`` (a ``BilateralParams`` field), checked by
the env.

The group: both agents are in one group ``"agents"`` (their spaces are the same, 11
observations and 1 action each), so a centralised critic (MAPPO's) sees both sides; set
``share_policy_params=False`` in the experiment config (``ExperimentConfig``; BenchMARL's
default shares them) to give master and slave their own policies, as their roles differ (the
master answers for force reflection, the slave for position tracking). ``group_map:
one_per_agent`` puts each agent in its own group instead.
The rewards are the PettingZoo env's per-agent rewards (``w_shared`` mixes in the other
side's term; ``w_shared=1.0`` makes the task fully cooperative).

Checked with BenchMARL 1.5.2, TorchRL 0.11.1, PettingZoo 1.28.0 and torch 2.13.0 (CPU):
``python examples/benchmarl_task.py`` and ``--train`` both run (``tests/test_rough_edges.py``
builds and steps the env when benchmarl is installed; it skips otherwise). Mind the speed:
TorchRL's ``PettingZooWrapper`` stepped this env at about 300 steps/s on a 2-core x86_64
machine, where the PettingZoo env alone steps at about 29,000/s, so the two MAPPO iterations
of 2,000 frames of ``--train`` took about two minutes; smc-gym's own two-agent training
(``smc-gym train configs/train/bilateral_two_agent_*.yaml``, docs/training.md) steps the
batched simulator instead. Scoring a trained team against the SMC goes through smc-gym's own
path: export each side's policy and evaluate it as an outside policy
(docs/outside_policies.md).
"""

from __future__ import annotations

import argparse
import copy
from collections.abc import Callable
from typing import Any

from benchmarl.environments.common import Task, TaskClass
from torchrl.data import Composite
from torchrl.envs import EnvBase, PettingZooWrapper
from torchrl.envs.utils import MarlGroupMapType

#: the task's own config keys and their defaults; any other key goes to the env
DEFAULTS: dict[str, Any] = {
    "scenario": "sponge",      # smc-gym list --task bilateral
    "max_cycles": None,        # None: the scenario's time_limit ends the episode
    "group_map": "all_in_one",  # or "one_per_agent"
}
GROUP_MAPS = {"all_in_one": MarlGroupMapType.ALL_IN_ONE_GROUP,
              "one_per_agent": MarlGroupMapType.ONE_GROUP_PER_AGENT}


class SmcGymBilateralClass(TaskClass):
    """How BenchMARL builds and reads the bilateral PettingZoo env (``self.config``: the keys of
    :data:`DEFAULTS` plus env arguments)."""

    def _config(self) -> tuple[dict[str, Any], dict[str, Any]]:
        cfg = {**DEFAULTS, **copy.deepcopy(self.config or {})}
        if cfg["group_map"] not in GROUP_MAPS:
            raise ValueError(f"group_map must be one of {', '.join(GROUP_MAPS)}, got "
                             f"{cfg['group_map']!r}")
        own = {k: cfg.pop(k) for k in ("group_map",)}
        return own, cfg

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None,
                    device: Any) -> Callable[[], EnvBase]:
        # The PettingZoo env is one episode at a time: BenchMARL batches num_envs of them
        # itself (a SerialEnv), so num_envs is not passed on. Actions are continuous only.
        own, env_kwargs = self._config()

        def make() -> EnvBase:
            from smc_gym.pz import bilateral_v0

            return PettingZooWrapper(
                env=bilateral_v0.parallel_env(**env_kwargs), seed=seed,
                device=device, return_state=False, categorical_actions=True,
                group_map=GROUP_MAPS[own["group_map"]], done_on_any=True)

        return make

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return False

    def has_render(self, env: EnvBase) -> bool:
        return False  # rgb_array frames exist, but BenchMARL's video logging is not wired here

    def max_steps(self, env: EnvBase) -> int:
        """The evaluation rollout's length: ``max_cycles``, or the scenario's
        ``time_limit / control_dt`` if that is shorter."""
        from smc_gym.bilateral.env import Bilateral1DEnv

        _, env_kwargs = self._config()
        kw = dict(env_kwargs)
        scenario, cap = kw.pop("scenario"), kw.pop("max_cycles")
        kw.pop("render_mode", None)
        steps = int(Bilateral1DEnv.scenarios.get(scenario).base(kw).max_steps)
        return steps if cap is None else min(steps, int(cap))

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return env.group_map

    def observation_spec(self, env: EnvBase) -> Composite:
        return self._group_keys(env, keep="observation")

    def info_spec(self, env: EnvBase) -> Composite | None:
        return self._group_keys(env, keep="info")

    def state_spec(self, env: EnvBase) -> Composite | None:
        return None

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        return None

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec

    @staticmethod
    def env_name() -> str:
        return "smc_gym"

    @staticmethod
    def _group_keys(env: EnvBase, keep: str) -> Composite:
        """The observation spec with only ``(group, keep)`` in each group."""
        spec = env.observation_spec.clone()
        for group in env.group_map:
            for key in list(spec[group].keys()):
                if key != keep:
                    del spec[group][key]
        return spec


class SmcGymTask(Task):
    """The smc-gym tasks BenchMARL can run (one: the bilateral task)."""

    BILATERAL = None

    @staticmethod
    def associated_class() -> type[TaskClass]:
        return SmcGymBilateralClass


def check(task: TaskClass, steps: int = 5) -> None:
    """Build the env as BenchMARL does, check its specs with TorchRL and step it."""
    from torchrl.envs.utils import check_env_specs

    env = task.get_env_fun(num_envs=1, continuous_actions=True, seed=0, device="cpu")()
    check_env_specs(env)
    td = env.rollout(steps)
    print(f"group map {task.group_map(env)}, max_steps {task.max_steps(env)}; "
          f"{steps} random steps: {tuple(td.batch_size)}, observation "
          f"{tuple(td['agents', 'observation'].shape)}")
    env.close()


def train(task: TaskClass) -> None:
    """A short MAPPO run on CPU: it shows the task trains, not what MAPPO reaches."""
    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig

    cfg = ExperimentConfig.get_from_yaml()
    cfg.sampling_device = cfg.train_device = "cpu"
    cfg.max_n_iters = 2
    cfg.on_policy_collected_frames_per_batch = 2000
    cfg.on_policy_n_envs_per_worker = 1
    cfg.on_policy_n_minibatch_iters = 1
    cfg.on_policy_minibatch_size = 500
    cfg.evaluation = False
    cfg.loggers = []
    cfg.create_json = False
    cfg.checkpoint_at_end = False
    algorithm = MappoConfig.get_from_yaml()
    algorithm.share_param_critic = True
    Experiment(task=task, algorithm_config=algorithm, model_config=MlpConfig.get_from_yaml(),
               critic_model_config=MlpConfig.get_from_yaml(), seed=0, config=cfg).run()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--train", action="store_true", help="also run two MAPPO iterations")
    args = p.parse_args()
    task = SmcGymTask.BILATERAL.get_task(config={"scenario": "sponge", "max_cycles": 500})
    check(task)
    if args.train:
        train(task)


if __name__ == "__main__":
    main()
