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
    and ``x_ref`` above the load cell's surface ``x_load`` at every control step of the
    episode. In contact with the reference
    inside and no limit, the scored position error is only pressing past the reference
    (:func:`smc_gym.metrics.contact_sample_errors`), so a stack parked on the cell with a
    constant command costs 0."""
    if p.force_limit > 0.0 or not p.load_cell:
        return True
    t = np.arange(int(round(p.time_limit / p.control_dt)) + 1) * p.control_dt
    return bool(p.x_ref(t).min() <= p.x_load)


#: The base parameters of ``randomized`` and ``heldout``: the paper's stack and sensors, a load
#: cell of 10 N/um (the geometric centre of the stiffness range below, and the stiffness at
#: which the cost's scales agree: 1 N of force error is what 0.1 um of position error presses
#: into it) at 30 um, and a 4 s window. What a controller's nominal model holds.
TASK_DEFAULTS = PiezoParams(k_load=10e6, x_load=30e-6, ref_offset=27.5e-6, ref_amp=10e-6,
                            time_limit=WINDOW)

_TWO_PI = 2 * np.pi
#: Training distribution. The reference is four tones (0.1-50 Hz) that swing over most of the
#: stroke (4-50 um): major loops of the hysteresis from the slow tone, nested minor loops from
#: the faster ones, and the load cell placed anywhere in that span, so contact, its force
#: references and the transitions between position and force tracking happen at every level
#: of the stroke. The load cell's stiffness spans strain-gauge cells of this force class.
RANDOMIZED = {
    "hyst_width": Uniform(0.08, 0.16),
    "hyst_small": Uniform(0.012, 0.03),
    "gain_scale": Uniform(0.9, 1.1),
    "stiffness_scale": Uniform(0.8, 1.2),
    "k_load": LogUniform(2e6, 50e6),
    "x_load": Uniform(20e-6, 40e-6),
    "creep": Uniform(0.005, 0.02),
    "ref_offset": Uniform(25e-6, 30e-6),
    "ref_amp": Uniform(6e-6, 16e-6),
    "ref_freq": LogUniform(0.1 * _TWO_PI, 1.0 * _TWO_PI),
    "ref_phase": Uniform(0.0, _TWO_PI),
    "ref_amp2": Uniform(1e-6, 4e-6),
    "ref_freq2": LogUniform(1.0 * _TWO_PI, 5.0 * _TWO_PI),
    "ref_phase2": Uniform(0.0, _TWO_PI),
    "ref_amp3": Uniform(0.2e-6, 1e-6),
    "ref_freq3": LogUniform(5.0 * _TWO_PI, 20.0 * _TWO_PI),
    "ref_phase3": Uniform(0.0, _TWO_PI),
    "ref_amp4": Uniform(0.02e-6, 0.2e-6),
    "ref_freq4": LogUniform(20.0 * _TWO_PI, 50.0 * _TWO_PI),
    "ref_phase4": Uniform(0.0, _TWO_PI),
    "force_limit": Choice((0.0, 5.0, 11.5, 21.5, 40.0)),
    "noise_x": Uniform(0.0, 4e-9),
    "noise_f": Uniform(0.0, 0.01),
}
SCENARIOS.add(Scenario(
    name="randomized", task=TASK, defaults=TASK_DEFAULTS, ranges=RANDOMIZED,
    fixed={"time_limit": WINDOW}, has_work=has_work,
    description="training distribution: four-tone references (0.1-50 Hz) over most of the "
                "stroke, the load cell anywhere in it with the stiffness of a strain-gauge "
                "cell, force references 0-40 N; sampled hysteresis (major loop, small signal), "
                "gain, stack stiffness, creep, sensor noise; 4 s windows at 1 kHz"))

#: Held-out distribution: wider ranges and effects absent from ``randomized`` (faster creep,
#: amplifier bandwidth, measurement delay, other force references).
HELDOUT = {
    # to 0.18: above it a small-signal width of 0.012 needs negative play weights (Rayleigh's
    # law alone is wider in the small loop; params.pi_operator)
    "hyst_width": Uniform(0.04, 0.18),
    "hyst_small": Uniform(0.012, 0.045),
    "gain_scale": Uniform(0.8, 1.25),
    "stiffness_scale": Uniform(0.6, 1.5),
    "k_load": LogUniform(1e6, 100e6),
    "x_load": Uniform(15e-6, 45e-6),
    "creep": Uniform(0.0, 0.03),
    "creep_tau": LogUniform(0.03, 0.3),
    "amp_bw": Uniform(1000.0, 3000.0),
    "ref_offset": Uniform(24e-6, 30e-6),
    "ref_amp": Uniform(4e-6, 16e-6),
    "ref_freq": LogUniform(0.05 * _TWO_PI, 2.0 * _TWO_PI),
    "ref_phase": Uniform(0.0, _TWO_PI),
    "ref_amp2": Uniform(0.5e-6, 4.5e-6),
    "ref_freq2": LogUniform(0.5 * _TWO_PI, 8.0 * _TWO_PI),
    "ref_phase2": Uniform(0.0, _TWO_PI),
    "ref_amp3": Uniform(0.1e-6, 1.2e-6),
    "ref_freq3": LogUniform(4.0 * _TWO_PI, 30.0 * _TWO_PI),
    "ref_phase3": Uniform(0.0, _TWO_PI),
    "ref_amp4": Uniform(0.0, 0.25e-6),
    "ref_freq4": LogUniform(15.0 * _TWO_PI, 60.0 * _TWO_PI),
    "ref_phase4": Uniform(0.0, _TWO_PI),
    "force_limit": Choice((0.0, 3.0, 8.0, 11.5, 21.5, 30.0, 60.0)),
    "noise_x": Uniform(0.0, 8e-9),
    "noise_f": Uniform(0.0, 0.02),
    "delay_steps": Choice((0, 1, 2)),
}
SCENARIOS.add(Scenario(
    name="heldout", task=TASK, defaults=TASK_DEFAULTS, ranges=HELDOUT,
    fixed={"time_limit": WINDOW}, has_work=has_work,
    description="evaluation only: wider hysteresis, gain, stiffness, load-cell and reference "
                "ranges, other force references, faster creep, amplifier bandwidths, "
                "measurement delay (0-2 steps), more noise"))
