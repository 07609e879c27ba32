"""Parameters of the contact task (paper Sec. 3.2, eq. 10).

Every constant of the paper's example is a field of :class:`ContactParams`, with its unit and
the place in the paper it comes from. A scenario (``smc_gym.contact.scenarios``) is a set of
field values plus sampling ranges for some fields; any field can be overridden by keyword to
``gym.make`` or by ``--set env.<field>=...`` on the CLI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smc_gym.config import ConfigError
from smc_gym.params_base import (
    EpisodeTiming,
    check_fields,
    pfield,
    validate_timing,
)

#: Reference shapes accepted by ``ContactParams.ref_shape``.
REF_SHAPES = ("sine", "multisine", "square")


@dataclass(frozen=True)
class ContactParams(EpisodeTiming):
    """All parameters of one contact-task episode (SI units).

    The friction of Sec. 3.2 is printed garbled ("F_r = (11.25 + 3.75 e^{-5|v|} F_0) sign(v)",
    with a stick condition ``|v| < 1e-10 & |K_t u - F_dis - 0.5 v| < 15``). Our reading, used by
    the physics kernel:

    * stick: while the mass is at rest and the magnitude of the net applied force
      ``K_t u - F_dis - f_env`` is below the breakaway level ``fric_static = 15 N``, friction
      cancels it and the mass stays at rest (Karnopp model);
    * slip: friction is the Stribeck curve ``(F_c + (F_s - F_c) exp(-|v| / v_s)) sign(v)`` plus
      viscous friction ``b v``, with ``F_c = 11.25 N``, ``F_s - F_c = 3.75 N``, ``1/v_s = 5 s/m``
      and ``b = 0.5 N s/m``. The stray ``F_0`` in the printed formula is read as a typesetting
      error: multiplying by the force-limit amplitude would make friction depend on the force
      reference, which is a controller setting, and would give 0 N friction in the scenario
      without a force limit while the stick level stays 15 N.

    The contact force includes the obstacle in the stick test because it is applied to the mass
    like any other force (the paper's example writes the model before the obstacle is added).
    """

    # --- time -----------------------------------------------------------------------------
    control_dt: float = pfield(1e-3, "s", "control interval (one env step); the paper uses 1e-4",
                               "Sec. 3.2: T = 0.0001 s", lo=1e-5, hi=0.1)
    sim_dt: float = pfield(1e-4, "s", "physics substep; control_dt must be a multiple of it",
                           lo=1e-7, hi=1e-2)
    time_limit: float = pfield(2.0, "s", "episode length (truncation)", gt=0, hi=100)

    # --- plant (eq. 10) ---------------------------------------------------------------------
    m0: float = pfield(0.1, "kg", "nominal mass", "Sec. 3.2: m = 0.1(1 + 0.25 cos 64.28t)",
                       lo=1e-3, hi=100)
    m_var_amp: float = pfield(0.25, "1", "relative amplitude of the mass variation", "Sec. 3.2",
                              lo=0, lt=1)
    m_var_freq: float = pfield(64.28, "rad/s", "angular frequency of the mass variation",
                               "Sec. 3.2", lo=0, hi=1e4)
    kt0: float = pfield(0.64, "N/unit", "nominal actuator gain K_t",
                        "Sec. 3.2: K_t = 0.64(1 + 0.2 cos 128.28t)", lo=1e-3, hi=1e3)
    kt_var_amp: float = pfield(0.2, "1", "relative amplitude of the gain variation", "Sec. 3.2",
                               lo=0, lt=1)
    kt_var_freq: float = pfield(128.28, "rad/s", "angular frequency of the gain variation",
                                "Sec. 3.2", lo=0, hi=1e4)
    param_variation: bool = pfield(True, "-", "time variation of m and K_t on/off", "Sec. 3.2")
    mass_scale: float = pfield(1.0, "1", "true mass = mass_scale * m(t) (unknown to controllers)",
                               lo=0.1, hi=10)
    gain_scale: float = pfield(1.0, "1", "true gain = gain_scale * K_t(t) (unknown to controllers)",
                               lo=0.1, hi=10)
    u_max: float = pfield(100.0, "unit", "actuator limit |u| <= u_max", "Sec. 3.2: -100 < u < 100",
                          lo=1e-3, hi=1e5)
    x0: float = pfield(0.0, "m", "initial position (inside the workspace, not inside the "
                            "obstacle)", lo=-10, hi=10)
    v0: float = pfield(0.0, "m/s", "initial velocity", lo=-10, hi=10)

    # --- disturbance ----------------------------------------------------------------------
    disturbance: bool = pfield(True, "-", "disturbance F_dis on/off", "Sec. 3.2")
    dis_amp: float = pfield(15.0, "N", "F_dis = dis_amp (1 + cos(dis_w1 t) + sin(dis_w2 t))",
                            "Sec. 3.2: F_dis = 15(1 + cos 4pi t + sin 12pi t)", lo=0, hi=1e4)
    dis_w1: float = pfield(4 * np.pi, "rad/s", "first disturbance frequency", "Sec. 3.2",
                            lo=0, hi=1e4)
    dis_w2: float = pfield(12 * np.pi, "rad/s", "second disturbance frequency", "Sec. 3.2",
                            lo=0, hi=1e4)

    # --- friction (our reading, see class docstring) --------------------------------------
    friction: bool = pfield(True, "-", "stiction/Stribeck/viscous friction on/off", "Sec. 3.2")
    fric_coulomb: float = pfield(11.25, "N", "Coulomb (sliding) friction level F_c", "Sec. 3.2",
                                 lo=0, hi=1e4)
    fric_static: float = pfield(15.0, "N", "breakaway (stiction) level F_s = F_c + 3.75",
                                "Sec. 3.2: |...| < 15, 11.25 + 3.75", lo=0, hi=1e4)
    fric_stribeck: float = pfield(5.0, "s/m", "Stribeck decay rate 1/v_s in exp(-|v|/v_s)",
                                  "Sec. 3.2: e^{-5|v|}", lo=0, hi=1e4)
    fric_viscous: float = pfield(0.5, "N s/m", "viscous friction b", "Sec. 3.2: 0.5 v",
                                 lo=0, hi=1e4)

    # --- moving obstacle --------------------------------------------------------------------
    obstacle: bool = pfield(True, "-", "moving obstacle on/off", "Sec. 3.2")
    obs_x0: float = pfield(0.15, "m", "x_env = obs_x0 (1 + obs_amp sin(obs_freq t + obs_phase))",
                           "Sec. 3.2: x_e = 0.15(1 + 0.3 sin 8pi t)", lo=-10, hi=10)
    obs_amp: float = pfield(0.3, "1", "relative amplitude of the obstacle motion", "Sec. 3.2",
                            lo=0, hi=1)
    obs_freq: float = pfield(8 * np.pi, "rad/s", "angular frequency of the obstacle", "Sec. 3.2",
                              lo=0, hi=1e4)
    obs_phase: float = pfield(0.0, "rad", "phase of the obstacle motion", lo=-10, hi=10)
    env_stiffness: float = pfield(1000.0, "N/m", "contact stiffness",
                                  "Sec. 3.2: F_e = 1000(x - x_e) + 5(v - v_e)", lo=0, hi=1e7)
    env_damping: float = pfield(5.0, "N s/m", "contact damping", "Sec. 3.2", lo=0, hi=1e4)

    # --- references -------------------------------------------------------------------------
    ref_shape: str = pfield("sine", "-", f"position reference shape, one of {REF_SHAPES}",
                            choices=REF_SHAPES)
    ref_amp: float = pfield(0.35, "m", "reference amplitude", "Sec. 3.2: x_ref = 0.35 sin 2pi t",
                            lo=0, hi=10)
    ref_freq: float = pfield(2 * np.pi, "rad/s", "reference angular frequency", "Sec. 3.2",
                              lo=0, hi=1e3)
    ref_phase: float = pfield(0.0, "rad", "reference phase", lo=-10, hi=10)
    force_limit: float = pfield(0.0, "N", "F0 of f_ref = F0 (1 + fref_amp sin(fref_freq t)); "
                                "0 means no force limit", "Sec. 3.2: F0 = 40, 12", lo=0, hi=1e4)
    fref_amp: float = pfield(0.25, "1", "relative amplitude of the force limit", "Sec. 3.2",
                             lo=0, lt=1)
    fref_freq: float = pfield(10 * np.pi, "rad/s", "angular frequency of the force limit",
                              "Sec. 3.2: F_ref = F0(1 + 0.25 sin 10pi t)", lo=0, hi=1e4)

    # --- sensing ----------------------------------------------------------------------------
    noise_x: float = pfield(0.0, "m", "std of the position measurement noise", lo=0, hi=1)
    noise_v: float = pfield(0.0, "m/s", "std of the velocity measurement noise", lo=0, hi=10)
    noise_f: float = pfield(0.0, "N", "std of the contact-force measurement noise",
                           lo=0, hi=1e3)
    delay_steps: int = pfield(0, "steps", "measurement delay in control steps",
                              lo=0, hi=1000)

    # --- episode end ------------------------------------------------------------------------
    x_limit: float = pfield(2.0, "m", "workspace |x| <= x_limit; leaving it is a failure",
                            lo=1e-3, hi=10)

    # --- reward -----------------------------------------------------------------------------
    w_track: float = pfield(1.0, "1", "weight of H(e_pos/track_scale), e_pos the scored position "
                            "error of smc_gym.metrics.contact_sample_errors", lo=0, hi=1e6)
    track_scale: float = pfield(0.01, "m", "position error that costs w_track per step",
                                lo=1e-6, hi=1e3)
    w_force: float = pfield(1.0, "1", "weight of H((exceed + deficit)/force_scale), the scored "
                            "force-limit exceedance and deficit of contact_sample_errors",
                            lo=0, hi=1e6)
    force_scale: float = pfield(10.0, "N", "force error that costs w_force per step",
                                lo=1e-3, hi=1e6)
    w_rate: float = pfield(0.01, "1", "weight of (a_k - a_{k-1})^2, a the action in [-1, 1]",
                           lo=0, hi=1e6)
    step_cost_max: float = pfield(100.0, "1", "bound of the per-step cost: reward = -min(cost, "
                                  "step_cost_max); a failure step costs step_cost_max "
                                  "(2 max_steps - k + 1)", gt=0, hi=1e6)

    def __post_init__(self) -> None:
        validate_params(self)



def validate_params(p: ContactParams) -> None:
    """Raise ``ConfigError`` (one line) for a parameter set outside the accepted ranges or
    physically meaningless."""
    check_fields(p)  # every field in its range (m_var_amp etc. < 1 keep m, K_t, f_ref > 0)
    validate_timing(p)
    if p.fric_static < p.fric_coulomb:
        raise ConfigError(f"fric_static must be >= fric_coulomb, got {p.fric_static:g} N < "
                          f"{p.fric_coulomb:g} N")
    if abs(p.x0) > p.x_limit:
        raise ConfigError(f"start state x0 = {p.x0:g} m is outside the workspace |x| <= "
                          f"x_limit = {p.x_limit:g} m")
    if p.obstacle:
        x_env0 = p.obs_x0 * (1.0 + p.obs_amp * math.sin(p.obs_phase))
        if p.x0 > x_env0:
            raise ConfigError(f"start state x0 = {p.x0:g} m is inside the obstacle, whose "
                              f"surface is at x_env(0) = {x_env0:g} m; start at x0 <= "
                              f"{x_env0:g} m or set obstacle=false")


@dataclass(frozen=True)
class ContactNominal:
    """What a controller may know besides the observation: the nominal model.

    These are the paper's nominal values (no ``mass_scale``/``gain_scale``, no time
    variation), the actuator limit and the sample time.
    """

    m0: float
    kt0: float
    u_max: float
    control_dt: float

    @classmethod
    def from_params(cls, p: ContactParams) -> ContactNominal:
        return cls(m0=p.m0, kt0=p.kt0, u_max=p.u_max, control_dt=p.control_dt)
