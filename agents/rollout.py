"""Run a controller on an env and record the trajectory (the ``info`` signals as arrays)."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import secrets
import shlex
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import smc_gym
from baselines import make_controller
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


def versions() -> dict[str, str]:
    import gymnasium
    import numba
    import scipy

    return {"smc_gym": smc_gym.__version__, "python": platform.python_version(),
            "numpy": np.__version__, "gymnasium": gymnasium.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__}


def run_episode(task: str, controller: str, scenario: str, seed: int,
                env_overrides: dict[str, Any] | None = None,
                controller_overrides: dict[str, Any] | None = None) -> Trajectory:
    """One episode of ``controller`` on ``scenario`` with ``seed``.

    ``env_overrides`` are parameter fields of the task (not other ``gym.make`` arguments);
    a bad task, scenario, key or value is a one-line ``ConfigError`` raised before any work.
    """
    spec = TASK_SPECS[check_choice("task", task, TASK_SPECS)]
    spec.scenarios.get(scenario).base(env_overrides or {})
    env = gym.make(spec.env_id, scenario=scenario, **(env_overrides or {}))
    base = env.unwrapped
    ctrl = make_controller(task, controller, base.nominal, 1, **(controller_overrides or {}))
    obs, info = env.reset(seed=seed)
    ctrl.reset()
    rows: list[dict[str, float]] = []
    diag: list[dict[str, np.ndarray]] = []
    failure = ""
    done = False
    while not done:
        action = ctrl.act(obs[None, :])[0]
        if controller_overrides and not np.isfinite(action).all():
            # the tuned presets are tested; a user's gains that overflow are a usage error
            raise ConfigError(
                f"controller {controller!r} with controller overrides "
                f"{_brief(controller_overrides)} gave a non-finite action at t = "
                f"{len(rows) * base.params.control_dt:g} s; choose other controller.<field> "
                f"values")
        diag.append(ctrl.diagnostics())
        obs, _, terminated, truncated, info = env.step(action.astype(np.float32))
        rows.append({k: info[k] for k in spec.signals})
        failure = info.get("failure", "")
        done = terminated or truncated
    env.close()
    signals = {k: np.array([r[k] for r in rows]) for k in spec.signals}
    for k in (diag[0] if diag else {}):
        signals[k] = np.array([d[k][0] for d in diag])
    meta = {"task": task, "controller": controller, "scenario": scenario, "seed": seed,
            "env_overrides": env_overrides or {}, "controller_overrides": controller_overrides
            or {}, "failure": failure, "params": jsonable(dataclasses.asdict(base.params)),
            "nominal": dataclasses.asdict(base.nominal), "versions": versions()}
    return Trajectory(signals, meta)


def _brief(d: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in d.items())


def jsonable(obj: Any) -> Any:
    """``obj`` with NumPy values as Python ones and every non-finite float as ``None``.

    Strict JSON has no inf or NaN (``json.dumps`` would write ``Infinity``, which most parsers
    reject); the one inf we produce on purpose, ``f_ref`` where no force limit is active, thus
    reads as null: no limit.
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    return str(obj)


def strict_json(obj: Any, **kwargs: Any) -> str:
    """``obj`` as strict JSON (see :func:`jsonable`)."""
    return json.dumps(jsonable(obj), allow_nan=False, **kwargs)


def temp_beside(path: Path) -> Path:
    """Create an empty temporary file in ``path``'s directory and return its name.

    It is created with mode 0o666 like any new file, so the umask applies as it does to a
    normal write (``tempfile.mkstemp`` would make it 0o600); the name is short, so it fits
    wherever ``path`` fits.
    """
    path = Path(path)
    while True:
        tmp = path.parent / f".smc-gym-{secrets.token_hex(4)}.tmp"
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            return tmp
        except FileExistsError:
            continue


def move_into_place(tmp: Path, path: Path) -> None:
    """Rename ``tmp`` to ``path``; an existing ``path`` keeps its permissions, as it would
    after being overwritten in place."""
    try:
        os.chmod(tmp, os.stat(path).st_mode & 0o7777)
    except FileNotFoundError:
        pass
    os.replace(tmp, path)


def atomic_write_bytes(path: Path, write: Callable[[str], Any]) -> None:
    """Write through ``write(tmp_path)`` to a temporary file beside ``path``, then rename."""
    path = Path(path)
    tmp = temp_beside(path)
    try:
        write(str(tmp))
        move_into_place(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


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
