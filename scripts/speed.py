"""Speed of the smc-gym envs against their peers, measured in one process and one run.

    python -m scripts.speed [--quick] [--out runs/speed/speed.json]

Four measurements, each the median over ``--repeats`` repeats (the machine is shared, so only
ratios taken in the same run mean anything):

1. single-env ``step`` time through ``gym.make`` of ``smc_gym/Contact1D-v0`` (and
   ``smc_gym/Bilateral1D-v0`` when installed) against Gymnasium's ``Pendulum-v1``, each with its
   default physics substeps, random actions and resets when an episode ends;
2. env-steps per second of the native vector env (``gym.make_vec``, one kernel call for all
   sub-envs) at N = 1, 64, 1024, 8192 against Gymnasium's ``SyncVectorEnv`` of the single env
   at N = 64, on the ``randomized`` scenario (parameter variation, sampled parameters, sensor
   noise), random actions, autoreset on; the same for ``Bilateral1D-v0`` at N = 1024 against
   its ``SyncVectorEnv`` at N = 64; and the compiled kernel alone (``sim.step`` of the native
   vector env at N = 1024, ns per env-step, best of the repeats), which isolates the physics
   from the Python around it and from most of a shared machine's noise;
3. evaluating the ``smc`` baseline on ``--episodes`` full episodes: batched
   (``smc_gym.agents.core.rollout.evaluate_batched``) against one at a time
   (``smc_gym.agents.core.rollout.run_episode``,
   timed on ``--serial-episodes`` of them and extrapolated, which the output says);
4. PPO training steps per second (SB3, CPU, one torch thread) with the native vector env through
   ``smc_gym.agents.learning.sb3_vec.SB3VecEnv`` against SB3's ``DummyVecEnv`` of single envs, same
   N and
   hyperparameters.

5. two-agent training throughput: simulated steps per second of PPO on the bilateral task with
   the shipped configs' settings at the same N (``bilateral_ppo.yaml``, one policy on both
   actuators, against ``bilateral_two_agent_shared_ppo.yaml`` and
   ``bilateral_two_agent_independent_ppo.yaml``, two agent rows per simulated step).

Prints a table, writes JSON (``--out``) and a markdown table beside it (``.md``) for the README.
The process runs on one core: the kernels are single-threaded and torch is set to one thread.
The 1-minute load average before and after the run is part of the output: on a loaded machine
every figure is slower, the ratios less so.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import smc_gym
from smc_gym.agents.core.io import atomic_write_bytes, versions
from smc_gym.agents.core.rollout import run_episode

CONTACT = "smc_gym/Contact1D-v0"
BILATERAL = "smc_gym/Bilateral1D-v0"
VECTOR_SIZES = (1, 64, 1024, 8192)
SYNC_N = 64
VEC_SCENARIO = "randomized"


def _median_time(fn: Callable[[], int], repeats: int, desc: str) -> tuple[float, int]:
    """Median wall time of ``fn()`` over ``repeats`` calls; ``fn`` returns its work count."""
    times, work = [], 0
    for _ in tqdm(range(repeats), desc=desc, leave=False, disable=None):
        t = time.perf_counter()
        work = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), work


def _load_average() -> float | None:
    try:
        return round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):  # not available on this platform
        return None


def _bilateral_available() -> bool:
    from gymnasium.envs.registration import registry

    if BILATERAL not in registry:
        return False
    try:
        gym.make(BILATERAL).close()
    except Exception:  # registered by a task that is not installed yet
        return False
    return True


# -- 1. single-env step -----------------------------------------------------------------------

def single_env_step(env_id: str, steps: int, repeats: int) -> float:
    """Median seconds per ``env.step`` (random actions, resets on episode end included)."""
    env = gym.make(env_id)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(256)]
    env.reset(seed=0)

    def run() -> int:
        for k in range(steps):
            _, _, term, trunc, _ = env.step(actions[k & 255])
            if term or trunc:
                env.reset()
        return steps

    run()  # warm-up (numba loads its cache, Python caches settle)
    t, n = _median_time(run, repeats, f"step {env_id}")
    env.close()
    return t / n


# -- 2. vector envs ---------------------------------------------------------------------------

def vector_steps_per_s(env: gym.vector.VectorEnv, steps: int, repeats: int, desc: str) -> float:
    rng = np.random.default_rng(0)
    pool = [rng.uniform(-1, 1, size=env.action_space.shape).astype(np.float32)
            for _ in range(16)]
    env.reset(seed=0)

    def run() -> int:
        for k in range(steps):
            env.step(pool[k & 15])
        return steps * env.num_envs

    run()
    t, n = _median_time(run, repeats, desc)
    env.close()
    return n / t


def kernel_ns_per_env_step(env_id: str, steps: int, repeats: int, num_envs: int = 1024) -> float:
    """Best time of the compiled step kernel alone over ``repeats`` runs [ns per env-step]."""
    env = gym.make_vec(env_id, num_envs=num_envs, scenario=VEC_SCENARIO)
    env.reset(seed=0)
    sim = env.unwrapped.sim
    rng = np.random.default_rng(0)
    action = rng.uniform(-0.3, 0.3, size=sim.prev_action.shape)  # moderate: few failures
    best = float("inf")
    for _ in range(repeats + 1):  # the first run loads the numba cache
        env.reset(seed=0)
        t = time.perf_counter()
        for _ in range(steps):
            sim.step(action)
        best = min(best, time.perf_counter() - t)
    env.close()
    return best / (steps * num_envs) * 1e9


# -- 3. SMC evaluation ------------------------------------------------------------------------

def smc_evaluation(episodes: int, serial_episodes: int, repeats: int) -> dict[str, Any]:
    from smc_gym.agents.core.rollout import evaluate_batched

    seeds = list(range(1000, 1000 + episodes))
    t_batched, _ = _median_time(
        lambda: len(evaluate_batched("contact", "smc", VEC_SCENARIO, seeds, batch_size=1024)),
        repeats, f"SMC batched x{episodes}")

    def serial() -> int:
        for s in seeds[:serial_episodes]:
            run_episode("contact", "smc", VEC_SCENARIO, s).metrics()
        return serial_episodes

    t_serial, _ = _median_time(serial, repeats, f"SMC one at a time x{serial_episodes}")
    t_serial_all = t_serial * episodes / serial_episodes
    return {"episodes": episodes, "batched_s": t_batched, "serial_measured_episodes":
            serial_episodes, "serial_measured_s": t_serial, "serial_extrapolated_s":
            t_serial_all, "speedup": t_serial_all / t_batched}


# -- 4. PPO -----------------------------------------------------------------------------------

def ppo_steps_per_s(num_envs: int, timesteps: int, repeats: int) -> dict[str, float]:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    from smc_gym.agents.learning.sb3_vec import SB3VecEnv

    torch.set_num_threads(1)
    n_steps = 128
    makers = {
        "native": lambda: VecMonitor(SB3VecEnv.make(CONTACT, num_envs, scenario=VEC_SCENARIO)),
        "dummy": lambda: VecMonitor(DummyVecEnv(
            [lambda: gym.make(CONTACT, scenario=VEC_SCENARIO) for _ in range(num_envs)])),
    }
    def run(make: Callable[[], Any], total: int) -> int:
        model = PPO("MlpPolicy", make(), n_steps=n_steps, batch_size=256, n_epochs=4, seed=0,
                    device="cpu")
        model.learn(total_timesteps=total)
        model.env.close()
        return model.num_timesteps

    for make in makers.values():  # warm-up: torch initialisation is paid by the first model
        run(make, num_envs * n_steps)
    out = {}
    for name, make in makers.items():
        t, n = _median_time(lambda make=make: run(make, timesteps), repeats, f"PPO {name}")
        out[name] = n / t
    out["ratio"] = out["native"] / out["dummy"]
    out["env_share"] = ppo_env_share(num_envs, n_steps, timesteps)
    out.update(num_envs=num_envs, n_steps=n_steps, batch_size=256, n_epochs=4,
               timesteps=timesteps)
    return out


def ppo_env_share(num_envs: int, n_steps: int, timesteps: int) -> float:
    """Share of PPO's wall-clock spent in the native vector env and the SB3 adapter (their
    ``step_wait``, timed by ``smc_gym.agents.learning.train.EnvTimer`` as in every training run)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from smc_gym.agents.learning.sb3_vec import SB3VecEnv
    from smc_gym.agents.learning.train import EnvTimer

    sb3 = SB3VecEnv.make(CONTACT, num_envs, scenario=VEC_SCENARIO)
    timer = EnvTimer(sb3)
    model = PPO("MlpPolicy", VecMonitor(sb3), n_steps=n_steps, batch_size=256, n_epochs=4,
                seed=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(total_timesteps=timesteps)
    total = time.perf_counter() - t0
    model.env.close()
    return timer.seconds / total


# -- 5. two agents ----------------------------------------------------------------------------

TEAM_CONFIGS = {"single": "bilateral_ppo", "shared": "bilateral_two_agent_shared_ppo",
                "independent": "bilateral_two_agent_independent_ppo"}


def team_sim_steps_per_s(num_envs: int, sim_steps: int, repeats: int) -> dict[str, Any]:
    """Simulated steps per second of the shipped bilateral PPO configs (single agent, shared
    pair, independent pair) at ``num_envs`` simulated envs, through
    ``smc_gym.agents.learning.train``."""
    import torch

    from smc_gym.agents.learning import config as train_config
    from smc_gym.agents.learning.train import make_model, make_train_env, rows_per_sim_step

    torch.set_num_threads(1)
    root = Path(__file__).resolve().parents[1] / "configs" / "train"

    def run(cfg: dict[str, Any]) -> int:
        env, _ = make_train_env(cfg)
        model = make_model(cfg, env, None)
        model.learn(total_timesteps=cfg["train"]["total_timesteps"])
        env.close()
        return model.num_timesteps // rows_per_sim_step(cfg)

    out: dict[str, Any] = {"num_envs": num_envs}
    for name, stem in TEAM_CONFIGS.items():
        cfg = train_config.load(root / f"{stem}.yaml", [f"train.num_envs={num_envs}"])
        rows = rows_per_sim_step(cfg)
        cfg["train"]["total_timesteps"] = sim_steps * rows
        run({**cfg, "train": {**cfg["train"], "total_timesteps": num_envs * rows
                              * cfg["algo"]["n_steps"]}})  # warm-up
        t, n = _median_time(lambda cfg=cfg: run(cfg), repeats, f"PPO bilateral {name}")
        out[name] = n / t
    for name in ("shared", "independent"):
        out[f"{name}_vs_single"] = out[name] / out["single"]
    out["sim_steps"] = sim_steps
    return out


# -- report -----------------------------------------------------------------------------------

def markdown(res: dict[str, Any], command: str) -> str:
    s, v, e, p = res["single_env"], res["vector"], res["smc_eval"], res["ppo"]
    lines = [
        "## Speed", "",
        f"Measured with `{command}` (one process, one core, medians over "
        f"{res['repeats']} repeats; {res['machine']}; {_load_text(res)}).", "",
        "| measurement | smc-gym | reference | ratio |", "|---|---|---|---|",
    ]
    pend = s["Pendulum-v1"]["us_per_step"]
    for env_id in (CONTACT, BILATERAL):
        if env_id in s:
            us = s[env_id]["us_per_step"]
            lines.append(f"| single-env step, `{env_id.split('/')[1]}` via `gym.make` | "
                         f"{us:.1f} us | Pendulum-v1: {pend:.1f} us | "
                         f"{pend / us:.2f}x Pendulum's speed |")
    sync = v["sync_64"]
    for n in VECTOR_SIZES:
        sps = v[f"native_{n}"]
        lines.append(f"| native vector env, N = {n}, env-steps/s | {sps:,.0f} | SyncVectorEnv "
                     f"N = {SYNC_N}: {sync:,.0f} | {sps / sync:.1f}x |")
    if "bilateral_native_1024" in v:
        lines.append(f"| native vector env `Bilateral1D-v0`, N = 1024, env-steps/s | "
                     f"{v['bilateral_native_1024']:,.0f} | SyncVectorEnv N = {SYNC_N}: "
                     f"{v['bilateral_sync_64']:,.0f} | "
                     f"{v['bilateral_ratio_1024_vs_sync_64']:.1f}x |")
    for env_id, ns in res.get("kernel_ns_per_env_step", {}).items():
        lines.append(f"| compiled kernel alone, `{env_id.split('/')[1]}`, N = 1024 | "
                     f"{ns:.0f} ns/env-step | | |")
    lines.append(f"| SMC evaluation, {e['episodes']} episodes | {e['batched_s']:.1f} s batched | "
                 f"{e['serial_extrapolated_s']:.0f} s one at a time (extrapolated from "
                 f"{e['serial_measured_episodes']}) | {e['speedup']:.0f}x |")
    lines.append(f"| PPO training, N = {p['num_envs']}, steps/s | {p['native']:,.0f} "
                 f"(SB3VecEnv) | DummyVecEnv: {p['dummy']:,.0f} | {p['ratio']:.1f}x |")
    lines.append(f"| PPO training, N = {p['num_envs']}, share of time in env + adapter | "
                 f"{100 * p['env_share']:.1f} % | goal: below 10 % | |")
    if "team" in res:
        t = res["team"]
        for name in ("shared", "independent"):
            lines.append(f"| two-agent PPO ({name}), bilateral, N = {t['num_envs']}, simulated "
                         f"steps/s | {t[name]:,.0f} | single-agent PPO: {t['single']:,.0f} | "
                         f"{t[f'{name}_vs_single']:.2f}x (goal: at least 0.5x) |")
    lines += ["", f"Vector envs: `{VEC_SCENARIO}` scenario (parameter variation, sampled "
              "parameters and sensor noise), random actions, autoreset on. PPO: "
              f"n_steps={p['n_steps']}, batch_size={p['batch_size']}, n_epochs={p['n_epochs']}, "
              f"{p['timesteps']} steps, one torch thread; the ratio is diluted by the network "
              "updates, which cost the same on both sides. Two-agent PPO: the shipped configs' "
              "settings (`configs/train/bilateral_*ppo.yaml`); a pair trains on two agent rows "
              "per simulated step."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(prog="python -m scripts.speed", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help="fewer steps, repeats and episodes (about a minute)")
    ap.add_argument("--repeats", type=int, default=None, help="repeats per measurement")
    ap.add_argument("--episodes", type=int, default=None,
                    help="episodes of the SMC evaluation (default 1000; 200 with --quick)")
    ap.add_argument("--serial-episodes", type=int, default=None,
                    help="episodes timed one at a time, then extrapolated (default 20; 4 quick)")
    ap.add_argument("--ppo-envs", type=int, default=32, help="N of the PPO comparison")
    ap.add_argument("--out", type=Path, default=Path("runs/speed/speed.json"),
                    help="JSON output; the markdown table goes beside it (.md)")
    args = ap.parse_args(argv)
    for name in ("repeats", "episodes", "serial_episodes", "ppo_envs"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise SystemExit(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    q = args.quick
    repeats = args.repeats or (3 if q else 5)
    episodes = args.episodes or (200 if q else 1000)
    serial_episodes = min(episodes, args.serial_episodes or (4 if q else 20))
    single_steps = 2000 if q else 10000
    vec_env_steps = 100_000 if q else 400_000  # env-steps per repeat, split over N
    ppo_timesteps = args.ppo_envs * 128 * (2 if q else 8)
    command = "python -m scripts.speed" + (" --quick" if q else "")
    _ = smc_gym

    res: dict[str, Any] = {"repeats": repeats, "command": command, "versions": versions(),
                           "load_average_1min": {"start": _load_average()},
                           "machine": f"{platform.machine()}, {os.cpu_count()} logical CPUs, "
                           f"Python {platform.python_version()}"}
    ids = ["Pendulum-v1", CONTACT] + ([BILATERAL] if _bilateral_available() else [])
    single = {}
    for env_id in ids:
        sec = single_env_step(env_id, single_steps, repeats)
        single[env_id] = {"us_per_step": sec * 1e6}
    for env_id in ids[1:]:
        single[env_id]["speed_vs_pendulum"] = (single["Pendulum-v1"]["us_per_step"]
                                               / single[env_id]["us_per_step"])
    res["single_env"] = single
    if BILATERAL not in single:
        res["single_env_note"] = f"{BILATERAL} not installed: not measured"

    vec: dict[str, float] = {}
    for n in VECTOR_SIZES:
        env = gym.make_vec(CONTACT, num_envs=n, scenario=VEC_SCENARIO)
        vec[f"native_{n}"] = vector_steps_per_s(env, max(20, vec_env_steps // n), repeats,
                                                f"native N={n}")
    sync = gym.make_vec(CONTACT, num_envs=SYNC_N, vectorization_mode="sync",
                        scenario=VEC_SCENARIO)
    vec["sync_64"] = vector_steps_per_s(sync, max(20, vec_env_steps // (10 * SYNC_N)), repeats,
                                        f"SyncVectorEnv N={SYNC_N}")
    for n in VECTOR_SIZES:
        vec[f"ratio_{n}_vs_sync_64"] = vec[f"native_{n}"] / vec["sync_64"]
    if BILATERAL in single:
        env = gym.make_vec(BILATERAL, num_envs=1024, scenario=VEC_SCENARIO)
        vec["bilateral_native_1024"] = vector_steps_per_s(
            env, max(20, vec_env_steps // (4 * 1024)), repeats, "bilateral native N=1024")
        sync = gym.make_vec(BILATERAL, num_envs=SYNC_N, vectorization_mode="sync",
                            scenario=VEC_SCENARIO)
        vec["bilateral_sync_64"] = vector_steps_per_s(
            sync, max(20, vec_env_steps // (40 * SYNC_N)), repeats,
            f"bilateral SyncVectorEnv N={SYNC_N}")
        vec["bilateral_ratio_1024_vs_sync_64"] = (vec["bilateral_native_1024"]
                                                  / vec["bilateral_sync_64"])
    res["vector"] = vec
    res["kernel_ns_per_env_step"] = {
        env_id: kernel_ns_per_env_step(env_id, 100 if q else 400, max(repeats, 5))
        for env_id in ids[1:]}
    res["smc_eval"] = smc_evaluation(episodes, serial_episodes, 1 if q else 3)
    res["ppo"] = ppo_steps_per_s(args.ppo_envs, ppo_timesteps, 1 if q else 3)
    if BILATERAL in single:
        res["team"] = team_sim_steps_per_s(args.ppo_envs, args.ppo_envs * 256 * (2 if q else 6),
                                           1 if q else 3)
    res["load_average_1min"]["end"] = _load_average()

    print(_table(res))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    md = markdown(res, command)

    def write(text: str) -> Callable[[str], None]:
        return lambda tmp: Path(tmp).write_text(text)

    atomic_write_bytes(args.out, write(json.dumps(res, indent=2)))
    atomic_write_bytes(args.out.with_suffix(".md"), write(md))
    print(f"\nwrote {args.out} and {args.out.with_suffix('.md')}")
    return res


def _load_text(res: dict[str, Any]) -> str:
    load = res.get("load_average_1min", {})
    if load.get("start") is None:
        return "load average not available"
    return f"1-min load average {load['start']} at the start, {load.get('end')} at the end"


def _table(res: dict[str, Any]) -> str:
    rows = [("measurement", "value", "reference / ratio")]
    rows.append(("machine", res["machine"], _load_text(res)))
    s = res["single_env"]
    pend = s["Pendulum-v1"]["us_per_step"]
    rows.append(("single step Pendulum-v1", f"{pend:.2f} us", ""))
    for env_id, r in s.items():
        if env_id != "Pendulum-v1":
            rows.append((f"single step {env_id}", f"{r['us_per_step']:.2f} us",
                         f"{r['speed_vs_pendulum']:.2f}x Pendulum speed (target >= 1)"))
    if "single_env_note" in res:
        rows.append(("", res["single_env_note"], ""))
    v = res["vector"]
    rows.append((f"SyncVectorEnv N={SYNC_N}", f"{v['sync_64']:,.0f} steps/s", ""))
    for n in VECTOR_SIZES:
        target = " (target: >= 1e6/s)" if n == 1024 else ""
        rows.append((f"native vector N={n}", f"{v[f'native_{n}']:,.0f} steps/s",
                     f"{v[f'ratio_{n}_vs_sync_64']:.1f}x Sync{target}"))
    if "bilateral_native_1024" in v:
        rows.append((f"bilateral SyncVectorEnv N={SYNC_N}",
                     f"{v['bilateral_sync_64']:,.0f} steps/s", ""))
        rows.append(("bilateral native vector N=1024",
                     f"{v['bilateral_native_1024']:,.0f} steps/s",
                     f"{v['bilateral_ratio_1024_vs_sync_64']:.1f}x Sync"))
    for env_id, ns in res.get("kernel_ns_per_env_step", {}).items():
        rows.append((f"kernel alone {env_id} N=1024", f"{ns:.0f} ns/env-step",
                     f"{1e9 / ns:,.0f} env-steps/s"))
    e = res["smc_eval"]
    rows.append((f"SMC eval {e['episodes']} episodes, batched", f"{e['batched_s']:.2f} s",
                 f"{e['speedup']:.1f}x faster"))
    rows.append((f"SMC eval {e['episodes']} episodes, one at a time",
                 f"{e['serial_extrapolated_s']:.1f} s",
                 f"extrapolated from {e['serial_measured_episodes']} episodes "
                 f"({e['serial_measured_s']:.2f} s)"))
    p = res["ppo"]
    rows.append((f"PPO N={p['num_envs']} SB3VecEnv(native)", f"{p['native']:,.0f} steps/s",
                 f"{p['ratio']:.2f}x DummyVecEnv"))
    rows.append((f"PPO N={p['num_envs']} DummyVecEnv", f"{p['dummy']:,.0f} steps/s", ""))
    rows.append((f"PPO N={p['num_envs']} env + adapter share", f"{100 * p['env_share']:.1f} %",
                 "goal below 10 %"))
    if "team" in res:
        t = res["team"]
        for name in ("single", "shared", "independent"):
            rows.append((f"PPO bilateral N={t['num_envs']} {name}", f"{t[name]:,.0f} sim steps/s",
                         "" if name == "single" else f"{t[f'{name}_vs_single']:.2f}x single"))
    w = [max(len(r[i]) for r in rows) for i in range(3)]
    return "\n".join("  ".join(c.ljust(w[i]) for i, c in enumerate(r)) for r in rows)


if __name__ == "__main__":
    main()
