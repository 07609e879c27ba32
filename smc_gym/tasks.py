"""The tasks of smc-gym and what tools need to know about each: env id, signals, scenarios,
the parameter classes, the metrics function and its key metrics, the plot of an episode, the
reference controller, the agents of a multi-agent view, the demo runs and their targets. The
CLI, the benchmark, the hybrids and the plots read these facts here and branch on no task name,
so a new task is one package under ``smc_gym`` and one entry here (plus its controllers in
``smc_gym.baselines.CONTROLLERS``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smc_gym import metrics
from smc_gym.bilateral import physics as bilateral_physics
from smc_gym.bilateral.params import BilateralNominal, BilateralParams
from smc_gym.bilateral.params import normalisers as bilateral_normalisers
from smc_gym.bilateral.plot import overlay_bilateral, plot_bilateral
from smc_gym.bilateral.scenarios import SCENARIOS as BILATERAL_SCENARIOS
from smc_gym.contact import physics as contact_physics
from smc_gym.contact.params import ContactNominal, ContactParams
from smc_gym.contact.plot import overlay_contact, plot_contact
from smc_gym.contact.scenarios import SCENARIOS as CONTACT_SCENARIOS
from smc_gym.piezo import physics as piezo_physics
from smc_gym.piezo.metrics import piezo_metrics
from smc_gym.piezo.params import PiezoNominal, PiezoParams
from smc_gym.piezo.plot import overlay_piezo, plot_piezo
from smc_gym.piezo.scenarios import SCENARIOS as PIEZO_SCENARIOS
from smc_gym.scenarios import ScenarioRegistry


@dataclass(frozen=True)
class AgentView:
    """One agent of a task's multi-agent view: its slice of the single-agent observation, the
    bounds of that slice and the columns of the single-agent action it drives."""

    obs: slice
    action: tuple[int, ...]
    obs_low: np.ndarray
    obs_high: np.ndarray


@dataclass(frozen=True)
class TaskSpec:
    name: str
    env_id: str
    #: names of the true signals in ``info`` of every step
    signals: tuple[str, ...]
    scenarios: ScenarioRegistry
    #: (signals, params as dict, failed) -> metrics dict
    score: Callable[[Mapping[str, np.ndarray], Mapping[str, Any], bool], dict]
    #: the env's default scenario
    default_scenario: str
    #: the parameter dataclass (true values) and the nominal model controllers see
    params_cls: type
    nominal_cls: type
    #: the two metrics the benchmark's tables show beside the cost
    key_metrics: tuple[str, str]
    #: ``plot(trajectory) -> matplotlib Figure`` of one recorded episode
    plot: Callable[[Any], Any]
    #: ``overlay(trajectories) -> Figure``: several controllers on one seed
    overlay: Callable[[list[Any]], Any]
    #: the controller every entry is scored against (a name of ``baselines.CONTROLLERS``)
    reference: str = "smc"
    #: agents of the multi-agent view (PettingZoo, two-agent teams, one-sided hybrids); empty
    #: for a single-agent task
    agents: Mapping[str, AgentView] = field(default_factory=dict)
    #: ``smc-gym demo``: (scenario, controller overrides, label, scored against the targets)
    demo_runs: tuple[tuple[str, dict, str, bool], ...] = ()
    #: the README's targets of the SMC: metric -> (upper bound, unit)
    targets: Mapping[str, tuple[float, str]] = field(default_factory=dict)
    #: metric columns of the demo table and its title
    demo_columns: tuple[str, ...] = ()
    demo_title: str = ""

    @property
    def hybrid_sides(self) -> tuple[str, ...]:
        """What a hybrid's learned part may drive: ``"both"`` or one agent."""
        return ("both", *self.agents)

    def metrics(self, traj: Any) -> dict[str, float | None]:
        return self.score(traj.signals, traj.meta["params"], bool(traj.meta.get("failure")))


def _max_steps(params) -> int:
    return int(round(params["time_limit"] / params["control_dt"]))


def _contact_score(signals, params, failed):
    return metrics.contact_metrics(signals, dt=params["control_dt"], u_max=params["u_max"],
                                   failed=failed, obstacle=params["obstacle"],
                                   max_steps=_max_steps(params))


def _bilateral_score(signals, params, failed):
    pos_norm, force_norm = bilateral_normalisers(params["alpha"], params["x_w"],
                                                 params["op_depth"], params["k_h"])
    return metrics.bilateral_metrics(signals, dt=params["control_dt"], alpha=params["alpha"],
                                     beta=params["beta"], f_max_m=params["f_max_m"],
                                     f_max_s=params["f_max_s"], pos_norm=pos_norm,
                                     force_norm=force_norm, failed=failed,
                                     max_steps=_max_steps(params))


def _piezo_score(signals, params, failed):
    v_max, v_min = params["v_max"], params["v_min"]
    return piezo_metrics(signals, dt=params["control_dt"], v_mid=0.5 * (v_max + v_min),
                         v_half=0.5 * (v_max - v_min), failed=failed,
                         load_cell=params["load_cell"], max_steps=_max_steps(params))


def _bilateral_agents() -> dict[str, AgentView]:
    # both sides observe the same fields (SIDE_OBS_FIELDS): master first, then slave
    n = bilateral_physics.SIDE_OBS_DIM
    low, high = bilateral_physics.SIDE_OBS_LOW, bilateral_physics.SIDE_OBS_HIGH
    return {"master": AgentView(slice(0, n), (0,), low, high),
            "slave": AgentView(slice(n, 2 * n), (1,), low, high)}


TASK_SPECS: dict[str, TaskSpec] = {
    "contact": TaskSpec(
        "contact", "smc_gym/Contact1D-v0", contact_physics.SIGNALS, CONTACT_SCENARIOS,
        _contact_score, "nominal", ContactParams, ContactNominal,
        key_metrics=("track_rmse", "force_rms"), plot=plot_contact,
        overlay=overlay_contact,
        demo_runs=(("paper", {}, "smc", True), ("paper", {"alpha": 0.25}, "smc alpha=0.25", False),
                   ("paper-limit40", {}, "smc", True), ("paper-limit12", {}, "smc", True)),
        targets={"track_rmse": (2e-3, "m"), "force_exceed_rms": (2.0, "N")},
        demo_columns=("track_rmse", "track_max", "force_exceed_rms", "force_deficit_rms",
                      "impact_peak", "u_tv", "cost"),
        demo_title="Discrete-time SMC on the paper's contact scenarios (Sec. 3.2; seed 0, 2 s, "
                   "T = 1e-4 s)"),
    "bilateral": TaskSpec(
        "bilateral", "smc_gym/Bilateral1D-v0", bilateral_physics.SIGNALS, BILATERAL_SCENARIOS,
        _bilateral_score, "sponge", BilateralParams, BilateralNominal,
        key_metrics=("pos_nrmse", "force_nrmse"), plot=plot_bilateral,
        overlay=overlay_bilateral,
        agents=_bilateral_agents(),
        demo_runs=(("sponge", {}, "smc", True), ("steel", {}, "smc", True)),
        targets={"pos_nrmse": (0.05, ""), "force_nrmse": (0.05, "")},
        demo_columns=("pos_nrmse", "force_nrmse", "impact_force_err", "passivity_min",
                      "u_tv_m", "u_tv_s", "cost"),
        demo_title="Bilateral SMC of eqs. 16-18 (Sec. 3.4; seed 0, control_dt = 1 ms)"),
    "piezo": TaskSpec(
        "piezo", "smc_gym/Piezo1D-v0", piezo_physics.SIGNALS, PIEZO_SCENARIOS,
        _piezo_score, "nominal", PiezoParams, PiezoNominal,
        key_metrics=("track_rmse", "force_rms"), plot=plot_piezo, overlay=overlay_piezo,
        demo_runs=(("nominal", {}, "smc", True), ("nominal-limit21.5", {}, "smc", True)),
        targets={"track_rmse": (2e-8, "m"), "force_rms": (2.0, "N")},
        demo_columns=("track_rmse", "track_max", "force_exceed_rms", "force_deficit_rms",
                      "impact_peak", "u_tv", "cost"),
        demo_title="The paper's SMC on the PZT stack (Sec. 3.2, Figs. 4-5; seed 0, one period "
                   "of x_r = 20 + cos(0.5 t) um, control_dt = 1 ms)"),
}


#: the hybrids (smc_gym.agents.learning.residual and .scheduled), registered for every task: the
#: SMC plus a learned correction, or the SMC with learned gains, for users who train with plain
#: SB3 or rl_zoo3; their classes take the task as a keyword, so a new task needs no code there
HYBRIDS = (("Residual", "residual"), ("Scheduled", "scheduled"))


def env_name(spec: TaskSpec) -> str:
    """``Contact1D`` of ``smc_gym/Contact1D-v0``: the stem of a task's env and class names."""
    return spec.env_id.removeprefix("smc_gym/").rpartition("-v")[0]


def register_envs() -> None:
    """Register every task of :data:`TASK_SPECS` with Gymnasium: ``spec.env_id`` is
    ``<Name>Env`` of ``smc_gym.<task>.env`` with ``<Name>VectorEnv`` of
    ``smc_gym.<task>.vector_env`` as its native vector env, and ``smc_gym/<Name>Residual-v0``
    and ``smc_gym/<Name>Scheduled-v0`` are its hybrids. Entry points are names (nothing is
    imported until an env is made); an id already registered is left as it is."""
    from gymnasium.envs.registration import register, registry

    for task, spec in TASK_SPECS.items():
        name = env_name(spec)
        if spec.env_id not in registry:
            register(id=spec.env_id, entry_point=f"smc_gym.{task}.env:{name}Env",
                     vector_entry_point=f"smc_gym.{task}.vector_env:{name}VectorEnv")
        for kind, module in HYBRIDS:
            hybrid_id = f"smc_gym/{name}{kind}-v0"
            if hybrid_id not in registry:
                where = f"smc_gym.agents.learning.{module}:{kind}"
                register(id=hybrid_id, entry_point=f"{where}Env",
                         vector_entry_point=f"{where}VectorEnv", kwargs={"task": task})

def compile_kernels() -> float:
    """Compile every task's physics and metric kernels, or load them from numba's cache (the
    ``__pycache__`` folders beside the source), and return the seconds it took.

    The kernels are ``@njit(cache=True)``: the first process that runs them compiles them
    (about 12 CPU-s for the three tasks) and writes the cache; later ones load it in a fraction
    of a second. ``make setup`` calls this once, so the workers of a first benchmark do not each
    compile the same code."""
    import time

    import gymnasium as gym

    t0 = time.perf_counter()
    for spec in TASK_SPECS.values():
        env = gym.make(spec.env_id, scenario=spec.default_scenario)
        _, info = env.reset(seed=0)
        rows = {k: [] for k in spec.signals}
        for _ in range(3):
            _, _, _, _, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
            for k in spec.signals:
                rows[k].append(info[k])
        params = env.unwrapped.params
        env.close()
        signals = {k: np.asarray(v, dtype=np.float64) for k, v in rows.items()}
        spec.score(signals, dataclasses.asdict(params), False)
        vec = gym.make_vec(spec.env_id, num_envs=2, scenario=spec.default_scenario)
        vec.reset(seed=0)
        vec.step(np.zeros(vec.action_space.shape, dtype=np.float32))
        vec.close()
    return time.perf_counter() - t0
