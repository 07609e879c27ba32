"""Golden trajectories: one pinned episode per task, the reference of ``tests/test_golden.py``.

    python -m scripts.make_golden [--task contact|bilateral|piezo] [--out-dir tests/golden]

writes ``tests/golden/<task>.npz`` for each case of :data:`CASES` (contact ``paper-limit12``,
bilateral ``steel`` and piezo ``randomized``, controller ``smc``, seed 0). Each file holds,
every ``stride``-th step and at the last step, every ``info`` signal of the task (SI,
float64), the controller's diagnostics (``sigma``, ...), its raw action, the observation
(float32, one column per named entry) and the reward, plus a JSON ``meta``: the case, episode
length, failure, the episode's metrics (computed on the full-rate trajectory), a SHA-256 digest
of every full-rate array, the true parameters and the package versions. The test reruns the
case and compares.

When to regenerate: only for an *intended* change of the physics, the rewards, the
observations, a scenario or the baseline controller. Never to make a failing golden test pass
without knowing what moved it: the failure names the first signal that diverged and when, which
is where to look. The commit that updates a golden file says which change moved it and why
(for example "contact kernel: exact phases at each step end; x differs from 1e-13 relative").
Check the new file against the old one first (``--compare-to OLD.npz`` prints the same report
as the test).

Writing is deterministic (fixed zip timestamps): regenerating without a change of behaviour
gives the same bytes, so ``git status`` stays clean.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import io
import json
import sys
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import smc_gym
from smc_gym.agents.core.io import atomic_write_bytes, versions
from smc_gym.baselines import make_controller
from smc_gym.tasks import TASK_SPECS

_ = smc_gym  # registers the envs

GOLDEN_DIR = Path(__file__).resolve().parents[1] / "tests" / "golden"
REGENERATE = "python -m scripts.make_golden"


@dataclasses.dataclass(frozen=True)
class Case:
    task: str
    controller: str
    scenario: str
    seed: int
    #: keep every ``stride``-th step (and the last one); rows in between are not stored
    stride: int


#: One pinned episode per task. paper-limit12 runs at control_dt = 1e-4 s (20 000 steps,
#: stored every 1 ms); steel at 1e-3 s (3 600 steps, stored every 10 ms); the piezo's
#: randomized seed 0 at 1e-3 s (4 000 steps of a four-tone reference with the hysteresis, creep
#: and load cell sampled, stored every 10 ms).
CASES: dict[str, Case] = {
    "contact": Case("contact", "smc", "paper-limit12", 0, stride=10),
    "bilateral": Case("bilateral", "smc", "steel", 0, stride=10),
    "piezo": Case("piezo", "smc", "randomized", 0, stride=10),
}

#: Relative tolerance of the comparison (tests/test_golden.py). Values near zero compare with
#: an absolute floor of ATOL_REL times the signal's largest magnitude in the golden run.
RTOL = 1e-9
ATOL_REL = 1e-12


def golden_path(task: str, out_dir: Path = GOLDEN_DIR) -> Path:
    return Path(out_dir) / f"{task}.npz"


@dataclasses.dataclass
class Record:
    """A recorded episode: ``arrays`` name -> full-rate array (one row per step) and ``meta``."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]


def record(case: Case) -> Record:
    """Run ``case`` through ``gym.make`` as ``smc_gym.agents.core.rollout.run_episode`` does,
    recording also
    the observations, rewards and the controller's own (unclipped) actions.

    Row k: the signals at the end of step k, the observation and reward that step returned,
    and the action and diagnostics the controller computed at its start.
    """
    spec = TASK_SPECS[case.task]
    env = gym.make(spec.env_id, scenario=case.scenario)
    base = env.unwrapped
    ctrl = make_controller(case.task, case.controller, base.nominal, 1)
    obs, info = env.reset(seed=case.seed)
    ctrl.reset()
    rows: dict[str, list[Any]] = {k: [] for k in spec.signals}
    actions, observations, rewards = [], [], []
    diag: dict[str, list[float]] = {}
    failure = ""
    done = False
    while not done:
        action = np.asarray(ctrl.act(obs[None, :])[0], dtype=np.float64)
        for k, v in ctrl.diagnostics().items():
            diag.setdefault(k, []).append(float(v[0]))
        obs, reward, terminated, truncated, info = env.step(action.astype(np.float32))
        for k in spec.signals:
            rows[k].append(info[k])
        actions.append(action)
        observations.append(obs)
        rewards.append(reward)
        failure = base.failures[info["failure"]]  # "" for code 0, no failure
        done = terminated or truncated
    env.close()

    arrays = {k: np.array(v, dtype=np.float64) for k, v in rows.items()}
    arrays.update({k: np.array(v, dtype=np.float64) for k, v in diag.items()})
    act = np.array(actions)
    for j in range(act.shape[1]):
        arrays[f"action_{j}"] = act[:, j]
    obs_arr = np.array(observations, dtype=np.float32)
    for j, name in enumerate(_obs_names(case.task, obs_arr.shape[1])):
        arrays[f"obs_{name}"] = obs_arr[:, j]
    arrays["reward"] = np.array(rewards, dtype=np.float64)

    params = dataclasses.asdict(base.params)
    metrics = spec.score(arrays, params, bool(failure))
    meta = {"case": dataclasses.asdict(case), "env_id": spec.env_id, "length": len(rewards),
            "failure": failure, "metrics": _plain(metrics), "params": _plain(params),
            "digests": {k: _digest(v) for k, v in arrays.items()}, "versions": versions()}
    return Record(arrays, meta)


def _obs_names(task: str, dim: int) -> list[str]:
    """Observation column names from the task's documented layout (index if it is not found)."""
    if task == "contact":
        from smc_gym.contact import physics as ph

        names = [name for name, _ in getattr(ph, "OBS_FIELDS", ())]
    else:
        from smc_gym.bilateral import physics as ph

        side = [name for name, _ in getattr(ph, "SIDE_OBS_FIELDS", ())]
        names = [f"m_{n}" for n in side] + [f"s_{n}" for n in side]
    return names if len(names) == dim and len(set(names)) == dim else [str(j) for j in range(dim)]


def _plain(d: dict[str, Any]) -> dict[str, Any]:
    """``d`` with NumPy scalars as Python ones (as JSON reads them back)."""
    return json.loads(json.dumps(d, default=lambda o: o.item() if hasattr(o, "item") else str(o)))


def _digest(a: np.ndarray) -> str:
    a = np.ascontiguousarray(a)
    return hashlib.sha256(a.dtype.str.encode() + a.tobytes()).hexdigest()


def stored_rows(length: int, stride: int) -> np.ndarray:
    """Step indices kept in a golden file: 0, stride, 2 stride, ... and the last step."""
    rows = np.arange(0, length, stride)
    if length and rows[-1] != length - 1:
        rows = np.append(rows, length - 1)
    return rows


def decimate(rec: Record) -> dict[str, np.ndarray]:
    rows = stored_rows(rec.meta["length"], rec.meta["case"]["stride"])
    return {"step": rows} | {k: v[rows] for k, v in rec.arrays.items()}


def write_npz(rec: Record, path: Path) -> None:
    """The decimated arrays plus ``meta`` (a JSON string), byte-for-byte reproducible."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = rec.meta | {"command": REGENERATE}
    items = decimate(rec) | {"meta": np.array(json.dumps(meta, sort_keys=True))}
    atomic_write_bytes(path, lambda tmp: _write_zip(tmp, items))


def _write_zip(tmp: str, items: dict[str, Any]) -> None:
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, arr in items.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asanyarray(arr), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, buf.getvalue())


def load_npz(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        arrays = {k: data[k] for k in data.files if k != "meta"}
    return arrays, meta


def compare(golden: tuple[dict[str, np.ndarray], dict[str, Any]], fresh: Record,
            rtol: float = RTOL, atol_rel: float = ATOL_REL) -> list[str]:
    """Differences between a golden file and a fresh record, most telling first; [] if none.

    The first line names the signal that diverged first, the step and the time, with both
    values; every other signal that differs follows with its own first divergence.
    """
    g_arrays, g_meta = golden
    f_arrays = decimate(fresh)
    f_meta = fresh.meta
    problems: list[str] = []
    if g_meta["case"] != f_meta["case"]:
        return [f"golden case {g_meta['case']} is not the current case {f_meta['case']}: "
                f"regenerate with `{REGENERATE}`"]
    if g_meta["length"] != f_meta["length"] or g_meta["failure"] != f_meta["failure"]:
        problems.append(f"episode: golden {g_meta['length']} steps, failure "
                        f"{g_meta['failure']!r}; fresh {f_meta['length']} steps, failure "
                        f"{f_meta['failure']!r}")
    g_keys, f_keys = set(g_arrays) - {"step"}, set(f_arrays) - {"step"}
    if g_keys != f_keys:
        problems.append(f"signals: missing from the fresh run {sorted(g_keys - f_keys)}, new "
                        f"in it {sorted(f_keys - g_keys)}")
    g_t = g_arrays.get("t")
    n = min(len(g_arrays["step"]), len(f_arrays["step"]))
    firsts: list[tuple[int, str, str]] = []
    for k in sorted(g_keys & f_keys):
        g, f = g_arrays[k][:n].astype(np.float64), f_arrays[k][:n].astype(np.float64)
        finite = np.abs(g[np.isfinite(g)])
        atol = atol_rel * (finite.max() if finite.size else 0.0)
        same = np.isclose(f, g, rtol=rtol, atol=atol, equal_nan=True) | (f == g)
        if same.all():
            continue
        i = int(np.flatnonzero(~same)[0])
        rel = abs(f[i] - g[i]) / max(abs(g[i]), 1e-300)
        t = f" (t = {g_t[i]:.6g} s)" if g_t is not None else ""
        firsts.append((i, k, f"{k!r} first differs at step {int(g_arrays['step'][i])}{t}: "
                             f"golden {float(g[i])!r}, fresh {float(f[i])!r}, relative error "
                             f"{rel:.3g}, {int((~same).sum())} of {n} stored rows differ"))
    firsts.sort()
    if firsts:
        i0 = firsts[0][0]
        at_once = [k for i, k, _ in firsts if i == i0]
        problems.insert(0, f"first divergence: {firsts[0][2]}"
                        + (f"; at the same stored step also {at_once[1:]}"
                           if len(at_once) > 1 else ""))
        problems.extend(msg for _, _, msg in firsts[1:])
    for name, g in g_meta["metrics"].items():
        f = f_meta["metrics"].get(name, "missing")
        if g is None or f is None or isinstance(f, str):
            if g != f:
                problems.append(f"metric {name!r}: golden {g!r}, fresh {f!r}")
        elif not np.isclose(f, g, rtol=rtol, atol=0.0) and f != g:
            problems.append(f"metric {name!r}: golden {g!r}, fresh {f!r}")
    new_metrics = set(f_meta["metrics"]) - set(g_meta["metrics"])
    if new_metrics:
        problems.append(f"metrics new in the fresh run: {sorted(new_metrics)}")
    return problems


def bit_for_bit(golden_meta: dict[str, Any], fresh: Record) -> list[str]:
    """Arrays whose full-rate digest differs from the golden run's (all rows, not only the
    stored ones)."""
    g = golden_meta["digests"]
    return sorted(k for k, d in fresh.meta["digests"].items() if g.get(k) != d)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m scripts.make_golden",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--task", choices=sorted(CASES), action="append",
                   help="only this task (repeatable); default: every case")
    p.add_argument("--out-dir", type=Path, default=GOLDEN_DIR)
    p.add_argument("--compare-to", type=Path, metavar="OLD.npz",
                   help="with one --task: print what moved against OLD.npz before writing")
    args = p.parse_args(argv)
    tasks = args.task or list(CASES)
    if args.compare_to and len(tasks) != 1:
        p.error("--compare-to needs exactly one --task")
    for task in tasks:
        rec = record(CASES[task])
        if args.compare_to:
            diffs = compare(load_npz(args.compare_to), rec)
            print("\n".join(diffs) if diffs else f"{task}: no difference beyond rtol {RTOL:g}")
        path = golden_path(task, args.out_dir)
        write_npz(rec, path)
        print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB, {rec.meta['length']} steps, "
              f"{len(decimate(rec)['step'])} stored rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
