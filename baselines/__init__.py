"""Analytic controllers behind one protocol (:class:`smc_gym.baselines.protocol.Controller`).

``make_controller(task, name, nominal, num_envs, **overrides)`` builds one; ``CONTROLLERS``
lists them with a one-line description. Overrides are validated like every other config key.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from smc_gym.baselines import bilateral as _bilateral
from smc_gym.baselines import contact as _contact
from smc_gym.baselines import piezo as _piezo
from smc_gym.baselines.protocol import Controller, Schedulable
from smc_gym.config import ConfigError, replace_fields


@dataclass(frozen=True)
class ControllerSpec:
    cls: type
    params: Any
    description: str


CONTROLLERS: dict[str, dict[str, ControllerSpec]] = {
    "contact": {
        "smc": ControllerSpec(_contact.ContactSMC, _contact.TUNED,
                              "discrete-time SMC with force-limit loop, tuned (docs/tuning.md)"),
        "smc-delay": ControllerSpec(_contact.ContactSMC, _contact.DELAY,
                                    "the tuned SMC re-tuned for measurement delay "
                                    "(randomized-delay, docs/tuning.md)"),
        "smc-paper": ControllerSpec(_contact.ContactSMC, _contact.PAPER,
                                    "discrete-time SMC with the constants of Sec. 3.2"),
        "relay": ControllerSpec(_contact.ContactRelay, _contact.RelayParams(),
                                "relay SMC u = U sign(sigma) (chattering reference)"),
        "pd": ControllerSpec(_contact.ContactPD, _contact.PDParams(), "PD position control"),
        "zero": ControllerSpec(_contact.ContactZero, _contact.ZeroParams(), "u = 0"),
    },
    "bilateral": {
        "smc": ControllerSpec(_bilateral.BilateralSMC, _bilateral.TUNED,
                              "bilateral SMC of eqs. 16-18, discrete eq. 6, tuned "
                              "(docs/tuning_bilateral.md)"),
        "smc-sponge": ControllerSpec(
            _bilateral.BilateralSMC, _bilateral.SPONGE,
            "the SMC re-tuned for the soft wall only (sponge; chatters on steel)"),
        "smc-deadbeat": ControllerSpec(
            _bilateral.BilateralSMC, _bilateral.DEADBEAT,
            "untuned SMC: full one-step gain of eq. 6 (chatters on steel)"),
        "dob": ControllerSpec(_bilateral.BilateralDOB, _bilateral.DOBParams(),
                              "acceleration-based bilateral control with disturbance observers"),
        "force-reflect": ControllerSpec(
            _bilateral.BilateralForceReflect, _bilateral.ForceReflectParams(),
            "position-force teleoperation: slave PD, master reflects f_e"),
        "zero": ControllerSpec(_bilateral.BilateralZero, _bilateral.ZeroParams(),
                               "f_m = f_s = 0"),
    },
    "piezo": {
        "smc": ControllerSpec(_piezo.PiezoSMC, _piezo.REFERENCE,
                              "the paper's SMC with force loop at 0.3 of eq. 6's one-step "
                              "gain (baselines/piezo.py)"),
        "smc-paper": ControllerSpec(_piezo.PiezoSMC, _piezo.PAPER,
                                    "discrete-time SMC with the constants of Sec. 3.2's PZT "
                                    "experiment, eq. 6's one-step gain"),
        "pi-pid": ControllerSpec(_piezo.PiezoInvPID, _piezo.InvPIDParams(),
                                 "inverse-hysteresis feed-forward (nominal PI operator) plus "
                                 "PID with a force-limit loop"),
        "smc-invhyst": ControllerSpec(_piezo.PiezoInvSMC, _piezo.INVHYST,
                                      "the reference SMC behind the nominal inverse "
                                      "hysteresis (V_cmd = H^-1[w_0 + u]), lam 0.2"),
        "zero": ControllerSpec(_piezo.PiezoZero, _contact.ZeroParams(),
                               "action 0: amplifier at mid-range, open loop"),
    },
}


def make_controller(task: str, name: str, nominal: Any, num_envs: int = 1,
                    **overrides: Any) -> Controller:
    if task not in CONTROLLERS:
        raise ConfigError(f"unknown task {task!r}; accepted: {', '.join(CONTROLLERS)}")
    table = CONTROLLERS[task]
    if name not in table:
        raise ConfigError(f"unknown {task} controller {name!r}; accepted: {', '.join(table)}")
    spec = table[name]
    params = replace_fields(spec.params, overrides, what=f"{name} controller field")
    return spec.cls(nominal=nominal, num_envs=num_envs, params=params)


def compile_kernels() -> float:
    """Compile the controllers' ``@njit(cache=True)`` laws (the SMCs), or load them from
    numba's cache, and return the seconds it took: one step of every controller on every task,
    as :func:`smc_gym.tasks.compile_kernels` does for the physics (``make setup`` runs both)."""
    import time

    import gymnasium as gym

    from smc_gym.tasks import TASK_SPECS

    t0 = time.perf_counter()
    for task, table in CONTROLLERS.items():
        env = gym.make(TASK_SPECS[task].env_id, scenario=TASK_SPECS[task].default_scenario)
        obs, _ = env.reset(seed=0)
        for name in table:
            ctrl = make_controller(task, name, env.unwrapped.nominal, 1)
            ctrl.reset()
            ctrl.act(obs[None, :])
        env.close()
    return time.perf_counter() - t0


__all__ = ["CONTROLLERS", "Controller", "ControllerSpec", "Schedulable", "compile_kernels",
           "make_controller"]
