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


def _chunks(seeds: Sequence[int], batch_size: int, progress: bool, controller: ControllerRef,
            scenario: str) -> Any:
    """The seeds in rollouts of at most ``batch_size`` episodes (a progress bar over them)."""
    seeds = _check_seeds(seeds)
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise ValueError(f"batch_size must be an int >= 1, got {batch_size!r}")
    chunks = [seeds[i:i + batch_size] for i in range(0, len(seeds), batch_size)]
    if progress:
        from tqdm import tqdm

        chunks = tqdm(chunks, desc=f"evaluate {controller_label(controller)} on {scenario}",
                      unit="batch", leave=False)
    return chunks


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
    chunks = _chunks(seeds, batch_size, progress, controller, scenario)
    out: list[Trajectory] = []
    for chunk in chunks:
        (trajs,) = rollout_group(task, controller, [(scenario, dict(env_overrides or {}), chunk)],
                                 controller_overrides, observer, diagnostics)
        out.extend(trajs)
    return out


def rollout_group(task: str, controller: ControllerRef, jobs: Sequence[Job],
                  controller_overrides: dict[str, Any] | None = None, observer: Any = None,
                  diagnostics: bool = True, scoring: bool = False) -> list[list[Trajectory]]:
    """The episodes of several jobs ``(scenario, env_overrides, seeds)`` of one controller on
    one task, stepped in lockstep: the episodes of each job are those :func:`rollout_batched`
    gives for it alone, bit for bit.

    Each job's episodes are drawn by its own native vector env (its seeding and its
    parameters); their simulators are then joined into one (:class:`_Lockstep`), so that a step
    of every job is one call of the compiled kernel and the true signals go from the simulator
    into arrays allocated once. When the jobs share the nominal model, one controller serves
    the rows of all of them, so a learned policy runs one forward pass per step for every job
    at once. This needs a controller whose rows are independent, as every baseline, run folder
    and hybrid of smc-gym is; the benchmark groups only those. An ``observer`` (one job only)
    sees every step's ``info``, so that job is stepped through its vector env.

    ``scoring=True`` is for trajectories that are scored and dropped (:func:`evaluate_group`):
    ``meta["params"]`` is then the parameters' fields as they are (what the metrics read), not
    their JSON-ready copy, which costs more than scoring a short episode.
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
        # one simulator needs one control interval: jobs that differ in it run one after another
        by_dt: dict[tuple[float, int], list[int]] = {}
        for j, v in enumerate(venvs):
            sim = v.unwrapped.sim
            by_dt.setdefault((sim.control_dt, sim.n_substeps), []).append(j)
        out: list[list[Trajectory]] = [[] for _ in jobs]
        for members in by_dt.values():
            part = _rollout_jobs(spec, controller, [jobs[j] for j in members],
                                 [venvs[j] for j in members], over, observer, diagnostics,
                                 scoring)
            for j, trajs in zip(members, part):
                out[j] = trajs
        return out
    finally:
        for v in venvs:
            v.close()


class _Lockstep:
    """The simulators of a rollout's native vector envs joined into one
    (:meth:`smc_gym.kernel.BatchSim.concatenate`) and stepped as
    :meth:`smc_gym.vector.SimVectorEnv.step` steps them, without what an evaluation does not
    read (its ``info``, its autoreset).

    Its rows evolve as in their own vector env, bit for bit: the action is cast to float32 (what
    the vector env is handed), checked finite and clipped to [-1, 1], and an episode ends where
    the vector env's does (a failure code, or ``k`` reaching the episode's ``max_steps``). The
    jobs' rows are ordered by their horizon, longest first, so that once a job's episodes are
    all over its rows are no longer stepped (the kernel runs on the rows still going, a prefix).
    A row whose episode has ended is held at action 0 and never read again (the vector env
    would have reset it; rows never interact).
    """

    def __init__(self, venvs: Sequence[Any], horizon: Sequence[int]) -> None:
        bases = [v.unwrapped for v in venvs]
        # longest first (a horizon of 0: episodes that do not say how long they are, kept on)
        self.order = sorted(range(len(bases)), key=lambda j: -(horizon[j] or np.inf))
        self.sim = type(bases[0].sim).concatenate([bases[j].sim for j in self.order])
        self.rows = [slice(0, 0)] * len(bases)
        at = 0
        for j in self.order:
            self.rows[j] = slice(at, at + bases[j].num_envs)
            at += bases[j].num_envs
        self.n = at
        self.horizon = np.array([horizon[j] or np.iinfo(np.int64).max for j in self.order])
        self.ends = np.cumsum([bases[j].num_envs for j in self.order])
        self.max_steps = np.concatenate([bases[j].episode_steps() for j in self.order])
        self.reward_column = bases[0].reward_column
        self.act_dim = int(np.prod(bases[0].single_action_space.shape))
        self._action = np.zeros_like(self.sim.prev_action)

    def observations(self) -> np.ndarray:
        return self.sim.obs.copy()

    def step(self, action: np.ndarray, ended: np.ndarray, step: int):
        """One control step of the rows still going; (reward, signals, failure codes,
        terminated, truncated) of every row (the rows no longer stepped: as they were)."""
        going = int((self.horizon > step).sum())  # jobs whose episodes may still run
        n = int(self.ends[going - 1])
        a = np.array(action, dtype=np.float32).reshape(self.n, self.act_dim)
        a[ended] = 0.0
        bad = ~np.isfinite(a[:n]).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            job = next(j for j, r in enumerate(self.rows) if r.start <= i < r.stop)
            raise ValueError(f"action of sub-env {i - self.rows[job].start} of job {job} must "
                             f"be finite, got {a[i].tolist()}")
        out = self._action[:n]
        np.clip(a[:n, 0] if out.ndim == 1 else a[:n], -1.0, 1.0, out=out)
        self.sim.step(out, n)
        sim = self.sim
        reward = sim.reward if self.reward_column is None else sim.reward[:, self.reward_column]
        terminated = sim.failure != 0
        truncated = ~terminated & (sim.k >= self.max_steps)
        return reward, sim.sig, sim.failure, terminated, truncated


class _Observed:
    """One job stepped through its vector env, every step's ``info`` shown to ``observer``."""

    def __init__(self, venv: Any, observer: Any) -> None:
        self.venv, self.observer = venv, observer
        self.base = venv.unwrapped
        self.rows = [slice(0, venv.num_envs)]
        self.shape = venv.action_space.shape
        self._obs = None

    def reset(self, obs: np.ndarray) -> None:
        self._obs = obs

    def observations(self) -> np.ndarray:
        return self._obs

    def step(self, action: np.ndarray, ended: np.ndarray, step: int):
        self._obs, reward, terminated, truncated, info = self.venv.step(
            np.asarray(action, dtype=np.float32).reshape(self.shape))
        self.observer.step(info)
        return reward, self.base.sim.sig, self.base.sim.failure, terminated, truncated


def _rollout_jobs(spec: Any, controller: ControllerRef, jobs: list[Job],
                  venvs: list[gym.vector.VectorEnv], over: dict[str, Any], observer: Any,
                  diagnostics: bool, scoring: bool) -> list[list[Trajectory]]:
    task = spec.name
    nominals = [_nominal(v) for v in venvs]
    shared = all(nom == nominals[0] for nom in nominals[1:])
    params, failure_names, horizon, first_obs = [], [], [], []
    for venv, (_, _, seeds) in zip(venvs, jobs):
        o, info = venv.reset(seed=seeds)
        if observer is not None:
            observer.reset(venv, info)
        first_obs.append(o)
        params.append(_per_env(venv, "params"))  # frozen dataclasses: safe across autoresets
        failure_names.append(_per_env(venv, "failures")[0])
        horizon.append(max(int(getattr(p, "max_steps", 0)) for p in params[-1]))
    if observer is None:
        run: Any = _Lockstep(venvs, horizon)
    else:
        run = _Observed(venvs[0], observer)
        run.reset(first_obs[0])
    rows, n = run.rows, sum(len(s) for _, _, s in jobs)
    if shared:
        ctrls = [(build_controller(task, controller, nominals[0], n, over), slice(0, n))]
    else:
        ctrls = [(build_controller(task, controller, nom, len(seeds), over), r)
                 for nom, (_, _, seeds), r in zip(nominals, jobs, rows)]
    for c, _ in ctrls:
        c.reset()
    order = np.argsort([r.start for _, r in ctrls])  # the controllers' rows in simulator order
    n_sig = len(spec.signals)
    # one row per step of every episode, allocated once (an episode lasts its parameters'
    # max_steps; the record grows only where a task's episodes do not say how long they are)
    rec = np.empty((max(max(horizon), 1), n, n_sig))
    ended = np.zeros(n, dtype=bool)
    length = np.zeros(n, dtype=np.int64)
    returns = np.zeros(n)
    codes = np.zeros(n, dtype=np.int64)
    diag_rows: dict[str, list[np.ndarray]] = {}
    action = None
    step = 0
    while not ended.all():
        obs = run.observations()
        if shared:
            c = ctrls[0][0]
            action = c.act(obs)
            diags = c.diagnostics() if diagnostics else {}
        else:
            parts = [(c.act(obs[r]), c.diagnostics() if diagnostics else {}) for c, r in ctrls]
            action = np.concatenate([np.asarray(parts[i][0], dtype=np.float64).reshape(
                ctrls[i][1].stop - ctrls[i][1].start, -1) for i in order])
            diags = {k: np.concatenate([parts[i][1][k] for i in order]) for k in parts[0][1]}
        if over and not np.isfinite(action).all():
            # the tuned presets are tested; a user's gains that overflow are a usage error
            raise ConfigError(
                f"controller {controller_label(controller)!r} with controller overrides "
                f"{_brief(over)} gave a non-finite action at t = "
                f"{step * nominals[0].control_dt:g} s; choose other controller.<field> values")
        for k, v in diags.items():
            diag_rows.setdefault(k, []).append(np.array(v, copy=True))
        reward, sig, code, terminated, truncated = run.step(action, ended, step)
        returns += np.where(ended, 0.0, reward)
        if step >= rec.shape[0]:
            rec = np.concatenate([rec, np.empty_like(rec)])
        rec[step] = sig
        new = (terminated | truncated) & ~ended
        if new.any():
            length[new] = step + 1
            failed = new & terminated
            codes[failed] = code[failed]
            ended |= new
        step += 1
    diag = {k: np.stack(v) for k, v in diag_rows.items()}
    out = []
    for j, (scenario, env, seeds) in enumerate(jobs):
        meta_common = {"task": task, "controller": controller_label(controller),
                       "scenario": scenario, "env_overrides": env, "controller_overrides": over,
                       "nominal": dataclasses.asdict(nominals[j]), "versions": versions()}
        trajs = []
        for i, seed in enumerate(seeds):
            row = rows[j].start + i
            L = int(length[row])
            sig = {k: rec[:L, row, c].copy() for c, k in enumerate(spec.signals)}
            sig.update({k: diag[k][:L, row].copy() for k in diag})
            meta = {**meta_common, "seed": seed,
                    "failure": str(failure_names[j][int(codes[row])]) if codes[row] else "",
                    "return": float(returns[row]),
                    "params": _fields(params[j][i]) if scoring
                    else jsonable(dataclasses.asdict(params[j][i]))}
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
    chunks = _chunks(seeds, batch_size, progress, controller, scenario)
    out: list[dict[str, Any]] = []
    for chunk in chunks:
        (metrics,) = evaluate_group(task, controller, [(scenario, env_overrides or {}, chunk)],
                                    controller_overrides)
        out.extend(metrics)
    return out


def evaluate_group(task: str, controller: ControllerRef, jobs: Sequence[Job],
                   controller_overrides: dict[str, Any] | None = None
                   ) -> list[list[dict[str, Any]]]:
    """:func:`evaluate_batched` of every job of :func:`rollout_group`, in one lockstep
    rollout: the same metrics, bit for bit, as each job evaluated alone."""
    groups = rollout_group(task, controller, jobs, controller_overrides, diagnostics=False,
                           scoring=True)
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


def _fields(params: Any) -> dict[str, Any]:
    """A parameter dataclass's fields by name, not copied (:func:`dataclasses.asdict` deep-copies
    every value)."""
    return {f.name: getattr(params, f.name) for f in dataclasses.fields(params)}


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


def code_version(task: str | None = None, *, roots: Sequence[str] | None = None,
                 extra_versions: Mapping[str, str] | None = None) -> str:
    """A digest of the code a task's baseline episodes depend on (the modules the rollout
    engine, the task's envs and its controllers import, :mod:`smc_gym.agents.core.provenance`;
    every task's with ``task=None``), plus the versions of the libraries that compute them:
    equal digests give equal episodes on equal seeds.

    ``roots`` (module names, ``{task}`` filled in) and ``extra_versions`` widen it to what else
    a result depends on (a trained policy's:
    ``smc_gym.agents.learning.policy.learning_code_version``)."""
    from smc_gym.agents.core import provenance

    names = provenance.roots_for(task, (*provenance.EPISODE_ROOTS, *(roots or ())))
    return provenance.source_digest(provenance.module_closure(names, task), extra_versions)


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
           "code": code_version(task)}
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
