"""Master and slave as two learning agents, trained on the batched bilateral simulator.

The PettingZoo env ``smc_gym.pz.bilateral_v0`` gives each side its own observation and reward
(``r_master``, ``r_slave``, with ``w_shared`` of the other's term). Training steps the native
bilateral vector env instead of one Python PettingZoo env per sub-env: :class:`TeamVectorEnv`
turns its ``N`` sub-envs into ``N`` rows per learning agent, each row one agent's observation,
action and reward, so any stable-baselines3 algorithm trains on it through
:class:`smc_gym.agents.learning.sb3_vec.SB3VecEnv` like on a single-agent env.

Modes (run config section ``team``):

* ``shared``: one policy for both agents. Both sides' observations have the same layout
  (``smc_gym.bilateral.SIDE_OBS_FIELDS``), so a row is that side's observation followed by a
  one-hot agent indicator (master, slave) that tells the shared policy which actuator it drives.
* ``independent``: one actor-critic per agent (:class:`PerAgentPolicy`, PPO only), trained
  simultaneously, each on its own reward with its own value function. They share one PPO update
  schedule: the minibatches mix both agents' rows, and the optimizer, the gradient-norm clip and
  the observation/reward normalisation statistics are common. We chose simultaneous learners
  (independent PPO) over alternating best responses because each agent then adapts to the
  partner it will be evaluated with, every env step trains both, and the run folder, Ctrl-C and
  ``--resume`` are those of every other run; alternating phases would spend half the budget on
  a frozen side and need a schedule of their own.
* ``slave`` / ``master``: a mixed team. The named side learns; the other side is a fixed
  controller (``team.fixed``): a bilateral baseline by name (``smc`` is the SMC's master or
  slave half) or a run folder (a trained pair, or any trained bilateral controller).

Episodes end together for both agents (both terminate on a failure, both truncate at the time
limit), and the time limit is a truncation: in the same-step autoreset mode training asks for,
:class:`TeamVectorEnv` reports each row's last observation in ``info["final_obs"]``, which SB3
bootstraps from (SuperSuit's conversion of a PettingZoo env drops that distinction).

A trained team is a controller like any other (:class:`TeamController`): it goes through
``smc_gym.agents.core.rollout.evaluate_batched`` and ``smc-gym evaluate``. :func:`team_agents`
gives one
callable per PettingZoo agent, so a trained pair drives ``bilateral_v0.parallel_env()`` with one
call per agent, with the same metrics on the same seed (``tests/test_team.py``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from smc_gym.baselines import Controller
from smc_gym.config import ConfigError
from smc_gym.env_base import check_keywords
from smc_gym.tasks import TASK_SPECS
from smc_gym.vector import SubEnvAttributes, parse_autoreset_mode

#: the task whose two-agent view (``TaskSpec.agents``) the teams drive: one shared policy
#: needs both agents to observe the same layout, which that view states
TEAM_TASK = next(n for n, s in TASK_SPECS.items() if len(s.agents) == 2)
_VIEWS = TASK_SPECS[TEAM_TASK].agents
ENV_ID = TASK_SPECS[TEAM_TASK].env_id
AGENTS = tuple(_VIEWS)
MODES = ("none", "shared", "independent", *AGENTS)
#: the learning agents of each mode, in row order
LEARNERS: dict[str, tuple[str, ...]] = {"shared": AGENTS, "independent": AGENTS,
                                        **{a: (a,) for a in AGENTS}}
SIDE_OBS_DIM = len(_VIEWS[AGENTS[0]].obs_low)
#: a team row: one side's observation, then the one-hot agent indicator (in AGENTS order)
TEAM_OBS_DIM = SIDE_OBS_DIM + len(AGENTS)
TEAM_OBS_SPACE = spaces.Box(
    np.concatenate([_VIEWS[AGENTS[0]].obs_low, np.zeros(len(AGENTS), np.float32)]),
    np.concatenate([_VIEWS[AGENTS[0]].obs_high, np.ones(len(AGENTS), np.float32)]),
    dtype=np.float32)


def check_team(mode: str, task: str, algo: str, residual: bool, use_sde: bool = False) -> None:
    """``ConfigError`` (one line) for a team mode a run cannot have."""
    if mode not in MODES:
        raise ConfigError(f"team.mode must be one of {', '.join(MODES)}, got {mode!r}")
    if mode == "none":
        return
    if task != TEAM_TASK:
        raise ConfigError(f"team.mode {mode!r} needs task {TEAM_TASK} (two agents), got {task!r}")
    if residual:
        raise ConfigError("team.mode and residual.enabled cannot be combined; a mixed team "
                          "with the SMC is team.mode slave or master")
    if mode == "independent" and algo != "ppo":
        raise ConfigError(f"team.mode independent trains with ppo only, got algo.name {algo!r}; "
                          f"shared, master and slave accept ppo, sac and td3")
    if mode == "independent" and use_sde:
        raise ConfigError("team.mode independent does not support algo.use_sde (each agent's "
                          "network has its own noise); set algo.use_sde: false")


def side_rows(obs: np.ndarray, agent: str) -> np.ndarray:
    """One agent's rows ``(N, TEAM_OBS_DIM)`` from full bilateral observations ``(N, 22)``."""
    obs = np.asarray(obs, dtype=np.float32)
    j = AGENTS.index(agent)
    half = obs[:, _VIEWS[agent].obs]
    onehot = np.zeros((obs.shape[0], len(AGENTS)), dtype=np.float32)
    onehot[:, j] = 1.0
    return np.concatenate([half, onehot], axis=1)


def team_rows(obs: np.ndarray, learners: tuple[str, ...]) -> np.ndarray:
    """Rows of every learner, agent-major: rows ``j N .. (j + 1) N - 1`` are learner ``j``."""
    return np.concatenate([side_rows(obs, a) for a in learners], axis=0)


def fixed_side(mode: str) -> str | None:
    """The side a fixed controller drives in a mixed team (``None`` for shared/independent)."""
    learners = LEARNERS[mode]
    return None if len(learners) == 2 else next(a for a in AGENTS if a not in learners)


def baseline_factory(ref: str):
    """``factory(nominal, num_envs)`` of a bilateral baseline by name (a mixed team's fixed
    side; ``smc_gym.agents.learning.refs.fixed_factory`` also takes run folders)."""
    from smc_gym.baselines import CONTROLLERS, make_controller

    if ref not in CONTROLLERS[TEAM_TASK]:
        raise ConfigError(f"team.fixed: unknown bilateral controller or run folder {ref!r}; "
                          f"accepted: {', '.join(CONTROLLERS[TEAM_TASK])} or a run folder")

    def factory(nominal: Any, num_envs: int) -> Controller:
        return make_controller(TEAM_TASK, ref, nominal, num_envs)

    return factory


def _tile(info: dict[str, Any], times: int) -> dict[str, Any]:
    """A vector ``info`` of N sub-envs repeated for ``times`` agents' rows (``times * N``)."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if isinstance(value, dict):
            out[key] = _tile(value, times)
        elif isinstance(value, np.ndarray):
            out[key] = np.concatenate([value] * times, axis=0)
        else:
            out[key] = value
    return out


def agent_rewards(info: dict[str, Any], agent: str) -> np.ndarray:
    """Each sub-env's reward of ``agent`` for the step just taken (``info["reward_<agent>"]``);
    an episode that ended and was reset in the same step reports it in ``final_info``."""
    key = f"reward_{agent}"
    r = np.array(info[key], dtype=np.float64)
    if "final_info" in info:
        done = info["_final_info"]
        r[done] = np.asarray(info["final_info"][key])[done]
    return r


class TeamVectorEnv(SubEnvAttributes, VectorEnv):
    """The bilateral native vector env as ``num_envs * len(learners)`` agent rows.

    ``TeamVectorEnv(num_envs, scenario="sponge", mode="shared", fixed="smc",
    autoreset_mode="NextStep", **overrides)``: ``num_envs`` simulated sub-envs; ``mode`` as in
    the module docstring; ``fixed`` the fixed side's controller in a mixed team (a name, a run
    folder or a factory); ``overrides`` any ``BilateralParams`` field (e.g. ``w_shared``).

    * Rows are agent-major: row ``j * num_envs + i`` is learner ``j`` in sub-env ``i``.
    * Observation: ``Box((TEAM_OBS_DIM,))`` per row, that side's PettingZoo observation and the
      one-hot agent indicator. Action: ``Box(-1, 1, (1,))`` per row, that side's actuator.
    * Reward: the row's agent's reward (``r_master`` or ``r_slave``); terminations and
      truncations are the sub-env's, for each of its rows.
    * Autoreset, ``metadata["autoreset_mode"]``: ``"NextStep"`` (the default, Gymnasium's: the
      step after an episode ended starts the next one, ignoring the rows' actions, reward 0) or
      ``"SameStep"`` (what SB3 training uses: the ending step starts the next episode, and
      ``info["final_obs"]`` holds the last rows of the ended one). ``"Disabled"`` and
      ``reset(options={"reset_mask": ...})`` are not offered: a fixed side's batched
      controller starts some rows' episodes only at a step.
    * ``info`` holds the sub-envs' info repeated per row (the same keys at every step).
    * ``get_attr``, ``call`` and ``set_attr`` answer per row: a row's sub-env attribute (its
      simulated sub-env's), ``agent`` (the row's learner), ``mode``, ``learners`` and the team's
      ``observation_space`` and ``action_space``. ``set_attr`` of ``np_random`` needs the same
      generator for the rows of one simulated sub-env.
    * Seeding: ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i``; a list of seeds (one per
      row, as SB3's ``VecEnv.seed`` gives) seeds sub-env ``i`` with the first ``num_envs``.
    """

    def __init__(self, num_envs: int, scenario: str = "sponge", mode: str = "shared",
                 fixed: Any = "smc",
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 **env_overrides: Any) -> None:
        if mode not in LEARNERS:
            raise ConfigError(f"mode must be one of {', '.join(LEARNERS)}, got {mode!r}")
        owner = type(self).__name__
        fields = {k: v for k, v in env_overrides.items() if k != "render_mode"}
        check_keywords(f"{owner}.__init__", fields, TASK_SPECS[TEAM_TASK].scenarios.get(scenario),
                       ("num_envs", "scenario", "mode", "fixed", "autoreset_mode",
                        "render_mode"))
        self.autoreset_mode = parse_autoreset_mode(
            autoreset_mode, (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP), owner)
        self.venv = gym.make_vec(ENV_ID, num_envs=num_envs, scenario=scenario,
                                 autoreset_mode=self.autoreset_mode, **env_overrides)
        self.mode, self.learners = mode, LEARNERS[mode]
        self.n_sim = num_envs
        self.num_envs = num_envs * len(self.learners)
        self.nominal = self.venv.unwrapped.nominal
        self.fixed_side = fixed_side(mode)
        self.fixed: Controller | None = None
        if self.fixed_side is not None:
            factory = baseline_factory(fixed) if isinstance(fixed, str) else fixed
            self.fixed = factory(self.nominal, num_envs)
        self.single_observation_space = TEAM_OBS_SPACE
        self.single_action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = gym.vector.utils.batch_space(TEAM_OBS_SPACE, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space,
                                                         self.num_envs)
        self.metadata = {**self.venv.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = self.venv.render_mode
        self._a_fixed = np.zeros((num_envs, len(AGENTS)))
        self._restarting = np.zeros(num_envs, dtype=bool)  # next-step: starts a new episode

    @property
    def params(self):
        return self.venv.unwrapped.params

    def reset(self, *, seed: Any = None, options: dict | None = None):
        if options is not None and "reset_mask" in options:
            raise ValueError(f"{type(self).__name__} resets every sub-env at once (a fixed "
                             f"side's batched controller starts some rows' episodes only at a "
                             f"step); use autoreset_mode 'NextStep' or 'SameStep'")
        if isinstance(seed, list | tuple):
            seed = list(seed)[:self.n_sim]
        obs, info = self.venv.reset(seed=seed, options=options)
        self._restarting[:] = False
        if self.fixed is not None:
            self.fixed.reset()
            self._a_fixed = self.fixed.act(obs)
        return team_rows(obs, self.learners), _tile(info, len(self.learners))

    def step(self, actions: Any):
        n = self.n_sim
        a = np.asarray(actions, dtype=np.float64).reshape(-1)
        if a.shape != (self.num_envs,) or not np.all(np.isfinite(a)):
            raise ValueError(f"actions must be {self.num_envs} finite numbers (one per agent "
                             f"row), got shape {np.shape(actions)}")
        joint = np.array(self._a_fixed, dtype=np.float64, copy=True)
        for j, agent in enumerate(self.learners):
            joint[:, _VIEWS[agent].action[0]] = a[j * n:(j + 1) * n]
        obs, _, terminated, truncated, info = self.venv.step(joint.astype(np.float32))
        rewards = np.concatenate([agent_rewards(info, ag) for ag in self.learners])
        done = np.asarray(terminated) | np.asarray(truncated)
        final_obs = None
        if self.autoreset_mode is AutoresetMode.SAME_STEP and done.any():
            last = np.array(obs, dtype=np.float32, copy=True)
            for i in np.flatnonzero(done):
                last[i] = info["final_obs"][i]
            rows = team_rows(last, self.learners)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for r in np.flatnonzero(np.tile(done, len(self.learners))):
                final_obs[r] = rows[r]
            if self.fixed is not None:
                self.fixed.reset(done)
        elif self._restarting.any() and self.fixed is not None:
            # next-step: these sub-envs ignored the actions and started a new episode
            self.fixed.reset(self._restarting)
        if self.autoreset_mode is AutoresetMode.NEXT_STEP:
            self._restarting = done
        out = _tile(info, len(self.learners))
        if final_obs is not None:
            out["final_obs"] = final_obs
        if self.fixed is not None:
            self._a_fixed = self.fixed.act(obs)
        k = len(self.learners)
        return (team_rows(obs, self.learners), rewards, np.tile(terminated, k),
                np.tile(truncated, k), out)

    def render(self):
        return self.venv.render()

    def close(self, **kwargs: Any) -> None:
        self.venv.close()

    # -- sub-env attributes, per row (SubEnvAttributes) -----------------------------------------
    def _sub_env_getters(self) -> dict[str, Any]:
        k, rows = len(self.learners), self.num_envs

        def per_row(get: Any) -> Any:
            return lambda: tuple(get()) * k  # agent-major: row j n + i is sub-env i

        def shared(value: Any) -> Any:
            return lambda: (value,) * rows

        inner = self.venv.unwrapped._sub_env_getters()
        return {**{name: per_row(get) for name, get in inner.items()},
                "agent": lambda: tuple(a for a in self.learners for _ in range(self.n_sim)),
                "mode": shared(self.mode), "learners": shared(self.learners),
                "observation_space": shared(self.single_observation_space),
                "action_space": shared(self.single_action_space)}

    def _sub_env_setters(self) -> dict[str, Any]:
        n = self.n_sim

        def through(name: str, setter: Any) -> Any:
            def set_rows(values: list[Any]) -> None:
                for r in range(n, self.num_envs):
                    if values[r] is not values[r % n]:
                        raise ValueError(
                            f"rows {r % n} and {r} of {type(self).__name__} are agents of one "
                            f"simulated sub-env and share its {name}; give them the same value")
                setter(values[:n])
            return set_rows

        return {name: through(name, setter)
                for name, setter in self.venv.unwrapped._sub_env_setters().items()}


# --- independent learners ------------------------------------------------------------------------

def is_master_row(obs: Any) -> Any:
    """Rows whose agent indicator says master (the indicator is the last two entries; after
    observation normalisation master rows still have the larger first entry)."""
    return obs[:, -2] > obs[:, -1]


try:  # PerAgentPolicy needs torch; smc_gym and the baselines never import this module's torch
    from stable_baselines3.common.policies import ActorCriticPolicy as _ACP
except ImportError:  # pragma: no cover - the rl extra is not installed
    _ACP = object  # type: ignore[assignment,misc]


class PerAgentPolicy(_ACP):  # type: ignore[misc,valid-type]
    """One actor-critic per agent in one SB3 policy: row ``r`` goes to the network of the agent
    its indicator names (``agent_policies[0]`` master, ``[1]`` slave).

    The networks share no parameter (not the features, the heads or the exploration noise), so
    each agent's gradient comes only from its own rows; the optimizer holds both parameter sets
    (Adam's per-parameter statistics keep them apart).
    """

    def __init__(self, observation_space, action_space, lr_schedule, **kwargs: Any) -> None:
        self._sub_kwargs = dict(kwargs)
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build(self, lr_schedule) -> None:
        import torch as th

        self.agent_policies = th.nn.ModuleList(
            _ACP(self.observation_space, self.action_space, lr_schedule, **self._sub_kwargs)
            for _ in AGENTS)
        for sub in self.agent_policies:
            sub.optimizer = None  # the outer optimizer owns every parameter
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1),
                                              **self.optimizer_kwargs)

    def _route(self, obs):
        m = is_master_row(obs)
        return ((0, m), (1, ~m))

    def forward(self, obs, deterministic: bool = False):
        import torch as th

        n = obs.shape[0]
        actions = th.zeros((n, *self.action_space.shape), dtype=th.float32)
        values = th.zeros((n, 1))
        log_prob = th.zeros(n)
        for j, m in self._route(obs):
            if m.any():
                a, v, lp = self.agent_policies[j](obs[m], deterministic)
                actions[m], values[m], log_prob[m] = a.to(actions.dtype), v, lp
        return actions, values, log_prob

    def evaluate_actions(self, obs, actions):
        import torch as th

        n = obs.shape[0]
        values, log_prob, entropy = th.zeros((n, 1)), th.zeros(n), th.zeros(n)
        for j, m in self._route(obs):
            if m.any():
                v, lp, ent = self.agent_policies[j].evaluate_actions(obs[m], actions[m])
                values[m], log_prob[m] = v, lp
                entropy[m] = ent if ent is not None else -lp
        return values, log_prob, entropy

    def predict_values(self, obs):
        import torch as th

        values = th.zeros((obs.shape[0], 1))
        for j, m in self._route(obs):
            if m.any():
                values[m] = self.agent_policies[j].predict_values(obs[m])
        return values

    def _predict(self, observation, deterministic: bool = False):
        import torch as th

        out = th.zeros((observation.shape[0], *self.action_space.shape))
        for j, m in self._route(observation):
            if m.any():
                out[m] = self.agent_policies[j]._predict(observation[m], deterministic).float()
        return out

    def get_distribution(self, obs):
        raise NotImplementedError("PerAgentPolicy has one distribution per agent; use "
                                  "agent_policies[j].get_distribution on that agent's rows")


# --- a trained team as a controller ----------------------------------------------------------

class TeamController:
    """Batched controller of a trained team on the full bilateral observation ``(N, 22)``:
    the learners' policy acts on their rows, the fixed side (mixed teams) on the observation."""

    task = TEAM_TASK

    def __init__(self, policy: Any, learners: tuple[str, ...], fixed: Controller | None,
                 num_envs: int) -> None:
        self.policy, self.learners, self.fixed = policy, learners, fixed
        self.num_envs = num_envs
        self.fixed_side = next((a for a in AGENTS if a not in learners), None)

    def reset(self, mask: np.ndarray | None = None) -> None:
        if self.fixed is not None:
            self.fixed.reset(mask)

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        n = obs.shape[0]
        out = np.zeros((n, len(AGENTS)))
        if self.fixed is not None:
            j = _VIEWS[self.fixed_side].action[0]
            out[:, j] = self.fixed.act(obs)[:, j]
        # one policy call per agent, as a PettingZoo loop makes them, so a single episode gives
        # the same actions bit for bit (a batch of both agents' rows may round differently)
        for agent in self.learners:
            out[:, _VIEWS[agent].action[0]] = self.policy.act(side_rows(obs, agent))[:, 0]
        return out

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {}


# --- one callable per PettingZoo agent -----------------------------------------------------------

class AgentPolicy:
    """One PettingZoo agent's controller: ``policy(obs)`` maps that agent's observation
    ``(11,)`` (or a batch ``(k, 11)``) to its action ``(1,)`` (``(k, 1)``); ``reset()`` at the
    start of an episode."""

    def __init__(self, agent: str, act: Any, reset: Any) -> None:
        self.agent, self._act, self._reset = agent, act, reset

    def reset(self) -> None:
        self._reset()

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32)
        single = o.ndim == 1
        a = np.asarray(self._act(o.reshape(-1, SIDE_OBS_DIM)), dtype=np.float32).reshape(-1, 1)
        return a[0] if single else a


def _learned_agent(agent: str, model: Any, normalizer: Any | None) -> AgentPolicy:
    from smc_gym.agents.learning.policy import PolicyController

    j = AGENTS.index(agent)

    def act(side_obs: np.ndarray) -> np.ndarray:
        onehot = np.zeros((side_obs.shape[0], len(AGENTS)), np.float32)
        onehot[:, j] = 1.0
        pc = PolicyController(model, normalizer, TEAM_TASK, side_obs.shape[0])
        return pc.act(np.concatenate([side_obs, onehot], axis=1))

    return AgentPolicy(agent, act, lambda: None)


def _half_agent(agent: str, half: Any) -> AgentPolicy:
    return AgentPolicy(agent, half.act, half.reset)


def custom_objects(cfg: dict[str, Any]) -> dict[str, Any] | None:
    """What SB3's ``load`` needs to rebuild a run's policy: an independent pair's
    :class:`PerAgentPolicy` by this module's class, not by the pickled module path."""
    if cfg.get("team", {}).get("mode", "none") == "independent":
        return {"policy_class": PerAgentPolicy}
    return None


def team_agents(run_dir: str | Path, nominal: Any, which: str = "best") -> dict[str, AgentPolicy]:
    """``{"master": policy, "slave": policy}`` of a trained team run, for the PettingZoo env:

        env = bilateral_v0.parallel_env(scenario="steel")
        pols = team_agents("runs/bilateral_two_agent_shared_ppo/1", env.nominal)
        obs, infos = env.reset(seed=1000000)
        for p in pols.values():
            p.reset()
        while env.agents:
            obs, rewards, terms, truncs, infos = env.step(
                {a: pols[a](obs[a]) for a in env.agents})

    A mixed team's fixed side must act on its own side's observation (a baseline with master
    and slave halves, such as ``smc``, or another team run).
    """
    from smc_gym.agents.learning.policy import load_model, read_run_config

    cfg = read_run_config(run_dir)
    mode = cfg.get("team", {}).get("mode", "none")
    if mode == "none":
        raise ConfigError(f"{str(run_dir)!r} is a single-agent run (team.mode none); it acts "
                          f"on both sides' observations and cannot be split into agents")
    model, norm = load_model(run_dir, which, custom_objects(cfg))
    out = {a: _learned_agent(a, model, norm) for a in LEARNERS[mode]}
    side = fixed_side(mode)
    if side is not None:
        ref = cfg["team"]["fixed"]
        if Path(ref).is_dir():
            out[side] = team_agents(ref, nominal, which)[side]
        else:
            from smc_gym.baselines import make_controller

            ctrl = make_controller(TEAM_TASK, ref, nominal, 1)
            if not hasattr(ctrl, "split"):
                raise ConfigError(f"team.fixed {ref!r} has no master and slave halves; it "
                                  f"cannot act as one PettingZoo agent")
            halves = dict(zip(AGENTS, ctrl.split(), strict=True))
            out[side] = _half_agent(side, halves[side])
    return out
