"""A policy from outside smc-gym's training code, scored like the SMC.

PPO written CleanRL-style in plain torch (one file, top to bottom, explicit seeding) trains on
``smc_gym/Contact1D-v0`` through the task's native vector env, then the deterministic policy is
exported (TorchScript, torch.export and ONNX) with one sidecar holding its observation
normalisation, and the files are scored against the SMC on the fixed evaluation seeds::

    python examples/cleanrl_ppo_contact.py                      # train, export, check
    smc-gym evaluate examples/contact_cleanrl_ppo/policy.onnx --episodes 100
    smc-gym benchmark examples/outside_benchmark.yaml --jobs 2

The run uses training seed 1 of ``smc_gym.agents.core.seeds`` (its own block of env seeds,
below nothing that evaluates), one torch thread, and writes ``training.json`` with its compute.
Needs the ``rl``, ``onnx`` and ``onnx-export`` extras (all in ``dev``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import sys
import time
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.distributions import Normal

import smc_gym
from smc_gym.agents.core.io import versions
from smc_gym.agents.core.seeds import algorithm_seed, train_env_seeds
from smc_gym.agents.learning import outside

ENV_ID = "smc_gym/Contact1D-v0"


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=1, help="training seed (0..999)")
    p.add_argument("--total-steps", type=int, default=3_000_000, help="env steps")
    p.add_argument("--num-envs", type=int, default=32)
    p.add_argument("--num-steps", type=int, default=256, help="steps per env per rollout")
    p.add_argument("--scenario", default="nominal", help="training scenario")
    p.add_argument("--out", default=str(Path(__file__).parent / "contact_cleanrl_ppo"))
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--minibatches", type=int, default=4)
    p.add_argument("--epochs", type=int, default=5)
    p.add_argument("--clip-coef", type=float, default=0.2)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    return p.parse_args()


class RunningMeanStd:
    """Mean and variance of a stream (Chan's parallel update), as SB3's VecNormalize keeps."""

    def __init__(self, shape: tuple[int, ...]) -> None:
        self.mean, self.var, self.count = np.zeros(shape), np.ones(shape), 1e-4

    def update(self, x: np.ndarray) -> None:
        mean, var, n = x.mean(axis=0), x.var(axis=0), x.shape[0]
        delta, total = mean - self.mean, self.count + n
        self.mean = self.mean + delta * n / total
        m2 = self.var * self.count + var * n + delta**2 * self.count * n / total
        self.var, self.count = m2 / total, total


def layer(i: int, o: int, std: float = np.sqrt(2)) -> nn.Linear:
    lin = nn.Linear(i, o)
    nn.init.orthogonal_(lin.weight, std)
    nn.init.constant_(lin.bias, 0.0)
    return lin


class Agent(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int) -> None:
        super().__init__()
        self.critic = nn.Sequential(layer(obs_dim, 64), nn.Tanh(), layer(64, 64), nn.Tanh(),
                                    layer(64, 1, 1.0))
        self.actor_mean = nn.Sequential(layer(obs_dim, 64), nn.Tanh(), layer(64, 64), nn.Tanh(),
                                        layer(64, act_dim, 0.01))
        self.actor_logstd = nn.Parameter(torch.full((1, act_dim), -1.0))

    def value(self, z: torch.Tensor) -> torch.Tensor:
        return self.critic(z).squeeze(-1)

    def dist(self, z: torch.Tensor) -> Normal:
        mean = self.actor_mean(z)
        return Normal(mean, self.actor_logstd.expand_as(mean).exp())


class Deterministic(nn.Module):
    """What is exported: the policy's mean on the normalised observation (the sidecar holds the
    normalisation and says ``output: clip``, as the env clips a sampled action)."""

    def __init__(self, actor_mean: nn.Module) -> None:
        super().__init__()
        self.actor_mean = actor_mean

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return self.actor_mean(z)


def train(args: argparse.Namespace) -> tuple[Agent, RunningMeanStd, dict]:
    # explicit seeding: torch (initial weights, action noise, minibatches) from the training
    # seed, each env's episodes from its own seed in the training seed's block
    torch.manual_seed(algorithm_seed(args.seed))
    torch.set_num_threads(1)

    n, T = args.num_envs, args.num_steps
    envs = gym.make_vec(ENV_ID, num_envs=n, scenario=args.scenario)
    obs_dim, act_dim = envs.single_observation_space.shape[0], envs.single_action_space.shape[0]
    agent = Agent(obs_dim, act_dim)
    opt = torch.optim.Adam(agent.parameters(), lr=args.lr, eps=1e-5)
    obs_rms, ret_rms = RunningMeanStd((obs_dim,)), RunningMeanStd(())
    ret, ep_ret = np.zeros(n), np.zeros(n)

    def norm(o: np.ndarray) -> np.ndarray:
        return np.clip((o - obs_rms.mean) / np.sqrt(obs_rms.var + 1e-8), -10, 10).astype(
            np.float32)

    buf_z = np.zeros((T, n, obs_dim), dtype=np.float32)
    buf_a = np.zeros((T, n, act_dim), dtype=np.float32)
    buf_logp, buf_v, buf_r = (np.zeros((T, n), dtype=np.float32) for _ in range(3))
    buf_done, buf_term, buf_valid = (np.zeros((T, n), dtype=bool) for _ in range(3))

    raw, _ = envs.reset(seed=list(train_env_seeds(args.seed, n)))
    obs_rms.update(raw)
    # the native vector env resets an ended episode on the next step (AutoresetMode.NEXT_STEP):
    # that step's action is ignored and its transition is not one, so it is masked out
    was_done = np.zeros(n, dtype=bool)
    updates = args.total_steps // (n * T)
    t0, c0 = time.perf_counter(), time.process_time()
    curve = []
    for update in range(updates):
        for g in opt.param_groups:
            g["lr"] = args.lr * (1.0 - update / updates)
        ep_returns = []
        for t in range(T):
            z = norm(raw)
            with torch.no_grad():
                zt = torch.from_numpy(z)
                d = agent.dist(zt)
                a = d.sample()
                buf_logp[t] = d.log_prob(a).sum(-1).numpy()
                buf_v[t] = agent.value(zt).numpy()
            buf_z[t], buf_a[t], buf_valid[t] = z, a.numpy(), ~was_done
            raw, r, term, trunc, _ = envs.step(np.clip(a.numpy(), -1.0, 1.0))
            done = term | trunc
            # reward scaling by the std of the discounted return (VecNormalize's norm_reward)
            ret = ret * args.gamma + r
            ret_rms.update(ret[~was_done] if (~was_done).any() else ret)
            ret[done] = 0.0
            buf_r[t] = np.clip(r / np.sqrt(ret_rms.var + 1e-8), -10, 10)
            buf_done[t], buf_term[t] = done, term
            ep_ret += r
            ep_returns += list(ep_ret[done])
            ep_ret[done] = 0.0
            was_done = done
            obs_rms.update(raw)

        # GAE; an ended step bootstraps from the value of the final observation (the next row
        # under NEXT_STEP) unless it terminated, and the advantage does not cross it
        with torch.no_grad():
            last_v = agent.value(torch.from_numpy(norm(raw))).numpy()
        adv = np.zeros((T, n), dtype=np.float32)
        next_adv = np.zeros(n, dtype=np.float32)
        for t in reversed(range(T)):
            next_v = last_v if t == T - 1 else buf_v[t + 1]
            delta = buf_r[t] + args.gamma * next_v * (~buf_term[t]) - buf_v[t]
            next_adv = delta + args.gamma * args.gae_lambda * (~buf_done[t]) * next_adv
            next_adv = np.where(buf_valid[t], next_adv, 0.0).astype(np.float32)
            adv[t] = next_adv
        returns = adv + buf_v

        valid = buf_valid.reshape(-1)
        b_z = torch.from_numpy(buf_z.reshape(-1, obs_dim)[valid])
        b_a = torch.from_numpy(buf_a.reshape(-1, act_dim)[valid])
        b_logp = torch.from_numpy(buf_logp.reshape(-1)[valid])
        b_adv = torch.from_numpy(adv.reshape(-1)[valid])
        b_ret = torch.from_numpy(returns.reshape(-1)[valid])
        size = b_z.shape[0]
        mb = size // args.minibatches
        for _ in range(args.epochs):
            perm = torch.randperm(size)
            for k in range(args.minibatches):
                idx = perm[k * mb:(k + 1) * mb]
                d = agent.dist(b_z[idx])
                logp = d.log_prob(b_a[idx]).sum(-1)
                ratio = (logp - b_logp[idx]).exp()
                a_n = (b_adv[idx] - b_adv[idx].mean()) / (b_adv[idx].std() + 1e-8)
                pg = torch.max(-a_n * ratio,
                               -a_n * ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef)).mean()
                v_loss = 0.5 * ((agent.value(b_z[idx]) - b_ret[idx]) ** 2).mean()
                loss = pg + args.vf_coef * v_loss
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                opt.step()
        steps = (update + 1) * n * T
        if ep_returns:
            curve.append({"env_steps": steps, "episode_return_mean": float(np.mean(ep_returns))})
        if (update + 1) % max(1, updates // 10) == 0 or update == updates - 1:
            last = f", last training episodes' return {curve[-1]['episode_return_mean']:.4g}" \
                if curve else ""
            print(f"{steps:>9} steps  {time.perf_counter() - t0:6.1f} s{last}", flush=True)
    envs.close()
    compute = {"env_steps": updates * n * T, "seconds": time.perf_counter() - t0,
               "cpu_seconds": time.process_time() - c0, "torch_threads": 1,
               "train_seed": args.seed, "scenario": args.scenario, "curve": curve}
    return agent, obs_rms, compute


def export(agent: Agent, obs_rms: RunningMeanStd, out: Path, scenario: str) -> list[Path]:
    """TorchScript, torch.export and ONNX files of the deterministic policy, one sidecar."""
    out.mkdir(parents=True, exist_ok=True)
    policy = Deterministic(agent.actor_mean).eval()
    obs_dim = agent.actor_mean[0].in_features
    example = (torch.zeros(2, obs_dim),)
    batch = torch.export.Dim("batch")
    with warnings.catch_warnings():  # TorchScript's deprecation notice; it still loads
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.jit.script(policy).save(str(out / "policy.pt"))
    program = torch.export.export(policy, example, dynamic_shapes=({0: batch},))
    torch.export.save(program, str(out / "policy.pt2"))
    torch.onnx.export(policy, example, str(out / "policy.onnx"), input_names=["obs"],
                      output_names=["action"], dynamic_shapes=({0: batch},),
                      external_data=False, verbose=False)
    scrub_paths(out / "policy.pt2")
    scrub_paths(out / "policy.onnx")
    outside.write_sidecar(
        out / "policy.yaml", "contact", "clip", obs_mean=obs_rms.mean,
        obs_std=np.sqrt(obs_rms.var + 1e-8), clip=10.0, scenario=scenario,
        description="CleanRL-style PPO in plain torch (examples/cleanrl_ppo_contact.py): the "
                    "mean of the Gaussian policy on the normalised observation")
    return [out / "policy.pt", out / "policy.pt2", out / "policy.onnx"]


def scrub_paths(path: Path) -> None:
    """Remove the machine's paths that exporters write into their debug records (source file
    names in stack traces): the files must not name where they were made."""
    import re
    import zipfile

    # torch.export keeps each node's stack trace as a JSON string; it is debug information only
    trace = re.compile(rb'"stack_trace": "(?:[^"\\]|\\.)*"')
    if path.suffix == ".onnx":
        import onnx

        model = onnx.load(str(path))
        for node in model.graph.node:  # the stack trace of the torch call behind each node
            node.doc_string = ""
            del node.metadata_props[:]
        model.graph.doc_string = ""
        onnx.save(model, str(path))
        return
    with zipfile.ZipFile(path) as zin:
        items = [(i, zin.read(i.filename)) for i in zin.infolist()]
    with zipfile.ZipFile(path, "w") as zout:
        for info, data in items:
            zout.writestr(info, trace.sub(b'"stack_trace": ""', data))


def check(agent: Agent, obs_rms: RunningMeanStd, files: list[Path]) -> None:
    """Each file, loaded as the benchmark loads it, gives the torch module's actions."""
    rng = np.random.default_rng(0)
    obs = rng.normal(obs_rms.mean, np.sqrt(obs_rms.var), size=(256, len(obs_rms.mean)))
    obs = obs.astype(np.float32)
    z = np.clip((obs - obs_rms.mean) / np.sqrt(obs_rms.var + 1e-8), -10, 10).astype(np.float32)
    with torch.no_grad():
        want = np.clip(agent.actor_mean(torch.from_numpy(z)).numpy().astype(np.float64), -1, 1)
    nominal = gym.make(ENV_ID).unwrapped.nominal
    for f in files:
        ctrl = outside.load_policy_file(f).factory()(nominal, len(obs))
        err = float(np.abs(ctrl.act(obs) - want).max())
        print(f"{f.name}: max |action - torch| = {err:.3g} on 256 observations")
        assert err < 1e-5, f


def main() -> None:
    args = parse_args()
    _ = smc_gym  # registers the envs
    agent, obs_rms, compute = train(args)
    out = Path(args.out)
    files = export(agent, obs_rms, out, args.scenario)
    check(agent, obs_rms, files)
    compute["command"] = shlex.join(["python", *sys.argv])
    compute["versions"] = {**versions(), "torch": torch.__version__}
    compute["machine"] = f"{platform.machine()}, {os.cpu_count()} logical CPUs"
    (out / "training.json").write_text(json.dumps(compute, indent=1) + "\n")
    print(f"{compute['env_steps']} env steps, {compute['seconds']:.1f} s wall, "
          f"{compute['cpu_seconds']:.1f} CPU s; wrote {', '.join(str(f) for f in files)}")


if __name__ == "__main__":
    main()
