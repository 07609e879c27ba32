"""Run a controller on an env and record the trajectory (the ``info`` signals as arrays)."""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import shlex
import sys
import tempfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import smc_gym
from baselines import make_controller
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
    """One episode of ``controller`` on ``scenario`` with ``seed`` (ConfigError on bad keys)."""
    spec = TASK_SPECS[task]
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
            or {}, "failure": failure, "params": _jsonable(dataclasses.asdict(base.params)),
            "nominal": dataclasses.asdict(base.nominal), "versions": versions()}
    return Trajectory(signals, meta)


def _jsonable(d: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(d, default=lambda o: o.item() if hasattr(o, "item") else str(o)))


def atomic_write_bytes(path: Path, write) -> None:
    """Write through ``write(tmp_path)`` to a temporary file beside ``path``, then rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def save_npz(traj: Trajectory, path: Path) -> None:
    """The trajectory arrays plus ``meta`` (a JSON string) in one ``.npz``."""
    meta = json.dumps({"command": shlex.join(sys.argv)} | traj.meta)

    def write(tmp: str) -> None:
        with open(tmp, "wb") as fh:
            np.savez(fh, **traj.signals, meta=np.array(meta))

    atomic_write_bytes(path, write)


def load_npz(path: Path) -> Trajectory:
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        signals = {k: data[k] for k in data.files if k != "meta"}
    return Trajectory(signals, meta)
