"""A controller written against the batched protocol alone (numpy, no torch), used as
``pid_policy:make --task contact``: a PID on the tracking error with an integral state per env.

    cd examples && smc-gym evaluate pid_policy:make --task contact --episodes 100

``make(nominal, num_envs)`` gets the task's nominal model (the parameters a controller may
know) and returns an object with ``act(obs) -> (num_envs, 1)`` actions in [-1, 1],
``reset(mask=None)`` (here: clear the integral of the envs in ``mask``) and, optionally,
``diagnostics()``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from smc_gym.contact import decode_observation


class PID:
    #: gains on the SI errors, in actuator units (N) per m, m/s and m s
    KP, KD, KI = 6000.0, 60.0, 20000.0

    def __init__(self, nominal: Any, num_envs: int) -> None:
        self.u_max, self.dt = float(nominal.u_max), float(nominal.control_dt)
        self.num_envs = num_envs
        self.integral = np.zeros(num_envs)

    def reset(self, mask: np.ndarray | None = None) -> None:
        if mask is None:
            self.integral[:] = 0.0
        else:
            self.integral[mask] = 0.0

    def act(self, obs: np.ndarray) -> np.ndarray:
        s = decode_observation(obs)
        e_x, e_v = s["x_ref"] - s["x"], s["v_ref"] - s["v"]
        self.integral += e_x * self.dt
        u = self.KP * e_x + self.KD * e_v + self.KI * self.integral
        return np.clip(u / self.u_max, -1.0, 1.0)[:, None]

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {"pid_integral": self.integral.copy()}


def make(nominal: Any, num_envs: int) -> PID:
    return PID(nominal, num_envs)
