"""Named scenarios of the piezo task.

| scenario | control_dt | episode | force reference | sampled per episode |
|---|---|---|---|---|
| ``paper`` | 1e-4 s | one period (12.566 s) | 11.5 N | nothing (Fig. 5's setting) |
| ``paper-limit21.5`` | 1e-4 s | one period | 21.5 N | nothing |
| ``nominal`` | 1e-3 s | one period | 11.5 N | nothing (the paper's plant at the RL rate) |
| ``nominal-limit21.5`` | 1e-3 s | one period | 21.5 N | nothing |
| ``randomized`` | 1e-3 s | 4 s window | see table | training distribution, :data:`RANDOMIZED` |
| ``heldout`` | 1e-3 s | 4 s window | see table | wider ranges and other effects, :data:`HELDOUT` |

The paper's reference ``x_r = 20 + cos(0.5 t)`` um has a 12.6 s period. The paper scenarios run
one whole period at the paper's sample time T = 1e-4 s (125 660 steps). With the load cell at
19.5 um the stack starts near the reference's maximum in force tracking, leaves it after 2-3 s,
runs free through the minimum and returns to force tracking after about 10 s: both of Fig. 5's
transitions in every episode. The training and held-out
distributions keep the paper's plant, reference and 1 kHz control, but episodes are 4 s windows
(4000 steps, about twice the contact task's) starting at a random phase of the reference, so
an RL budget buys many plants rather than a few long episodes, and every part of the cycle is
seen across episodes. They are not time-scaled: the reference is the paper's.

An episode with no force reference whose position reference stays inside the load cell for the
whole window has nothing to do: any command that parks the stack on the cell scores a cost of
exactly 0. ``randomized`` and ``heldout`` draw such an episode again (:func:`has_work`).

``smc-gym list --ranges`` prints the range table (``smc_gym.scenarios.range_table``).
"""

from __future__ import annotations

import numpy as np

from smc_gym.piezo.params import PiezoParams
from smc_gym.scenarios import Choice, LogUniform, Scenario, ScenarioRegistry, Uniform

TASK = "piezo"
SCENARIOS: ScenarioRegistry[PiezoParams] = ScenarioRegistry(TASK)
_DEFAULTS = PiezoParams()
_PAPER_TIME = {"control_dt": 1e-4, "sim_dt": 1e-5}
#: The two force references of Fig. 5 [N].
PAPER_FORCES = (11.5, 21.5)
#: Window of the randomized and held-out episodes [s].
WINDOW = 4.0

for _name, _force in (("paper", 11.5), ("paper-limit21.5", 21.5)):
    SCENARIOS.add(Scenario(
        name=_name, task=TASK, defaults=_DEFAULTS,
        description=f"paper Sec. 3.2 / Fig. 5: x_r = 20 + cos(0.5 t) um, force reference "
                    f"{_force:g} N, T = 1e-4 s, one period",
        fixed={**_PAPER_TIME, "force_limit": _force}))

for _name, _force in (("nominal", 11.5), ("nominal-limit21.5", 21.5)):
    SCENARIOS.add(Scenario(
        name=_name, task=TASK, defaults=_DEFAULTS,
        description=f"the paper's plant and reference at the RL control rate (control_dt = "
                    f"1e-3 s), force reference {_force:g} N, one period",
        fixed={"force_limit": _force}))

def has_work(p: PiezoParams) -> bool:
    """False when the episode leaves nothing to do: no force reference (``force_limit`` 0)
    and ``x_ref = ref_offset + ref_amp cos(ref_freq t + ref_phase)`` above the load cell's
    surface ``x_load`` for all of ``0 <= t <= time_limit``. In contact with the reference
    inside and no limit, the scored position error is only pressing past the reference
    (:func:`smc_gym.metrics.contact_sample_errors`), so a stack parked on the cell with a
    constant command costs 0."""
    if p.force_limit > 0.0 or not p.load_cell:
        return True
    # the lowest x_ref over the window: -1 of the cosine if its phase passes an odd multiple
    # of pi, else the lower end
    th0 = p.ref_phase
    th1 = p.ref_phase + p.ref_freq * p.time_limit
    k = np.ceil((th0 - np.pi) / (2 * np.pi))
    low_cos = -1.0 if np.pi + 2 * np.pi * k <= th1 else min(np.cos(th0), np.cos(th1))
    return bool(p.ref_offset + p.ref_amp * low_cos <= p.x_load)


#: Training distribution: hysteresis shape and width, gain, stiffness, load-cell position and
#: stiffness, creep, the phase of the reference in a 4 s window, force reference, sensor noise.
RANDOMIZED = {
    "hyst_width": Uniform(0.08, 0.16),
    "hyst_shape": Uniform(-1.5, 1.0),
    "gain_scale": Uniform(0.9, 1.1),
    "stiffness_scale": Uniform(0.8, 1.2),
    "k_load": LogUniform(10e6, 40e6),
    "x_load": Uniform(19.0e-6, 20.5e-6),
    "creep": Uniform(0.01, 0.03),
    "ref_phase": Uniform(0.0, 2 * np.pi),
    "force_limit": Choice((0.0, 11.5, 15.0, 21.5)),
    "noise_x": Uniform(0.0, 4e-9),
    "noise_f": Uniform(0.0, 0.01),
}
SCENARIOS.add(Scenario(
    name="randomized", task=TASK, defaults=_DEFAULTS, ranges=RANDOMIZED,
    fixed={"time_limit": WINDOW}, has_work=has_work,
    description="training distribution: sampled hysteresis width/shape, gain, stack and "
                "load-cell stiffness, load-cell position, creep, reference phase, force "
                "reference, sensor noise; 4 s windows at 1 kHz"))

#: Held-out distribution: wider ranges and effects absent from ``randomized`` (other reference
#: frequencies, slower creep, amplifier bandwidth, measurement delay).
HELDOUT = {
    "hyst_width": Uniform(0.04, 0.2),
    "hyst_shape": Uniform(-3.0, 1.5),
    "gain_scale": Uniform(0.8, 1.25),
    "stiffness_scale": Uniform(0.6, 1.5),
    "k_load": LogUniform(5e6, 80e6),
    "x_load": Uniform(18.6e-6, 20.8e-6),
    "creep": Uniform(0.0, 0.06),
    "creep_tau": LogUniform(0.3, 3.0),
    "amp_bw": Uniform(1000.0, 3000.0),
    "ref_phase": Uniform(0.0, 2 * np.pi),
    "ref_freq": Uniform(0.3, 2.0),
    "force_limit": Choice((0.0, 8.0, 11.5, 21.5, 30.0)),
    "noise_x": Uniform(0.0, 8e-9),
    "noise_f": Uniform(0.0, 0.02),
    "delay_steps": Choice((0, 1, 2)),
}
SCENARIOS.add(Scenario(
    name="heldout", task=TASK, defaults=_DEFAULTS, ranges=HELDOUT,
    fixed={"time_limit": WINDOW}, has_work=has_work,
    description="evaluation only: wider hysteresis, gain, stiffness and load-cell ranges, "
                "other reference frequencies, creep time constants and amplifier bandwidths, "
                "measurement delay (0-2 steps), more noise"))
