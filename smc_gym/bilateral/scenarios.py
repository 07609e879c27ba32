"""Named scenarios of the bilateral task.

| scenario | wall | sampled per episode |
|---|---|---|
| ``free`` | none | nothing (free motion: the operator moves in and out) |
| ``sponge`` | k_e = 1e3 N/m, b_e = 10 N s/m | nothing (Sec. 3.4 soft environment) |
| ``steel`` | k_e = 1e6 N/m, b_e = 50 N s/m | nothing (Sec. 3.4 hard environment) |
| ``randomized`` | see table | training distribution, :data:`RANDOMIZED` |
| ``heldout`` | see table | wider ranges, delay, other operator motions, :data:`HELDOUT` |

All at control_dt = 1 ms (the bench's control output), default sensing (encoder quantisation,
0.05 N force noise), no delay, alpha = beta = 1 unless sampled.
``python -m smc_gym.bilateral.scenarios`` prints the range table (the README keeps a copy).
"""

from __future__ import annotations

from smc_gym.bilateral.params import BilateralParams
from smc_gym.scenarios import Choice, LogUniform, Scenario, ScenarioRegistry, Uniform

TASK = "bilateral"
SCENARIOS: ScenarioRegistry[BilateralParams] = ScenarioRegistry(TASK)
_DEFAULTS = BilateralParams()

#: Wall presets of Sec. 3.4 ("hard - steel rod, and ... a sponge").
SPONGE = {"wall": True, "k_e": 1e3, "b_e": 10.0}
STEEL = {"wall": True, "k_e": 1e6, "b_e": 50.0}

SCENARIOS.add(Scenario(
    name="free", task=TASK, defaults=_DEFAULTS, fixed={"wall": False},
    description="no environment: the operator moves master and slave in free space"))
SCENARIOS.add(Scenario(
    name="sponge", task=TASK, defaults=_DEFAULTS, fixed=SPONGE,
    description="soft wall (sponge, k_e = 1e3 N/m), Sec. 3.4 bench at 1 ms"))
SCENARIOS.add(Scenario(
    name="steel", task=TASK, defaults=_DEFAULTS, fixed=STEEL,
    description="hard wall (steel rod, k_e = 1e6 N/m), Sec. 3.4 bench at 1 ms"))

#: Training distribution.
RANDOMIZED = {
    "mass_scale_m": Uniform(0.8, 1.2),
    "mass_scale_s": Uniform(0.8, 1.2),
    "fric_c_m": Uniform(0.2, 0.8),
    "fric_c_s": Uniform(0.2, 0.8),
    "m_h": Uniform(0.3, 1.0),
    "b_h": Uniform(10.0, 30.0),
    "k_h": Uniform(300.0, 800.0),
    "op_depth": Uniform(0.01, 0.03),
    "op_move": Uniform(0.6, 1.0),
    "x_w": Uniform(0.03, 0.05),
    "k_e": LogUniform(5e2, 1e6),
    "b_e": Uniform(5.0, 30.0),
    "alpha": Choice((0.5, 1.0, 2.0)),
    "beta": Choice((0.5, 1.0, 2.0)),
    "noise_f": Uniform(0.0, 0.1),
}
SCENARIOS.add(Scenario(
    name="randomized", task=TASK, defaults=_DEFAULTS, fixed={"wall": True}, ranges=RANDOMIZED,
    description="training distribution: sampled masses, friction, operator impedance and "
                "motion, wall position/stiffness, alpha/beta in {0.5, 1, 2}, force noise"))

#: Held-out distribution: wider ranges and effects absent from ``randomized``.
HELDOUT = {
    "mass_scale_m": Uniform(0.6, 1.4),
    "mass_scale_s": Uniform(0.6, 1.4),
    "fric_c_m": Uniform(0.1, 1.5),
    "fric_c_s": Uniform(0.1, 1.5),
    "m_h": Uniform(0.2, 1.5),
    "b_h": Uniform(5.0, 40.0),
    "k_h": Uniform(200.0, 1500.0),
    "op_shape": Choice(("ramp_hold", "tap", "press_sine")),
    "op_depth": Uniform(0.005, 0.04),
    "op_move": Uniform(0.4, 1.2),
    "x_w": Uniform(0.02, 0.06),
    "k_e": LogUniform(2e2, 2e6),
    "b_e": Uniform(1.0, 50.0),
    "alpha": Choice((0.5, 0.75, 1.0, 1.5, 2.0, 3.0)),
    "beta": Choice((0.25, 0.5, 1.0, 2.0, 3.0)),
    "noise_f": Uniform(0.0, 0.2),
    "delay_steps": Choice((0, 1, 2, 5)),
}
SCENARIOS.add(Scenario(
    name="heldout", task=TASK, defaults=_DEFAULTS, fixed={"wall": True}, ranges=HELDOUT,
    description="evaluation only: wider ranges, communication delay 0-5 steps each way, "
                "tap/press_sine operator motions, stiffer walls, more noise"))

