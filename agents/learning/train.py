"""Train a stable-baselines3 agent from a resolved run config (``smc_gym.agents.learning.config``).

Read from top to bottom, a run is:

1. seeds, all from ``smc_gym.agents.core.seeds``: ``train.seed`` s gives the algorithm seed (torch,
NumPy,
   the action space) and the training env seeds ``train_env_seed(s, i)``; validation uses the
   validation seeds and the final evaluation the evaluation seeds, disjoint ranges that no run
   trains on;
2. envs: the task's native vector env (or the residual hybrid over it) in same-step autoreset
   mode, through :class:`smc_gym.agents.learning.sb3_vec.SB3VecEnv`, ``VecMonitor`` and
   ``VecNormalize``;
3. learning in chunks of one rollout (PPO) or ``OFF_POLICY_CHUNK`` steps per env (SAC, TD3):
   between chunks the runner validates, checkpoints and checks for Ctrl-C, so an interrupted run
   stops on a chunk boundary and ``--resume`` continues with no lost or repeated env step;
4. at the end: the final model, the best model by validation cost, ``eval.json`` (the policy
   and the SMC on the same evaluation seeds) and ``compute.json``.

The run folder ``runs/<name>/<seed>/`` holds ``config.yaml`` (resolved), ``command.txt``,
``versions.json``, ``model.zip``, ``vecnormalize.pkl``, ``best_model.zip`` and
``best_vecnormalize.pkl``, ``progress.csv``, ``checkpoint/``, ``eval.json``, ``compute.json`` and
``tb/`` when tensorboard is installed. Every file is written atomically.
"""

from __future__ import annotations

import csv
import io
import json
import os
import pickle
import shutil
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from smc_gym.agents.core.io import atomic_write_bytes, atomic_write_text, versions
from smc_gym.agents.core.rollout import evaluate_batched, evaluate_reference
from smc_gym.agents.core.seeds import (
    algorithm_seed,
    check_training_seed,
    eval_seeds,
    train_env_seed,
    validation_seeds,
)
from smc_gym.agents.core.selection import mean_log_cost
from smc_gym.agents.core.stats import summarize
from smc_gym.agents.learning import lr_schedule
from smc_gym.agents.learning.config import ON_POLICY
from smc_gym.agents.learning.lr_schedule import LR_KEYS
from smc_gym.agents.learning.policy import (
    BEST_MODEL,
    BEST_NORM,
    CONFIG,
    MODEL,
    NORM,
    algo_class,
    learning_code_version,
    learning_versions,
)
from smc_gym.agents.learning.refs import fixed_factory, policy_factory
from smc_gym.config import ConfigError
from smc_gym.scenarios import selected_on_test
from smc_gym.tasks import TASK_SPECS

#: env steps per env between two checks of an off-policy run
OFF_POLICY_CHUNK = 256
PROGRESS_FIELDS = ("steps", "seconds", "cpu_seconds", "env_seconds", "train_reward",
                   "train_ep_len", "val_cost_mean", "val_cost_median", "val_cost_geomean",
                   "val_failures")


def run_dir_for(cfg: dict[str, Any], root: str | Path = "runs") -> Path:
    return Path(root) / cfg["name"] / str(cfg["train"]["seed"])


def finished_run(run_dir: Path) -> bool:
    """A run folder that is done: its model and compute record written (training and its
    final evaluation over). A benchmark's train cell reuses such a folder rather than train."""
    return (run_dir / "compute.json").is_file() and (run_dir / "model.zip").is_file()


# --- files ---------------------------------------------------------------------------------------

def write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def _save_model(model: Any, path: Path) -> None:
    # the temporary name has a suffix, so SB3 does not append ".zip" to it; the file holds
    # SB3's own objects only, so plain SB3 loads it without smc_gym
    with lr_schedule.saved_plain(model):
        atomic_write_bytes(path, lambda tmp: model.save(tmp))


def _save_norm(env: Any, path: Path) -> None:
    # VecNormalize pickles its statistics without the env (its __getstate__)
    atomic_write_bytes(path, lambda tmp: env.save(tmp))


# --- envs and algorithms -------------------------------------------------------------------------

class EnvTimer:
    """Seconds spent inside the vector env's ``step_wait`` (env plus adapter)."""

    def __init__(self, venv: Any) -> None:
        self.venv, self.seconds = venv, 0.0
        inner = venv.step_wait

        def timed():
            t0 = time.perf_counter()
            out = inner()
            self.seconds += time.perf_counter() - t0
            return out

        venv.step_wait = timed


def make_train_env(cfg: dict[str, Any], norm_path: Path | None = None):
    """``(VecNormalize env, EnvTimer)`` for a run (statistics loaded from ``norm_path``)."""
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from smc_gym.agents.learning.residual import ResidualVectorEnv
    from smc_gym.agents.learning.sb3_vec import SB3VecEnv

    spec = TASK_SPECS[cfg["task"]]
    n, res, team = cfg["train"]["num_envs"], cfg["residual"], _team(cfg)
    if team["mode"] != "none":
        from smc_gym.agents.learning.team import TeamVectorEnv

        venv = TeamVectorEnv(n, cfg["scenario"], team["mode"], fixed_factory(team["fixed"]),
                             autoreset_mode=AutoresetMode.SAME_STEP, **cfg["env"])
    elif res["enabled"]:
        venv = ResidualVectorEnv(cfg["task"], n, cfg["scenario"], res["authority"],
                                 res["integrate"], res["side"], res["base"],
                                 autoreset_mode=AutoresetMode.SAME_STEP, **cfg["env"])
    elif cfg.get("schedule", {}).get("enabled"):
        from smc_gym.agents.learning.scheduled import ScheduledVectorEnv

        s = cfg["schedule"]
        venv = ScheduledVectorEnv(cfg["task"], n, cfg["scenario"], s["bound"], s["hold"],
                                  s["base"], s.get("delay_estimate", False),
                                  autoreset_mode=AutoresetMode.SAME_STEP, **cfg["env"])
    else:
        venv = gym.make_vec(spec.env_id, num_envs=n, scenario=cfg["scenario"],
                            autoreset_mode=AutoresetMode.SAME_STEP, **cfg["env"])
    k = cfg.get("memory", {}).get("history", 0)
    if k:
        from smc_gym.history import VectorObsHistory

        venv = VectorObsHistory(venv, k)
    sb3 = SB3VecEnv(venv)
    timer = EnvTimer(sb3)
    # env i starts from train_env_seed(s, i) = train_env_seed(s, 0) + i (VecEnv.seed semantics);
    # SB3's constructor seeds the env again with the algorithm seed: seed_train_env undoes that
    sb3.seed(train_env_seed(cfg["train"]["seed"], 0))
    mon = VecMonitor(sb3)
    nm = cfg["normalize"]
    gamma = cfg["algo"].get("gamma", 0.99)
    if nm.get("reward_floor"):
        from smc_gym.agents.learning.sb3_vec import RewardFloor, discounted_floor

        cost_max = cfg["env"].get("step_cost_max", spec.params_cls.step_cost_max)
        mon = RewardFloor(mon, discounted_floor(cost_max, gamma))
    if norm_path is not None and norm_path.exists():
        env = VecNormalize.load(str(norm_path), mon)
        env.training = True
    else:
        env = VecNormalize(mon, norm_obs=nm["obs"], norm_reward=nm["reward"],
                           clip_obs=nm["clip_obs"], clip_reward=nm["clip_reward"], gamma=gamma)
    return env, timer


def _team(cfg: dict[str, Any]) -> dict[str, Any]:
    return cfg.get("team") or {"mode": "none", "fixed": "smc"}


def rows_per_sim_step(cfg: dict[str, Any]) -> int:
    """SB3 env steps (agent rows) per simulated step: 2 for a shared or independent pair."""
    from smc_gym.agents.learning.team import LEARNERS

    mode = _team(cfg)["mode"]
    return 1 if mode == "none" else len(LEARNERS[mode])


def _policy_kwargs(raw: dict[str, Any] | None) -> dict[str, Any]:
    """``policy_kwargs`` of the config with the activation named by a string as its class."""
    import torch

    kw = dict(raw or {})
    if "activation_fn" in kw:
        kw["activation_fn"] = {
            "tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU,
            "leaky_relu": torch.nn.LeakyReLU, "gelu": torch.nn.GELU, "silu": torch.nn.SiLU,
        }[kw["activation_fn"]]
    return kw


def seed_train_env(cfg: dict[str, Any], model: Any) -> None:
    """Seed training env i with ``train_env_seed(s, i)`` for its next reset. SB3's constructor
    (and ``load``) seeds it with ``algorithm seed + i``, which would make the env streams of
    neighbouring training seeds overlap."""
    model.get_env().seed(train_env_seed(cfg["train"]["seed"], 0))


def make_model(cfg: dict[str, Any], env: Any, tb_dir: Path | None):
    from stable_baselines3.common.noise import NormalActionNoise

    a = dict(cfg["algo"])
    cls = algo_class(a.pop("name"))
    for key in LR_KEYS:
        a.pop(key, None)
    if "learning_rate" in a:
        a["learning_rate"] = lr_schedule.learning_rate(cfg["algo"],
                                                       cfg["train"]["total_timesteps"])
    a["policy_kwargs"] = _policy_kwargs(a.get("policy_kwargs"))
    std = a.pop("action_noise_std", None)
    if std:
        dim = env.action_space.shape[0]
        a["action_noise"] = NormalActionNoise(np.zeros(dim), np.full(dim, float(std)))
    policy: Any = "MlpLstmPolicy" if cfg["algo"]["name"] == "recurrent_ppo" else "MlpPolicy"
    if _team(cfg)["mode"] == "independent":
        from smc_gym.agents.learning.team import PerAgentPolicy

        policy = PerAgentPolicy
    model = cls(policy, env, seed=algorithm_seed(cfg["train"]["seed"]), device="cpu", verbose=0,
                tensorboard_log=str(tb_dir) if tb_dir else None, **a)
    if cfg["residual"]["enabled"] or cfg.get("schedule", {}).get("enabled"):
        zero_final_layer(model)
    return model


def zero_final_layer(model: Any) -> None:
    """Make the deterministic policy output exactly zero: an untrained hybrid is the SMC.

    The last linear layer of the actor gets zero weights and bias (PPO: ``action_net``; SAC:
    ``actor.mu``; TD3: the last linear layer of ``actor.mu`` and of its target). Gradients
    still reach it, so learning starts from the SMC instead of from a random correction.
    """
    import torch

    def zero(layer: torch.nn.Module) -> None:
        with torch.no_grad():
            layer.weight.zero_()
            layer.bias.zero_()

    pol = model.policy
    if hasattr(pol, "action_net"):
        zero(pol.action_net)
        return
    for actor in (pol.actor, getattr(pol, "actor_target", None)):
        if actor is None:
            continue
        mu = actor.mu
        linear = [m for m in mu.modules() if isinstance(m, torch.nn.Linear)] \
            if isinstance(mu, torch.nn.Sequential) else [mu]
        zero(linear[-1])


def _load_model(cfg: dict[str, Any], path: Path, env: Any, tb_dir: Path | None):
    model = algo_class(cfg["algo"]["name"]).load(
        path, env=env, device="cpu", tensorboard_log=str(tb_dir) if tb_dir else None)
    lr_schedule.install(model, cfg["algo"], cfg["train"]["total_timesteps"])
    return model


def _chunk(cfg: dict[str, Any]) -> int:
    n = cfg["train"]["num_envs"] * rows_per_sim_step(cfg)
    if cfg["algo"]["name"] in ON_POLICY:
        return cfg["algo"].get("n_steps", 2048) * n
    return OFF_POLICY_CHUNK * n


# --- validation ----------------------------------------------------------------------------------

def _stats_only(env: Any):
    """A frozen copy of a VecNormalize's statistics, without its env."""
    norm = pickle.loads(pickle.dumps(env))  # VecNormalize pickles without its env
    norm.training = False
    return norm


def validate(cfg: dict[str, Any], model: Any, env: Any) -> dict[str, float]:
    seeds = validation_seeds(cfg["eval"]["validation_episodes"])
    norm = _stats_only(env) if cfg["normalize"]["obs"] else None
    ms = evaluate_batched(cfg["task"], policy_factory(cfg, model, norm, cfg["name"]),
                          cfg["scenario"], seeds, env_overrides=cfg["env"])
    c = np.array([m["cost"] for m in ms])
    return {"val_cost_mean": float(c.mean()), "val_cost_median": float(np.median(c)),
            # the benchmark's statistic: the model kept is the one it would score best
            "val_cost_geomean": float(np.exp(mean_log_cost(c))),
            "val_failures": int(sum(m["failed"] for m in ms)), "val_costs": c.tolist()}


# --- the run -------------------------------------------------------------------------------------

class _Interrupt:
    """First Ctrl-C: finish the chunk, checkpoint, stop. A second one stops at once."""

    def __init__(self) -> None:
        self.requested = False
        self._old = None

    def __enter__(self):
        self._old = signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc):
        signal.signal(signal.SIGINT, self._old)


def _append_progress(path: Path, row: dict[str, Any]) -> None:
    old = path.read_text() if path.exists() else ""
    # a run resumed from a file with other columns keeps its columns: rows stay aligned
    fields = next(csv.reader([old.partition("\n")[0]])) if old else list(PROGRESS_FIELDS)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields)
    if not old:
        w.writeheader()
    w.writerow({k: row.get(k, "") for k in fields})
    atomic_write_text(path, old + buf.getvalue())


def _train_reward(model: Any) -> tuple[float | str, float | str]:
    buf = list(model.ep_info_buffer or [])
    if not buf:
        return "", ""
    return (float(np.mean([e["r"] for e in buf])), float(np.mean([e["l"] for e in buf])))


def prepare_run_dir(cfg: dict[str, Any], run_dir: Path, command: str, force: bool) -> None:
    if run_dir.exists() and any(run_dir.iterdir()):
        if not force:
            raise ConfigError(f"run folder {str(run_dir)!r} already exists; use --resume to "
                              f"continue it or --force to start over")
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run_dir / CONFIG, yaml.safe_dump(cfg, sort_keys=False))
    atomic_write_text(run_dir / "command.txt", command + "\n")
    # the code digest lets a benchmark refuse to reuse a run that other code trained
    write_json(run_dir / "versions.json", {**versions(), **learning_versions(),
                                           "code": learning_code_version(cfg["task"])})


def train(cfg: dict[str, Any], run_dir: Path, command: str = "", resume: bool = False,
          force: bool = False, progress: bool = True,
          on_validation: Callable[[int, list[float]], bool] | None = None) -> dict[str, Any]:
    """Train (or resume) the run of ``cfg`` in ``run_dir``; returns the compute record.

    The untrained model is the first validation point (step 0) and the first candidate for
    the best model, so a run whose training never improved on its start keeps (and reports,
    ``best_steps`` = 0 in ``compute.json``) its starting point: for a hybrid, the SMC itself.
    ``on_validation(steps, costs)``, if given, sees every validation's episode costs; when it
    returns True the run stops there (``compute["stopped"]``), as a pruned tuning trial does.
    Raises :class:`KeyboardInterrupt` after writing a checkpoint if interrupted.
    """
    import torch

    check_training_seed(cfg["train"]["seed"])
    torch.set_num_threads(cfg["train"]["torch_threads"])
    ckpt = run_dir / "checkpoint"
    state_path = ckpt / "state.json"
    if resume:
        if not state_path.is_file():
            raise ConfigError(f"{str(run_dir)!r} has no checkpoint to resume "
                              f"(checkpoint/state.json)")
        state = json.loads(state_path.read_text())
        old = (run_dir / "command.txt").read_text() if (run_dir / "command.txt").exists() else ""
        atomic_write_text(run_dir / "command.txt", old + command + "\n")  # every command of the run
    else:
        prepare_run_dir(cfg, run_dir, command, force)
        state = {"steps": 0, "seconds": 0.0, "cpu_seconds": 0.0, "env_seconds": 0.0,
                 "best_val_cost": None, "best_steps": None, "last_validation": None,
                 "last_checkpoint": 0}
    try:
        import tensorboard  # noqa: F401

        tb_dir: Path | None = run_dir / "tb"
    except ImportError:
        tb_dir = None
    env, timer = make_train_env(cfg, ckpt / NORM if resume else None)
    model = (_load_model(cfg, ckpt / MODEL, env, tb_dir) if resume
             else make_model(cfg, env, tb_dir))
    if tb_dir is not None:
        from stable_baselines3.common.logger import configure

        # one writer for the run: SB3 opens a new one (a thread and an event file) at every
        # learn call, one per chunk, and never closes the last
        model.set_logger(configure(str(tb_dir), ["tensorboard"]))
    seed_train_env(cfg, model)
    if resume and cfg["algo"]["name"] not in ON_POLICY and (ckpt / "replay_buffer.pkl").exists():
        model.load_replay_buffer(ckpt / "replay_buffer.pkl")
    total, chunk = cfg["train"]["total_timesteps"], _chunk(cfg)
    val_freq, ckpt_freq = cfg["eval"]["validation_freq"], cfg["train"]["checkpoint_freq"]
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    base = dict(state)
    validating = [0.0]  # CPU-s of this process's validations

    def elapsed() -> dict[str, float]:
        return {"seconds": base["seconds"] + time.perf_counter() - t_wall,
                "cpu_seconds": base["cpu_seconds"] + time.process_time() - t_cpu,
                "env_seconds": base["env_seconds"] + timer.seconds,
                "validation_cpu_seconds": base.get("validation_cpu_seconds", 0.0)
                + validating[0]}

    def checkpoint() -> None:
        ckpt.mkdir(exist_ok=True)
        _save_model(model, ckpt / MODEL)
        _save_norm(env, ckpt / NORM)
        if cfg["algo"]["name"] not in ON_POLICY:
            atomic_write_bytes(ckpt / "replay_buffer.pkl",
                               lambda tmp: model.save_replay_buffer(tmp))
        write_json(state_path, {**state, **elapsed(), "steps": int(model.num_timesteps)})

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, initial=int(model.num_timesteps), unit="step",
                   desc=f"train {cfg['name']}/{cfg['train']['seed']}", dynamic_ncols=True)
    def validation(row: dict[str, Any]) -> bool:
        """Validate into ``row``; keep the model if best; True if ``on_validation`` stops."""
        t0 = time.process_time()
        val = validate(cfg, model, env)
        validating[0] += time.process_time() - t0
        costs = val.pop("val_costs")
        row.update(val)
        state["last_validation"] = int(model.num_timesteps)
        best = state["best_val_cost"]
        if best is None or row["val_cost_geomean"] < best:
            state["best_val_cost"] = row["val_cost_geomean"]
            state["best_steps"] = int(model.num_timesteps)
            _save_model(model, run_dir / BEST_MODEL)
            _save_norm(env, run_dir / BEST_NORM)
        if bar is not None:
            bar.set_postfix(val_cost=f"{row['val_cost_geomean']:.3g}")
        return bool(on_validation is not None and on_validation(int(model.num_timesteps), costs))

    interrupted = stopped = False
    if state.get("last_validation") is None:  # a fresh run: the untrained model first
        row = {"steps": 0, **elapsed()}
        stopped = validation(row)
        _append_progress(run_dir / "progress.csv", row)
    with _Interrupt() as stop:
        while model.num_timesteps < total and not stopped:
            before = model.num_timesteps
            # SB3 sees each chunk as a whole run; the schedule needs the run's step count
            lr_schedule.set_chunk_end(model, min(before + chunk, total))
            model.learn(total_timesteps=min(chunk, total - before), reset_num_timesteps=False,
                        progress_bar=False)
            # SB3 dumps its log before it trains and starts a new logger per learn call: the
            # chunk's training diagnostics (losses, approx_kl, learning rate) reach
            # tensorboard only if dumped here
            model.logger.dump(step=model.num_timesteps)
            state["steps"] = int(model.num_timesteps)
            if bar is not None:
                bar.update(model.num_timesteps - before)
            row = {"steps": model.num_timesteps, **elapsed()}
            row["train_reward"], row["train_ep_len"] = _train_reward(model)
            done = model.num_timesteps >= total
            if model.num_timesteps - state["last_validation"] >= val_freq or done:
                stopped = validation(row)
            _append_progress(run_dir / "progress.csv", row)
            if ckpt_freq and model.num_timesteps - state["last_checkpoint"] >= ckpt_freq:
                state["last_checkpoint"] = int(model.num_timesteps)
                checkpoint()
            if stop.requested and not done:
                interrupted = True
                break
    if bar is not None:
        bar.close()
    checkpoint()
    model.logger.close()
    if interrupted:
        raise KeyboardInterrupt(f"interrupted at step {model.num_timesteps} of {total}; "
                                f"checkpoint written, continue with: smc-gym train --resume "
                                f"{run_dir}")
    _save_model(model, run_dir / MODEL)
    _save_norm(env, run_dir / NORM)
    env.close()
    spent = elapsed()
    compute = {"env_steps": int(model.num_timesteps),
               "sim_steps": int(model.num_timesteps) // rows_per_sim_step(cfg), **spent,
               "env_share": spent["env_seconds"] / max(spent["seconds"], 1e-9),
               # the evaluation engine's part of the run (design goal: at most 10 %)
               "validation_share": (spent["validation_cpu_seconds"]
                                    / max(spent["cpu_seconds"], 1e-9)),
               "torch_threads": cfg["train"]["torch_threads"], "cpu_count": os.cpu_count(),
               "best_val_cost": state["best_val_cost"], "best_steps": state["best_steps"],
               "stopped": stopped}
    write_json(run_dir / "compute.json", compute)
    return compute


#: beside the run folders (``<runs-dir>/.reference/``): the SMC's metrics per scenario and seeds
REFERENCE_CACHE = ".reference"


def final_evaluation(cfg: dict[str, Any], run_dir: Path, progress: bool = True
                     ) -> dict[str, Any]:
    """The run's best policy and the SMC on the same evaluation seeds of the training scenario
    and of ``eval.final_scenarios``; written to ``eval.json``."""
    from smc_gym.agents.learning.refs import run_factory

    task, factory, label = run_factory(run_dir)
    seeds = list(eval_seeds(cfg["eval"]["final_episodes"]))
    out: dict[str, Any] = {"run": label, "episodes": len(seeds), "seeds": [seeds[0], seeds[-1]],
                           "scenarios": {}}
    scenarios = list(dict.fromkeys([cfg["scenario"], *cfg["eval"]["final_scenarios"]]))
    for sc in scenarios:
        env_kw = cfg["env"] if sc == cfg["scenario"] else {}
        learned = evaluate_batched(task, factory, sc, seeds, env_overrides=env_kw,
                                   progress=progress)
        # the SMC on these seeds cannot have changed unless the code did: reused across runs
        smc = evaluate_reference(task, "smc", sc, seeds, env_kw, run_dir.parent.parent /
                                 REFERENCE_CACHE, progress=progress)
        # a training scenario that samples nothing differs from its validation episodes by
        # sensor noise only: its checkpoint was chosen on this test, so no verdict is printed
        on_test = selected_on_test(TASK_SPECS[task].scenarios, cfg["scenario"], cfg["env"], sc,
                                   env_kw)
        out["scenarios"][sc] = summarize(learned, reference=smc, selected_on_test=on_test)
    compute = run_dir / "compute.json"
    if compute.is_file():  # whether training ever beat its starting point on validation
        best_steps = json.loads(compute.read_text()).get("best_steps")
        out["best_steps"] = best_steps
        out["improved_on_start"] = None if best_steps is None else best_steps > 0
    write_json(run_dir / "eval.json", out)
    return out
