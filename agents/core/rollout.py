"""The one rollout loop: a controller on a task's native vector env, one episode per seed,
recorded as :class:`Trajectory` objects (the ``info`` signals as arrays).

A controller is a baseline name (``smc_gym.baselines.CONTROLLERS``) or a factory
``factory(nominal, num_envs) -> Controller`` (a learned policy, a hybrid, an outside policy):
all go through :func:`rollout_batched`. :func:`run_episode` is one seed of it, and
:func:`evaluate_batched` scores the episodes with the task's metrics function
(``smc_gym.tasks.TASK_SPECS``); nothing here computes a metric itself.
"""

from __future__ import annotations

import dataclasses
import json
import shlex
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import smc_gym
from smc_gym.agents.core.io import atomic_write_bytes, jsonable, strict_json, versions
from smc_gym.baselines import Controller, make_controller
from smc_gym.config import ConfigError, check_choice
from smc_gym.tasks import TASK_SPECS

_ = smc_gym  # registers the envs


@dataclasses.dataclass
class Trajectory:
    """One episode: ``signals`` name -> array (one row per step) and its metadata.

    Row k holds the true signals at the end of step k (``t`` = (k + 1) control_dt), ``u`` is the
    input held over that step, and controller diagnostics (``sigma``, ...) are the values the
    controller computed that input from, at the start of the step.
    """

    signals: dict[str, np.ndarray]
    meta: dict[str, Any]

    def metrics(self) -> dict[str, float | None]:
        return TASK_SPECS[self.meta["task"]].metrics(self)




#: ``factory(nominal, num_envs)`` -> a batched controller (``smc_gym.baselines.Controller``).
ControllerFactory = Callable[[Any, int], Controller]
ControllerRef = str | ControllerFactory


def controller_label(controller: ControllerRef) -> str:
    """The name recorded in a trajectory's metadata: the baseline name or the factory's
    ``label`` attribute (its ``repr`` without one)."""
    if isinstance(controller, str):
        return controller
    return str(getattr(controller, "label", repr(controller)))


def build_controller(task: str, controller: ControllerRef, nominal: Any, num_envs: int,
                     overrides: dict[str, Any] | None = None) -> Controller:
    """A controller for ``num_envs`` envs from a baseline name or a factory."""
    if isinstance(controller, str):
        return make_controller(task, controller, nominal, num_envs, **(overrides or {}))
    if overrides:
        raise ValueError("controller overrides apply to baselines given by name only")
    if not callable(controller):
        raise TypeError(f"controller must be a baseline name or a factory "
                        f"(nominal, num_envs) -> Controller, got {type(controller).__name__}")
    return controller(nominal, num_envs)


def _check_seeds(seeds: Sequence[int]) -> list[int]:
    out = list(seeds)
    if not out:
        raise ValueError("seeds must be a non-empty list of non-negative ints, got []")
    for s in out:
        if isinstance(s, bool) or not isinstance(s, int | np.integer) or s < 0:
            raise ValueError(f"seeds must be non-negative ints, got {s!r}")
    return [int(s) for s in out]


def _per_env(venv: gym.vector.VectorEnv, name: str) -> list[Any]:
    """Attribute ``name`` of every sub-env (native vector env or SyncVectorEnv)."""
    base = venv.unwrapped
    if hasattr(base, "get_attr"):
        return list(base.get_attr(name))
    return list(getattr(base, name))


def _nominal(venv: gym.vector.VectorEnv) -> Any:
    base = venv.unwrapped
    return base.nominal if hasattr(base, "nominal") else base.get_attr("nominal")[0]


#: one rollout job: (scenario, env_overrides, seeds)
Job = tuple[str, dict[str, Any], list[int]]


def rollout_batched(task: str, controller: ControllerRef, scenario: str, seeds: Sequence[int],
                    env_overrides: dict[str, Any] | None = None,
                    controller_overrides: dict[str, Any] | None = None,
                    batch_size: int = 512, progress: bool = False,
                    observer: Any = None, diagnostics: bool = True) -> list[Trajectory]:
    """One episode per seed, ``batch_size`` episodes per vectorised rollout.

    Sub-env ``i`` of a batch is reset with ``seeds[i]``; an episode's record stops at its own
    end (``terminated`` or ``truncated``), while the batch runs until every episode has ended.
    ``meta["return"]`` is the episode's sum of the env's rewards. ``diagnostics=False`` leaves
    out the controller's diagnostics (``sigma``, ...), which no metric reads.

    ``observer``, if given, sees what the env reports and no controller does:
    ``observer.reset(venv, info)`` after each batch's reset and ``observer.step(info)`` after
    every step (the test suite's red-team attacks read the true state through it; the
    benchmark never passes one).
    """
    seeds = _check_seeds(seeds)
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise ValueError(f"batch_size must be an int >= 1, got {batch_size!r}")
    chunks = [seeds[i:i + batch_size] for i in range(0, len(seeds), batch_size)]
    if progress:
        from tqdm import tqdm

        chunks = tqdm(chunks, desc=f"evaluate {controller_label(controller)} on {scenario}",
                      unit="batch", leave=False)
    out: list[Trajectory] = []
    for chunk in chunks:
        (trajs,) = rollout_group(task, controller, [(scenario, dict(env_overrides or {}), chunk)],
                                 controller_overrides, observer, diagnostics)
        out.extend(trajs)
    return out


def rollout_group(task: str, controller: ControllerRef, jobs: Sequence[Job],
                  controller_overrides: dict[str, Any] | None = None, observer: Any = None,
                  diagnostics: bool = True) -> list[list[Trajectory]]:
    """The episodes of several jobs ``(scenario, env_overrides, seeds)`` of one controller on
    one task, one vector env per job, stepped in lockstep: the episodes of each job are those
    :func:`rollout_batched` gives for it alone, bit for bit.

    When the jobs share the nominal model, one controller serves the rows of all of them, so
    a learned policy runs one forward pass per step for every job at once (what a cell of a
    few hundred episodes costs is then set by the physics). This needs a controller whose
    rows are independent, as every baseline, run folder and hybrid of smc-gym is; the
    benchmark groups only those. The true signals are read from the simulator into arrays
    allocated once (the vector envs build no ``info``), except with an ``observer`` (one job
    only), which sees every step's ``info``.
    """
    spec = TASK_SPECS[check_choice("task", task, TASK_SPECS)]
    if not jobs:
        raise ValueError("rollout_group needs at least one (scenario, env_overrides, seeds) job")
    jobs = [(sc, dict(env or {}), _check_seeds(seeds)) for sc, env, seeds in jobs]
    for sc, env, _ in jobs:
        spec.scenarios.get(sc).base(env)
    if observer is not None and len(jobs) != 1:
        raise ValueError("an observer watches the rollout of one job")
    over = dict(controller_overrides or {})
    venvs = [gym.make_vec(spec.env_id, num_envs=len(seeds), scenario=sc, **env)
             for sc, env, seeds in jobs]
    try:
        return _rollout_jobs(spec, controller, jobs, venvs, over, observer, diagnostics)
    finally:
        for v in venvs:
            v.close()


def _rollout_jobs(spec: Any, controller: ControllerRef, jobs: list[Job],
                  venvs: list[gym.vector.VectorEnv], over: dict[str, Any], observer: Any,
                  diagnostics: bool) -> list[list[Trajectory]]:
    task = spec.name
    bases = [v.unwrapped for v in venvs]
    sizes = [len(seeds) for _, _, seeds in jobs]
    edges = np.cumsum([0, *sizes])
    nominals = [_nominal(v) for v in venvs]
    shared = all(nom == nominals[0] for nom in nominals[1:])
    if shared:
        ctrls = [build_controller(task, controller, nominals[0], int(edges[-1]), over)]
    else:
        ctrls = [build_controller(task, controller, nom, n, over)
                 for nom, n in zip(nominals, sizes)]
    obs, params, failure_names, horizon = [], [], [], []
    for venv, base, (_, _, seeds) in zip(venvs, bases, jobs):
        o, info = venv.reset(seed=seeds)
        if observer is not None:
            observer.reset(venv, info)
        else:
            base.step_info = False
        obs.append(o)
        params.append(_per_env(venv, "params"))  # frozen dataclasses: safe across autoresets
        failure_names.append(_per_env(venv, "failures")[0])
        horizon.append(max(int(getattr(p, "max_steps", 0)) for p in params[-1]))
    for c in ctrls:
        c.reset()
    act_shape = [v.action_space.shape for v in venvs]
    n_sig = len(spec.signals)
    # one row per step of every episode, allocated once (an episode lasts its parameters'
    # max_steps; the record grows only where a task's episodes do not say how long they are)
    rec = [np.empty((max(h, 1), n, n_sig)) for h, n in zip(horizon, sizes)]
    ended = [np.zeros(n, dtype=bool) for n in sizes]
    length = [np.zeros(n, dtype=np.int64) for n in sizes]
    returns = [np.zeros(n) for n in sizes]
    failure = [[""] * n for n in sizes]
    diag_rows: list[dict[str, list[np.ndarray]]] = [{} for _ in jobs]
    step = 0
    while not all(e.all() for e in ended):
        if shared:
            o_all = obs[0] if len(obs) == 1 else np.concatenate(obs)
            a_all = ctrls[0].act(o_all)
            actions = [a_all[edges[j]:edges[j + 1]] for j in range(len(jobs))]
            diags = ctrls[0].diagnostics() if diagnostics else {}
            diag = [{k: v[edges[j]:edges[j + 1]] for k, v in diags.items()}
                    for j in range(len(jobs))]
        else:
            actions = [c.act(o) for c, o in zip(ctrls, obs)]
            diag = [c.diagnostics() if diagnostics else {} for c in ctrls]
        if over and not all(np.isfinite(a).all() for a in actions):
            # the tuned presets are tested; a user's gains that overflow are a usage error
            raise ConfigError(
                f"controller {controller_label(controller)!r} with controller overrides "
                f"{_brief(over)} gave a non-finite action at t = "
                f"{step * nominals[0].control_dt:g} s; choose other controller.<field> values")
        for j, (venv, base) in enumerate(zip(venvs, bases)):
            if ended[j].all():
                continue  # its episodes are over; its rows of a shared controller idle
            for k, v in diag[j].items():
                diag_rows[j].setdefault(k, []).append(np.array(v, copy=True))
            obs[j], reward, terminated, truncated, info = venv.step(
                np.asarray(actions[j], dtype=np.float32).reshape(act_shape[j]))
            if observer is not None:
                observer.step(info)
            returns[j] += np.where(ended[j], 0.0, reward)
            if step >= rec[j].shape[0]:
                rec[j] = np.concatenate([rec[j], np.empty_like(rec[j])])
            rec[j][step] = base.sim.sig
            new = (terminated | truncated) & ~ended[j]
            if new.any():
                length[j][new] = step + 1
                for i in np.flatnonzero(new & terminated):
                    failure[j][i] = str(failure_names[j][int(base.sim.failure[i])])
                ended[j] |= new
        step += 1
    out = []
    for j, (scenario, env, seeds) in enumerate(jobs):
        diag = {k: np.stack(v) for k, v in diag_rows[j].items()}
        meta_common = {"task": task, "controller": controller_label(controller),
                       "scenario": scenario, "env_overrides": env, "controller_overrides": over,
                       "nominal": dataclasses.asdict(nominals[j]), "versions": versions()}
        trajs = []
        for i, seed in enumerate(seeds):
            L = int(length[j][i])
            sig = {k: rec[j][:L, i, c].copy() for c, k in enumerate(spec.signals)}
            sig.update({k: diag[k][:L, i].copy() for k in diag})
            meta = {**meta_common, "seed": seed, "failure": failure[j][i],
                    "return": float(returns[j][i]),
                    "params": jsonable(dataclasses.asdict(params[j][i]))}
            trajs.append(Trajectory(sig, meta))
        out.append(trajs)
    return out


def evaluate_batched(task: str, controller: ControllerRef, scenario: str, seeds: Sequence[int],
                     env_overrides: dict[str, Any] | None = None,
                     controller_overrides: dict[str, Any] | None = None,
                     batch_size: int = 512, progress: bool = False) -> list[dict[str, Any]]:
    """Metrics of one episode per seed (in the order of ``seeds``), from one batched rollout.

    Each dict is the task's metrics (``Trajectory.metrics``) plus ``"seed"``.
    """
    trajs = rollout_batched(task, controller, scenario, seeds, env_overrides,
                            controller_overrides, batch_size, progress, diagnostics=False)
    return [{"seed": t.meta["seed"], **t.metrics()} for t in trajs]


def evaluate_group(task: str, controller: ControllerRef, jobs: Sequence[Job],
                   controller_overrides: dict[str, Any] | None = None
                   ) -> list[list[dict[str, Any]]]:
    """:func:`evaluate_batched` of every job of :func:`rollout_group`, in one lockstep
    rollout: the same metrics, bit for bit, as each job evaluated alone."""
    groups = rollout_group(task, controller, jobs, controller_overrides, diagnostics=False)
    return [[{"seed": t.meta["seed"], **t.metrics()} for t in trajs] for trajs in groups]


def run_episode(task: str, controller: ControllerRef, scenario: str, seed: int,
                env_overrides: dict[str, Any] | None = None,
                controller_overrides: dict[str, Any] | None = None) -> Trajectory:
    """One episode of ``controller`` on ``scenario`` with ``seed`` (:func:`rollout_batched`
    with one seed).

    ``env_overrides`` are parameter fields of the task (not other ``gym.make`` arguments);
    a bad task, scenario, key or value is a one-line ``ConfigError`` raised before any work.
    """
    return rollout_batched(task, controller, scenario, [seed], env_overrides,
                           controller_overrides)[0]


def _brief(d: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in d.items())


def write_npz(traj: Trajectory, dest: str | Path) -> None:
    """The trajectory arrays plus ``meta`` (a strict JSON string) in one ``.npz`` at ``dest``."""
    meta = strict_json({"command": shlex.join(sys.argv)} | traj.meta)
    with open(dest, "wb") as fh:
        np.savez(fh, **traj.signals, meta=np.array(meta))


def save_npz(traj: Trajectory, path: Path) -> None:
    """:func:`write_npz` to ``path``, atomically."""
    atomic_write_bytes(path, lambda tmp: write_npz(traj, tmp))


def load_npz(path: Path) -> Trajectory:
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        signals = {k: data[k] for k in data.files if k != "meta"}
    return Trajectory(signals, meta)


def code_version(*extra: Path, extra_versions: Mapping[str, str] | None = None) -> str:
    """A digest of the code a baseline's episodes depend on (the physics, envs and metrics of
    ``smc_gym`` and the controllers of ``smc_gym.baselines``, plus the versions of the
    libraries that compute them): equal digests give equal episodes on equal seeds.

    ``extra`` source folders and ``extra_versions`` widen it to what else a result depends on
    (a trained policy's: ``smc_gym.agents.learning.policy.learning_code_version``)."""
    import hashlib

    import smc_gym.baselines as baselines_pkg

    h = hashlib.sha256()
    for root in (Path(smc_gym.__file__).parent, Path(baselines_pkg.__file__).parent, *extra):
        for path in sorted(Path(root).rglob("*.py")):
            rel = path.relative_to(root).parts
            if root.name == "smc_gym" and rel[0] in ("agents", "baselines"):
                continue  # installed inside smc_gym: agents is the caller, baselines comes next
            h.update(path.relative_to(Path(root).parent).as_posix().encode())
            h.update(path.read_bytes())
    h.update(json.dumps({**versions(), **(extra_versions or {})}, sort_keys=True).encode())
    return h.hexdigest()[:16]


def evaluate_reference(task: str, controller: str, scenario: str, seeds: Sequence[int],
                       env_overrides: dict[str, Any] | None = None,
                       cache_dir: str | Path | None = None, progress: bool = False,
                       controller_overrides: dict[str, Any] | None = None
                       ) -> list[dict[str, Any]]:
    """:func:`evaluate_batched` of a baseline by name, reused from ``cache_dir`` when the
    same task, controller, scenario, seeds, overrides and :func:`code_version` were evaluated
    before (a final evaluation re-scores the SMC on the same seeds after every run)."""
    if not isinstance(controller, str):
        raise TypeError("evaluate_reference caches baselines given by name only")
    if cache_dir is None:
        return evaluate_batched(task, controller, scenario, seeds, env_overrides,
                                controller_overrides, progress=progress)
    import hashlib

    key = {"task": task, "controller": controller, "scenario": scenario,
           "seeds": [int(s) for s in seeds], "env": jsonable(env_overrides or {}),
           "code": code_version()}
    if controller_overrides:  # only when there are some: older entries keep their keys
        key["controller_overrides"] = jsonable(controller_overrides)
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:24]
    path = Path(cache_dir) / f"{task}-{controller}-{scenario}-{digest}.json"
    if path.is_file():
        try:
            stored = json.loads(path.read_text())
            if stored.get("key") == key:
                return stored["metrics"]
        except (OSError, ValueError):
            pass  # unreadable: evaluate again and overwrite
    metrics = evaluate_batched(task, controller, scenario, seeds, env_overrides,
                               controller_overrides, progress=progress)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, lambda tmp: Path(tmp).write_text(
        strict_json({"key": key, "metrics": metrics})))
    return json.loads(strict_json(metrics))
