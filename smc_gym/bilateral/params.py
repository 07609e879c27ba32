"""Parameters of the bilateral task (paper Sec. 3.4, eqs. 16-18), SI units.

Units: **linear**. The paper's bench (Sec. 3.4) is two rotary brushless motors; we map each to
a linear axis through a capstan of radius ``PULLEY_RADIUS`` = 10 mm (our choice: the paper
gives no transmission). With it the rotor inertia J = 831 g cm^2 becomes a moving mass
m = J / r^2 = 0.831 kg, the torque K_T i_max = 85 mNm/A * 10 A (continuous current of the DES
70/10 amplifier) becomes f_max = 85 N, and the 10 000 ppr encoder read in quadrature
(40 000 counts/rev) gives a position resolution of 2 pi r / 40 000 = 1.571e-6 m.

Every field of :class:`BilateralParams` carries its unit, meaning and source. A scenario
(``smc_gym.bilateral.scenarios``) fixes or samples some fields; any field can be overridden by
keyword to ``gym.make`` or by ``--set env.<field>=...``.

Sign convention (fixed for the whole task)
------------------------------------------
* Positions x_m, x_s increase towards the wall, which sits on the slave side at x = x_w.
* ``f_h`` is the force the operator applies to the master handle, positive in +x.
* ``f_e`` is the force the slave applies to the environment, positive when pushing into the
  wall (f_e >= 0, the wall never pulls).
* Ideal (transparent) response: ``x_m = alpha x_s`` and ``f_h = beta f_e``.

In the paper's notation (S_i: m_i x_i'' + n_i = f_i - g_iext) g_sext = f_e and g_mext = -f_h,
so the paper's "forces equal with opposite signs", g_mext + beta g_sext = 0, is f_h = beta f_e.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smc_gym.config import ConfigError
from smc_gym.params_base import (
    EpisodeTiming,
    check_fields,
    pfield,
    validate_timing,
)

#: Capstan radius of the linear mapping of the rotary bench [m] (our choice, see module doc).
PULLEY_RADIUS = 0.01
#: Rotor inertia of the bench motors [kg m^2] (Sec. 3.4: J = 831 g cm^2).
ROTOR_INERTIA = 831e-7
#: Torque constant [N m/A] (Sec. 3.4: K_T = 85 mNm/A).
TORQUE_CONSTANT = 0.085
#: Continuous current of the Maxon DES 70/10 amplifier [A] (Sec. 3.4 names the amplifier).
AMP_CURRENT = 10.0
#: Encoder pulses per revolution (Sec. 3.4: 10 000 ppr), read in quadrature (x4).
ENCODER_PPR = 10_000

_MASS = ROTOR_INERTIA / PULLEY_RADIUS**2                  # 0.831 kg
_F_MAX = TORQUE_CONSTANT * AMP_CURRENT / PULLEY_RADIUS     # 85 N
_ENC_RES = 2 * np.pi * PULLEY_RADIUS / (4 * ENCODER_PPR)  # 1.571e-6 m

#: Operator motion shapes accepted by ``BilateralParams.op_shape``.
OP_SHAPES = ("ramp_hold", "tap", "press_sine")


@dataclass(frozen=True)
class BilateralParams(EpisodeTiming):
    """All parameters of one bilateral-task episode (SI units, linear axis; see module doc).

    Operator model (issue 3; the paper gives no values): the hand is an impedance m_h, b_h, k_h
    pulled along an intended motion x_d(t)::

        f_h = k_h (x_d - x_m) + b_h (x_d' - x_m') - m_h x_m''

    Defaults m_h = 0.5 kg, b_h = 20 N s/m, k_h = 500 N/m lie inside the ranges commonly measured
    for a relaxed-to-firm grasp of a haptic handle (hand/arm mass 0.3-2 kg, damping 5-40 N s/m,
    stiffness 100-1500 N/m); ``randomized`` and ``heldout`` sample around them.

    Intended motion x_d (master coordinates): it starts at 0 and aims ``op_depth`` beyond the
    wall as seen from the master, x_hold = alpha x_w + op_depth, so the operator presses with
    about k_h op_depth once the slave is stopped. Shapes (``op_shape``):

    * ``ramp_hold``: rest until ``op_start``; approach: smoothstep to the wall as seen from the
      master, alpha x_w, in ``op_move`` (arriving with zero intended speed, as a careful
      operator does); press: smoothstep to x_hold in ``op_press``; hold for ``op_hold``;
      release (press reversed) and withdraw (approach reversed) to 0; rest. (Move in, hold,
      withdraw.)
    * ``tap``: raised-cosine taps x_hold (1 - cos(2 pi (t - op_start) / op_period)) / 2;
    * ``press_sine``: ``ramp_hold`` with ``op_sine_amp`` sin(op_sine_freq t) added while
      holding (a pressing hand that modulates its force).

    ``tap`` runs into the wall at speed, so its contact starts with an impact that no 1 ms
    controller can reflect to the operator; it is a ``heldout`` shape.

    Environment: a wall at x_w on the slave side, f_e = max(0, k_e (x_s - x_w) + b_e x_s')
    while x_s > x_w (a unilateral spring-damper). Presets: ``sponge`` k_e = 1e3 N/m,
    b_e = 10 N s/m; ``steel`` k_e = 1e6 N/m, b_e = 50 N s/m (stiff enough that the untuned
    eq.-6 SMC, ``smc-deadbeat``, chatters against it at control_dt = 1 ms while it is fine on
    the sponge; tested).

    Friction on each motor: Karnopp stick/slip with Coulomb level ``fric_c_*``, breakaway
    ``fric_breakaway`` times that and viscous ``fric_b_*`` (values typical of a 400 W
    brushless motor with bearings, a few mN m at the shaft; not given in the paper).
    """

    # --- time -----------------------------------------------------------------------------
    control_dt: float = pfield(1e-3, "s", "control interval (one env step)",
                               "Sec. 3.4: 1 msec control output sampling", lo=1e-5, hi=0.1)
    sim_dt: float = pfield(1e-5, "s", "physics substep; control_dt must be a multiple of it",
                           lo=1e-7, hi=1e-2)
    time_limit: float = pfield(3.6, "s", "episode length (truncation)", gt=0, hi=100)

    # --- master and slave plants -------------------------------------------------------------
    m_m0: float = pfield(_MASS, "kg", "nominal master mass J / r^2",
                         "Sec. 3.4: J = 831 g cm^2, r = PULLEY_RADIUS", lo=1e-3, hi=100)
    m_s0: float = pfield(_MASS, "kg", "nominal slave mass J / r^2",
                         "Sec. 3.4: J = 831 g cm^2, r = PULLEY_RADIUS", lo=1e-3, hi=100)
    mass_scale_m: float = pfield(1.0, "1", "true master mass = mass_scale_m m_m0 (unknown to "
                                 "controllers)", lo=0.1, hi=10)
    mass_scale_s: float = pfield(1.0, "1", "true slave mass = mass_scale_s m_s0 (unknown to "
                                 "controllers)", lo=0.1, hi=10)
    f_max_m: float = pfield(_F_MAX, "N", "master actuator limit |f_m| <= f_max_m",
                            "Sec. 3.4: K_T = 85 mNm/A, DES 70/10 (10 A), r = PULLEY_RADIUS",
                            lo=1e-3, hi=1e5)
    f_max_s: float = pfield(_F_MAX, "N", "slave actuator limit |f_s| <= f_max_s", "Sec. 3.4",
                            lo=1e-3, hi=1e5)
    friction: bool = pfield(True, "-", "motor friction on/off")
    fric_c_m: float = pfield(0.4, "N", "master Coulomb friction", lo=0, hi=1e3)
    fric_b_m: float = pfield(0.5, "N s/m", "master viscous friction", lo=0, hi=1e3)
    fric_c_s: float = pfield(0.4, "N", "slave Coulomb friction", lo=0, hi=1e3)
    fric_breakaway: float = pfield(1.25, "1", "breakaway (static) friction = fric_breakaway x "
                                   "Coulomb level, both motors", lo=1, hi=10)
    fric_b_s: float = pfield(0.5, "N s/m", "slave viscous friction", lo=0, hi=1e3)

    # --- operator (see class docstring) -----------------------------------------------------
    m_h: float = pfield(0.5, "kg", "operator hand mass", lo=0, hi=100)
    b_h: float = pfield(20.0, "N s/m", "operator hand damping", lo=0, hi=1e4)
    k_h: float = pfield(500.0, "N/m", "operator hand stiffness", lo=0, hi=1e6)
    op_shape: str = pfield("ramp_hold", "-", f"intended motion shape, one of {OP_SHAPES}",
                            choices=OP_SHAPES)
    op_depth: float = pfield(0.02, "m", "how far beyond the wall (master coordinates) x_d aims",
                             lo=-1, hi=1)
    op_start: float = pfield(0.2, "s", "time the operator starts moving", lo=0, hi=1000)
    op_move: float = pfield(0.8, "s", "duration of the approach and of the withdraw ramps",
                            lo=1e-3, hi=100)
    op_press: float = pfield(0.3, "s", "duration of the press and of the release ramps",
                             lo=1e-3, hi=100)
    op_hold: float = pfield(1.0, "s", "duration of the hold", lo=0, hi=1000)
    op_period: float = pfield(1.0, "s", "period of one tap (op_shape 'tap')", lo=1e-3, hi=100)
    op_sine_amp: float = pfield(0.005, "m", "amplitude of the modulation while holding "
                                "(op_shape 'press_sine')", lo=0, hi=1)
    op_sine_freq: float = pfield(2 * np.pi * 2.0, "rad/s", "angular frequency of that modulation",
                                  lo=0, hi=1e4)

    # --- environment (wall on the slave side) -------------------------------------------------
    wall: bool = pfield(True, "-", "wall on/off (off: free motion)")
    x_w: float = pfield(0.04, "m", "wall position (slave coordinates); the slave starts at 0, "
                        "so x_w >= 0", lo=-10, hi=10)
    k_e: float = pfield(1e3, "N/m", "wall stiffness", "Sec. 3.4: sponge (soft) or steel rod (hard)",
                       lo=0, hi=1e8)
    b_e: float = pfield(10.0, "N s/m", "wall damping", "Sec. 3.4", lo=0, hi=1e5)

    # --- scaling ----------------------------------------------------------------------------
    alpha: float = pfield(1.0, "1", "position scaling: ideal x_m = alpha x_s", "Sec. 3.4, eq. 16",
                           lo=1e-3, hi=100)
    beta: float = pfield(1.0, "1", "force scaling: ideal f_h = beta f_e", "Sec. 3.4, eq. 16",
                          lo=1e-3, hi=100)

    # --- sensing ----------------------------------------------------------------------------
    enc_res: float = pfield(_ENC_RES, "m", "encoder resolution (0: no quantisation)",
                            "Sec. 3.4: 10 000 ppr, quadrature, r = PULLEY_RADIUS", lo=0, hi=1e-2)
    noise_f: float = pfield(0.05, "N", "std of the force-sensor noise (f_h and f_e)",
                           lo=0, hi=100)
    delay_steps: int = pfield(0, "steps", "communication delay master <-> slave, each direction",
                              lo=0, hi=1000)

    # --- episode end ------------------------------------------------------------------------
    x_limit: float = pfield(0.5, "m", "workspace |x_m|, |x_s| <= x_limit; leaving it is a failure",
                            lo=1e-3, hi=10)
    v_limit: float = pfield(5.0, "m/s", "|v_m|, |v_s| <= v_limit; exceeding it is a failure (a "
                            "real bench would trip its over-speed protection)", lo=1e-3, hi=100)

    # --- reward -----------------------------------------------------------------------------
    w_pos: float = pfield(1.0, "1", "weight of H((x_m - alpha x_s) / (pos_tol pos_norm))",
                          lo=0, hi=1e6)
    pos_tol: float = pfield(0.1, "1", "position error, as a share of the commanded travel "
                            "pos_norm, that costs w_pos per step", lo=1e-6, hi=1e3)
    w_force: float = pfield(1.0, "1", "weight of H((f_h - beta f_e) / (force_tol force_norm))",
                            lo=0, hi=1e6)
    force_tol: float = pfield(0.1, "1", "force error, as a share of the nominal operator force "
                              "force_norm, that costs w_force per step", lo=1e-6, hi=1e3)
    w_rate: float = pfield(0.01, "1", "weight of (a_k - a_{k-1})^2 per actuator, a in [-1, 1]",
                           lo=0, hi=1e6)
    w_shared: float = pfield(0.5, "1", "PettingZoo: share of the other agent's transparency term "
                             "in each agent's reward", lo=0, hi=1)
    step_cost_max: float = pfield(100.0, "1", "bound of each per-step cost: reward = -min(cost, "
                                  "step_cost_max); a failure step costs step_cost_max "
                                  "(2 max_steps - k + 1). With the Huber terms 100 is an "
                                  "error of about 50 scales in one term: 30 cm of position "
                                  "or 50 N of force at the nominal normalisers (60% of "
                                  "f_max), a step about as bad as the task allows",
                                  gt=0, hi=1e6)

    def __post_init__(self) -> None:
        validate_params(self)


    @property
    def x_contact(self) -> float:
        """Master position at which the slave reaches the wall in the ideal response [m]."""
        return self.alpha * self.x_w

    @property
    def x_hold(self) -> float:
        """Master position the operator aims at while holding [m]."""
        return self.alpha * self.x_w + self.op_depth

    @property
    def norms(self) -> tuple[float, float]:
        """(pos_norm [m], force_norm [N]) of :func:`normalisers` for this episode."""
        return normalisers(self.alpha, self.x_w, self.op_depth, self.k_h)


#: Floors of the normalisers, so that a scenario whose travel or operator force is zero still
#: scores on a finite scale (1 mm, 1 N).
POS_NORM_MIN = 1e-3
FORCE_NORM_MIN = 1.0


def normalisers(alpha: float, x_w: float, op_depth: float, k_h: float) -> tuple[float, float]:
    """The bilateral task's fixed scales: ``pos_norm`` = |x_hold| = |alpha x_w + op_depth|,
    the operator's commanded travel [m], and ``force_norm`` = k_h |op_depth|, the force the
    operator presses with once the slave is stopped at the wall [N] (0.06 m and 10 N on
    ``sponge`` and ``steel``), floored at ``POS_NORM_MIN`` and ``FORCE_NORM_MIN``.

    They depend on the scenario's parameters only, never on what a controller does, so the
    metrics (``smc_gym.metrics.bilateral_metrics``) and the reward cannot be moved by moving
    the normaliser: dividing by the episode's own RMS(x_m) let a master held still make the
    position term undefined.
    """
    return (max(abs(alpha * x_w + op_depth), POS_NORM_MIN),
            max(k_h * abs(op_depth), FORCE_NORM_MIN))


def validate_params(p: BilateralParams) -> None:
    """Raise ``ConfigError`` (one line) for a parameter set outside the accepted ranges or
    physically meaningless."""
    # every field in its range: fric_breakaway >= 1 keeps static >= Coulomb friction, and
    # alpha, beta <= 100 because they are observed unscaled, within +-100
    check_fields(p)
    validate_timing(p)
    if p.wall and p.x_w < 0:
        raise ConfigError(f"start state: the slave starts at x_s = 0 m, inside the wall at "
                          f"x_w = {p.x_w:g} m; x_w must be >= 0 (or set wall=false)")



@dataclass(frozen=True)
class BilateralNominal:
    """What a controller may know besides the observation: the nominal model.

    Nominal masses (no ``mass_scale_*``), actuator limits and the sample time. The scalings
    alpha and beta are task settings that may change per episode, so controllers read them
    from the observation, not from here.
    """

    m_m0: float
    m_s0: float
    f_max_m: float
    f_max_s: float
    control_dt: float

    @classmethod
    def from_params(cls, p: BilateralParams) -> BilateralNominal:
        return cls(m_m0=p.m_m0, m_s0=p.m_s0, f_max_m=p.f_max_m, f_max_s=p.f_max_s,
                   control_dt=p.control_dt)
