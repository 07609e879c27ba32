"""Named scenarios of the contact task.

| scenario | control_dt | force limit F0 | sampled per episode |
|---|---|---|---|
| ``paper`` | 1e-4 s | none | nothing (Sec. 3.2 exactly) |
| ``paper-limit40`` | 1e-4 s | 40 N | nothing |
| ``paper-limit12`` | 1e-4 s | 12 N | nothing |
| ``nominal`` | 1e-3 s | none | nothing (paper plant at the RL rate) |
| ``nominal-limit12`` | 1e-3 s | 12 N | nothing |
| ``randomized`` | 1e-3 s | see table | training distribution, :data:`RANDOMIZED` |
| ``randomized-delay`` | 1e-3 s | see table | ``randomized`` plus 0-2 steps of measurement delay |
| ``heldout`` | 1e-3 s | see table | wider ranges plus delay and other references, :data:`HELDOUT` |

``smc-gym list --ranges`` prints the range table of ``randomized`` and ``heldout`` (the README
keeps a copy); ``smc_gym.scenarios.range_table`` builds it.
"""

from __future__ import annotations

import numpy as np

from smc_gym.contact.params import ContactParams
from smc_gym.scenarios import Choice, LogUniform, Scenario, ScenarioRegistry, Uniform

TASK = "contact"
SCENARIOS: ScenarioRegistry[ContactParams] = ScenarioRegistry(TASK)
_DEFAULTS = ContactParams()
_PAPER_TIME = {"control_dt": 1e-4, "sim_dt": 1e-5}

for _name, _limit in (("paper", 0.0), ("paper-limit40", 40.0), ("paper-limit12", 12.0)):
    SCENARIOS.add(Scenario(
        name=_name, task=TASK, defaults=_DEFAULTS,
        description=("paper Sec. 3.2 plant and sample time T = 1e-4 s, "
                     + (f"force limit F0 = {_limit:g} N" if _limit else "no force limit")),
        fixed={**_PAPER_TIME, "force_limit": _limit}))

SCENARIOS.add(Scenario(
    name="nominal", task=TASK, defaults=_DEFAULTS,
    description="paper plant at the RL control rate (control_dt = 1e-3 s), no force limit"))
SCENARIOS.add(Scenario(
    name="nominal-limit12", task=TASK, defaults=_DEFAULTS,
    description="paper plant at control_dt = 1e-3 s, force limit F0 = 12 N",
    fixed={"force_limit": 12.0}))

#: Training distribution: the paper plant with per-episode parameter spread and sensor noise.
RANDOMIZED = {
    "mass_scale": Uniform(0.8, 1.2),
    "gain_scale": Uniform(0.8, 1.2),
    "dis_amp": Uniform(10.0, 20.0),
    "env_stiffness": LogUniform(500.0, 2000.0),
    "env_damping": Uniform(2.0, 10.0),
    "obs_phase": Uniform(0.0, 2 * np.pi),
    "ref_phase": Uniform(0.0, 2 * np.pi),
    "force_limit": Choice((0.0, 12.0, 20.0, 30.0, 40.0)),
    "noise_x": Uniform(0.0, 2e-5),
    "noise_v": Uniform(0.0, 2e-3),
    "noise_f": Uniform(0.0, 0.5),
}
SCENARIOS.add(Scenario(
    name="randomized", task=TASK, defaults=_DEFAULTS, ranges=RANDOMIZED,
    description="training distribution: sampled mass/gain scale, disturbance, obstacle "
                "stiffness and phase, reference phase, force limit, sensor noise"))

SCENARIOS.add(Scenario(
    name="randomized-delay", task=TASK, defaults=_DEFAULTS,
    ranges={**RANDOMIZED, "delay_steps": Choice((0, 1, 2))},
    description="training distribution plus 0-2 steps of measurement delay (the effect the "
                "SMC handles worst), for learners and for re-tuning the SMC alike"))

#: Held-out distribution: wider ranges and effects absent from ``randomized``.
HELDOUT = {
    "mass_scale": Uniform(0.6, 1.4),
    "gain_scale": Uniform(0.7, 1.3),
    "dis_amp": Uniform(5.0, 25.0),
    "env_stiffness": LogUniform(300.0, 5000.0),
    "env_damping": Uniform(1.0, 20.0),
    "obs_x0": Uniform(0.12, 0.18),
    "obs_phase": Uniform(0.0, 2 * np.pi),
    "ref_phase": Uniform(0.0, 2 * np.pi),
    "ref_shape": Choice(("sine", "multisine", "square")),
    "ref_freq": Uniform(0.7 * 2 * np.pi, 1.3 * 2 * np.pi),
    "force_limit": Choice((0.0, 8.0, 12.0, 25.0, 40.0, 50.0)),
    "noise_x": Uniform(0.0, 4e-5),
    "noise_v": Uniform(0.0, 4e-3),
    "noise_f": Uniform(0.0, 1.0),
    "delay_steps": Choice((0, 1, 2)),
}
SCENARIOS.add(Scenario(
    name="heldout", task=TASK, defaults=_DEFAULTS, ranges=HELDOUT,
    description="evaluation only: wider ranges, measurement delay (0-2 steps), "
                "multisine/square references, more noise"))
