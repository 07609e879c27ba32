"""Parameters of the piezo task: the PZT stack experiment of paper Sec. 3.2 (Figs. 4-5).

The paper names the hardware and the controller but gives no plant model: a Piezomechanik
PSt150/5/60 stack (``x_max = 60 um, F_max = 800 N, v_max = 150 V``) on an SVR150/3 amplifier,
pressing a load cell, sampled by a dSPACE DS1103. Every other number here is an assumption,
written down with its reasoning, and each has an accepted range (``pfield(lo=, hi=)``) so a
scenario can vary it. The model (:mod:`smc_gym.piezo.physics`) is the classic
electromechanical one of Goldfarb & Celanovic (1997, the paper's ref. 29) with a
Prandtl-Ishlinskii hysteresis in place of their Maxwell slip model::

    m x'' + b x' + k x = k d_eff (H[V] + z) - f_env,      d_eff = stroke / v_max
    z_j' = (c_creep H[V] - z_j) / tau_j,  z = sum_j z_j          (creep, tau_j = tau_c 10^j)
    V' = (V_cmd - V) / tau_amp,  |V'| <= i_max / C_p,  v_min <= V <= v_max   (amplifier)
    f_env = max(0, k_load (x - x_load) + b_load x')  while x > x_load        (load cell)

How the numbers were chosen (SI units in the code, um and V in the prose):

* **Stroke, voltage, blocking force** (the paper): 60 um at 150 V, 800 N.
* **Stiffness** k = F_max / x_max = 800 N / 60 um = 13.3 N/um: for a linear actuator the
  blocking force is the stiffness times the free stroke. (Piezomechanik's catalogue figure for
  stacks of this size is of the same order; a catalogue value measured with a different
  definition would move it by tens of per cent, which the randomized scenario covers.)
* **Resonance** 12 kHz unloaded, the order of magnitude of a ~60 mm stack (the speed of sound
  in PZT, ~3-4 km/s, over twice the length gives 15-30 kHz for a free bar; a stack with
  glue layers and end pieces sits lower). The effective mass follows: m = k / (2 pi f)^2 =
  2.3 g, a third of a 5 mm x 60 mm PZT column (~9 g), the usual lumped-mass fraction.
* **Damping** zeta = 0.1 (Q = 5): a preloaded stack in a fixture; the value barely matters at
  the control rates used here, far below the resonance.
* **Amplifier** SVR150/3: output -30..+150 V (the SVR150 series' bipolar range for PSt150
  stacks), current limit 300 mA, so a slew-rate limit i_max / C_p = 83 V/ms with the stack's
  small-signal capacitance C_p = 3.6 uF (a 5 mm x 60 mm stack of ~100 um layers has a few uF).
  Its small-signal bandwidth into that load is a first-order lag at 2 kHz (assumed).
* **Hysteresis**: a Prandtl-Ishlinskii operator H (volts in, "equivalent volts" out, so that the
  virgin ascending curve reaches H(v_max) = v_max and the free stroke is exactly ``stroke``).
  Two numbers set it, each from PI's piezo tutorial (Physik Instrumente, "Piezoelectrics in
  Positioning", Hysteresis: "The amount of hysteresis increases with increasing voltage ...
  The gap in the voltage/displacement curve typically begins around 2 % (small-signal) and
  widens to a maximum of 10 % to 15 % under large-signal conditions"): ``hyst_width``, the
  width of the major loop (0 -> v_max -> 0) at its centre as a share of the stroke, 12 %; and
  ``hyst_small``, the width of a loop of 2 % of the range (3 V peak to peak, about 1.2 um) as a
  share of its own swing, 2 %. :data:`N_PLAY` = 24 plays with thresholds log-spaced from
  0.05 V to v_max / 4 resolve minor loops down to a few tens of nanometres; their weights are
  Rayleigh's law of ferroelectrics at sub-coercive fields (relative width growing linearly
  with amplitude) plus a floor of constant relative width (:func:`pi_operator`). So a loop of
  the paper's 2 um reference is about 2 % wide, one over half the stroke about 8 %.
  :func:`~smc_gym.piezo.physics.pi_inverse` gives the inverse operator.
* **Creep**: the free displacement keeps growing after a voltage step, logarithmically in
  time: PI's tutorial gives ``dL(t) = dL(0.1 s) (1 + gamma lg(t / 0.1 s))`` with gamma 0.01-0.02
  ("creep on the order of 1 % of the last commanded motion per time decade"). N_CREEP = 3
  first-order elements with time constants a decade apart (0.1, 1, 10 s) and the same gain
  ``creep`` = gamma reproduce that slope over an episode's 0.1-10 s (a continuum of elements,
  one per decade, adds exactly gamma per decade; three give it within a few per cent of the
  step between 0.1 and 10 s). After a 40 um excursion that is 0.4 um per decade, four times the
  cost's 0.1 um scale, so a controller without integral action pays for it; one with integral
  action rejects it. It is kept because it is real, and because a learned feed-forward model
  of H alone would otherwise look better than it is.
* **Load cell**: a stiff spring of its own compliance, k_load = 20 N/um (a strain-gauge cell of
  a few tens of N), at x_load = 19.5 um, so that the paper's reference 20 + cos(0.5 t) um
  (19-21 um) is free near its minimum and would press 30 N at its maximum: both force
  references (11.5 and 21.5 N) bind and the transitions of Fig. 5 happen every period.
* **Sensing**: 16-bit ADCs of the DS1103 (+-10 V) behind a position sensor of 0-100 um and a
  load cell of 0-100 N on 0-10 V: LSBs of 3.05 nm and 3.05 mN; noise 2 nm and 5 mN (std).
  The velocity in the observation is the finite difference of the measured positions, as the
  DS1103 code would compute it.

Everything a scenario samples (hysteresis, gain, stiffness, load-cell position and stiffness,
noise) is a field here; the true gain and stack stiffness are ``gain_scale`` and
``stiffness_scale`` times the nominal ones, which controllers never see.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smc_gym.config import ConfigError
from smc_gym.params_base import EpisodeTiming, check_fields, pfield, validate_timing

#: One period of the paper's reference x_r = 20 + cos(0.5 t) um, rounded to a multiple of
#: 1e-4 s and 1e-3 s [s].
PAPER_PERIOD = 12.566
#: Number of play operators of the Prandtl-Ishlinskii hysteresis (a compile-time layout).
N_PLAY = 24
#: Smallest play threshold [V]: 0.05 V of reversal (about 20 nm of stroke, a few sensor LSBs)
#: engages the first play, so loops down to the sensor's resolution are hysteretic.
R_MIN = 0.05
#: Half the peak-to-peak voltage of the small-signal loop ``hyst_small`` is defined on [V]: a
#: loop of 2 % of the 150 V range (3 V, about 1.2 um: the paper's reference is 2 um peak to
#: peak), centred in the range.
SMALL_AMP = 1.5
#: Largest accepted ``hyst_width``.
MAX_HYST_WIDTH = 0.25
#: Number of tones of the position reference (tone 1 is the paper's cosine).
N_TONE = 4
#: Number of first-order creep elements, time constants a decade apart from ``creep_tau``
#: (0.1, 1 and 10 s by default: a displacement growing by ``creep`` per decade of time over an
#: episode's 0.1-10 s, the logarithmic shape PI's tutorial gives).
N_CREEP = 3
#: Smallest accepted slope right after a reversal, ``p0`` of :func:`pi_operator` (the linear
#: weight; the operator and its inverse need it > 0).
MIN_P0 = 0.05


def play_thresholds(v_max: float, n: int = N_PLAY) -> np.ndarray:
    """``r_i``, log-spaced from :data:`R_MIN` (scaled to ``v_max`` / 150 V) to ``v_max / 4``:
    every play engages in the major loop 0 -> v_max -> 0, and a reversal of any size above
    the smallest engages some."""
    lo, hi = R_MIN * v_max / 150.0, 0.25 * v_max
    return lo * (hi / lo) ** (np.arange(n) / max(n - 1, 1))


def _loop_parts(r: np.ndarray, amp: float) -> tuple[np.ndarray, np.ndarray]:
    """Per play, its gap at the centre and its swing in a periodic loop of half-amplitude
    ``amp``: a play of threshold r < amp moves 2 (amp - r) and is 2 min(r, amp - r) apart on
    the two branches at the centre; a larger one does not move."""
    on = r < amp
    return (np.where(on, 2.0 * np.minimum(r, amp - r), 0.0),
            np.where(on, 2.0 * (amp - r), 0.0))


def pi_operator(width: float, small: float, v_max: float, n: int = N_PLAY
                ) -> tuple[float, np.ndarray, np.ndarray]:
    """``(p0, r, w)`` of the PI operator ``H = p0 V + sum_i w_i F_{r_i}[V]`` with a major-loop
    width ``width`` and a small-signal width ``small`` (module docstring).

    Thresholds :func:`play_thresholds`. The weights ``w_i = a + b r_i / r_n`` are the sum of two
    densities over the thresholds: ``b``, uniform per volt of threshold, gives Rayleigh's law of
    ferroelectrics at sub-coercive fields (a loop's width grows as its amplitude squared, its
    relative width linearly); ``a``, uniform per decade of threshold (the thresholds are
    log-spaced), gives every loop the same relative width, the floor that PZT's small-signal
    hysteresis shows. ``a`` and ``b`` solve two linear equations: the major loop 0 -> v_max -> 0
    is ``width * v_max`` wide at its centre (75 V), and a loop of :data:`SMALL_AMP` half-amplitude
    about the range's middle is ``small`` of its own swing wide at its centre. ``p0`` makes the
    virgin ascending curve end at H(v_max) = v_max (the stroke at v_max). ``width = small = 0``
    gives ``H[V] = V``. ``ValueError`` where no non-negative weights give the pair (``small``
    too small for ``width``: even Rayleigh's law alone is wider in the small loop) or where
    ``p0`` < :data:`MIN_P0`.
    """
    r = play_thresholds(v_max, n)
    if width == 0.0 and small == 0.0:
        return 1.0, r, np.zeros(n)
    basis = np.stack([np.ones(n), r / r[-1]])  # w = basis.T @ (a, b)
    q = 1.0 - r / v_max  # p0 = 1 - q . w
    gap_major, _ = _loop_parts(r, 0.5 * v_max)
    amp = SMALL_AMP * v_max / 150.0
    gap, swing = _loop_parts(r, amp)
    # small (2 amp p0 + swing . w) = gap . w, with p0 = 1 - q . w
    lhs = np.stack([basis @ gap_major, basis @ (gap - small * (swing - 2.0 * amp * q))])
    a, b = np.linalg.solve(lhs, [width * v_max, 2.0 * amp * small])
    w = basis.T @ np.array([a, b])
    p0 = 1.0 - float(q @ w)
    if min(a, b) < -1e-12:
        lowest = _rayleigh_small(width, v_max, n)
        raise ValueError(f"hyst_small = {small:g} is below the small-signal width Rayleigh's "
                         f"law alone gives with hyst_width = {width:g}; accepted: hyst_small "
                         f">= {lowest:.4f} for it")
    if p0 < MIN_P0:
        raise ValueError(f"hyst_width = {width:g} with hyst_small = {small:g} leaves a slope "
                         f"after reversal p0 = {p0:.3f} < {MIN_P0:g}; lower either")
    return p0, r, np.maximum(w, 0.0)


def _rayleigh_small(width: float, v_max: float, n: int = N_PLAY) -> float:
    """The small-signal width of the operator with ``a = 0`` and the major loop ``width``."""
    r = play_thresholds(v_max, n)
    gap_major, _ = _loop_parts(r, 0.5 * v_max)
    w = (r / r[-1]) * width * v_max / float((r / r[-1]) @ gap_major)
    amp = SMALL_AMP * v_max / 150.0
    gap, swing = _loop_parts(r, amp)
    p0 = 1.0 - float((1.0 - r / v_max) @ w)
    return float(gap @ w / (2.0 * amp * p0 + swing @ w))


def loop_width(p0: float, r: np.ndarray, w: np.ndarray, amp: float) -> float:
    """Relative width (gap at the centre / swing) of a periodic loop of half-amplitude
    ``amp`` [V] of the PI operator ``(p0, r, w)``, anywhere in the range (rate-independent)."""
    gap, swing = _loop_parts(np.asarray(r, dtype=np.float64), amp)
    w = np.asarray(w, dtype=np.float64)
    return float(gap @ w / (2.0 * amp * p0 + swing @ w))


@dataclass(frozen=True)
class PiezoParams(EpisodeTiming):
    """All parameters of one piezo-task episode (SI units; see the module docstring)."""

    # --- time -----------------------------------------------------------------------------
    control_dt: float = pfield(1e-3, "s", "control interval (one env step); paper scenarios "
                               "use 1e-4 (the paper's T of Sec. 3.2)", lo=1e-5, hi=0.1)
    sim_dt: float = pfield(5e-5, "s", "physics substep; control_dt must be a multiple of it",
                           lo=1e-7, hi=1e-2)
    time_limit: float = pfield(PAPER_PERIOD, "s", "episode length (truncation); default one "
                               "period of the paper's reference", gt=0, hi=100)

    # --- stack (PSt150/5/60) ----------------------------------------------------------------
    stroke: float = pfield(60e-6, "m", "free stroke at v_max on the virgin ascending curve",
                           "Sec. 3.2: x_max = 60 um", lo=1e-6, hi=1e-3)
    v_max: float = pfield(150.0, "V", "highest amplifier output and nominal stroke voltage",
                          "Sec. 3.2: v_max = 150 V", lo=1.0, hi=1000.0)
    v_min: float = pfield(-30.0, "V", "lowest amplifier output (SVR150 bipolar range)",
                          "SVR150/3 output -30..+150 V (assumed)", lo=-500.0, hi=0.0)
    stiffness: float = pfield(800.0 / 60e-6, "N/m", "nominal stack stiffness k",
                              "Sec. 3.2: F_max / x_max = 800 N / 60 um", lo=1e5, hi=1e9)
    f_res: float = pfield(12e3, "Hz", "unloaded resonance; m_eff = k / (2 pi f_res)^2",
                          "assumed, ~60 mm stack", lo=100.0, hi=1e6)
    zeta: float = pfield(0.1, "1", "damping ratio of the stack, b = 2 zeta sqrt(k m)",
                         "assumed", lo=0.0, hi=10.0)
    gain_scale: float = pfield(1.0, "1", "true d_eff = gain_scale stroke / v_max (unknown to "
                               "controllers)", lo=0.1, hi=10.0)
    stiffness_scale: float = pfield(1.0, "1", "true k = stiffness_scale stiffness (unknown to "
                                    "controllers; the resonance scales with sqrt)",
                                    lo=0.1, hi=10.0)

    # --- hysteresis (Prandtl-Ishlinskii) and creep ---------------------------------------------
    hysteresis: bool = pfield(True, "-", "rate-independent hysteresis on/off (off: H[V] = V)")
    hyst_width: float = pfield(0.12, "1", "major-loop (0 -> v_max -> 0) width at its centre "
                               "/ stroke", "PI piezo tutorial: 10-15 % under large-signal "
                               "conditions", lo=0.0, hi=MAX_HYST_WIDTH)
    hyst_small: float = pfield(0.02, "1", "width at its centre / swing of a small loop (2 % "
                               "of v_max peak to peak, SMALL_AMP)", "PI piezo tutorial: the gap "
                               "begins around 2 % (small-signal)", lo=0.0, hi=0.1)
    creep: float = pfield(0.01, "1", "creep per decade of time, gamma of dL(t) = dL(0.1 s) (1 + "
                          "gamma lg(t / 0.1 s)) (N_CREEP elements)", "PI piezo tutorial: "
                          "gamma 0.01-0.02, about 1 % of the last motion per decade",
                          lo=0.0, hi=0.1)
    creep_tau: float = pfield(0.1, "s", "time constant of the fastest creep element (the others "
                              "a decade apart each)", "PI piezo tutorial: creep is referred to "
                              "the displacement 0.1 s after a step", lo=1e-3, hi=10.0)

    # --- amplifier (SVR150/3) ---------------------------------------------------------------
    amp_bw: float = pfield(2000.0, "Hz", "small-signal bandwidth (first-order lag)",
                           "assumed, into 3.6 uF", lo=10.0, hi=1e6)
    i_max: float = pfield(0.3, "A", "output current limit", "SVR150/3: 300 mA",
                          lo=1e-3, hi=100.0)
    capacitance: float = pfield(3.6e-6, "F", "stack capacitance C_p (slew rate i_max / C_p)",
                                "assumed, PSt150/5/60 class", lo=1e-9, hi=1e-3)

    # --- load cell --------------------------------------------------------------------------
    load_cell: bool = pfield(True, "-", "load cell on/off")
    x_load: float = pfield(19.5e-6, "m", "position of the load-cell surface",
                           "assumed: inside the reference's 19-21 um", gt=0.0, hi=1e-3)
    k_load: float = pfield(20e6, "N/m", "load-cell stiffness", "assumed strain-gauge cell",
                           lo=1e4, hi=1e10)
    b_load: float = pfield(20.0, "N s/m", "load-cell damping", "assumed", lo=0.0, hi=1e5)

    # --- references -------------------------------------------------------------------------
    ref_offset: float = pfield(20e-6, "m", "x_ref = ref_offset + ref_amp cos(ref_freq t + "
                               "ref_phase)", "Sec. 3.2: x_r = 20 + cos(0.5 t) um",
                               lo=-1e-3, hi=1e-3)
    ref_amp: float = pfield(1e-6, "m", "reference amplitude", "Sec. 3.2", lo=0.0, hi=1e-3)
    ref_freq: float = pfield(0.5, "rad/s", "reference angular frequency", "Sec. 3.2",
                             lo=0.0, hi=1e4)
    ref_phase: float = pfield(0.0, "rad", "reference phase", lo=-10.0, hi=10.0)
    # three more tones of x_ref (amplitude 0: the paper's single cosine): x_ref = ref_offset +
    # sum_k ref_amp_k cos(ref_freq_k t + ref_phase_k), tone 1 the fields above
    ref_amp2: float = pfield(0.0, "m", "amplitude of tone 2 of x_ref", lo=0.0, hi=1e-3)
    ref_freq2: float = pfield(0.0, "rad/s", "angular frequency of tone 2", lo=0.0, hi=1e4)
    ref_phase2: float = pfield(0.0, "rad", "phase of tone 2", lo=-10.0, hi=10.0)
    ref_amp3: float = pfield(0.0, "m", "amplitude of tone 3 of x_ref", lo=0.0, hi=1e-3)
    ref_freq3: float = pfield(0.0, "rad/s", "angular frequency of tone 3", lo=0.0, hi=1e4)
    ref_phase3: float = pfield(0.0, "rad", "phase of tone 3", lo=-10.0, hi=10.0)
    ref_amp4: float = pfield(0.0, "m", "amplitude of tone 4 of x_ref", lo=0.0, hi=1e-3)
    ref_freq4: float = pfield(0.0, "rad/s", "angular frequency of tone 4", lo=0.0, hi=1e4)
    ref_phase4: float = pfield(0.0, "rad", "phase of tone 4", lo=-10.0, hi=10.0)
    force_limit: float = pfield(11.5, "N", "force reference F_r, a limit the contact force "
                                "should not exceed; 0 means none", "Sec. 3.2: 11.5 or 21.5 N",
                                lo=0.0, hi=1e4)

    # --- sensing ----------------------------------------------------------------------------
    noise_x: float = pfield(2e-9, "m", "std of the position measurement noise", "assumed",
                            lo=0.0, hi=1e-5)
    noise_f: float = pfield(5e-3, "N", "std of the force measurement noise", "assumed",
                            lo=0.0, hi=100.0)
    quant_x: float = pfield(100e-6 * 2 / 65536, "m", "position LSB (0: none)",
                            "16-bit +-10 V ADC, 0-100 um on 0-10 V", lo=0.0, hi=1e-5)
    quant_f: float = pfield(100.0 * 2 / 65536, "N", "force LSB (0: none)",
                            "16-bit +-10 V ADC, 0-100 N on 0-10 V", lo=0.0, hi=10.0)
    delay_steps: int = pfield(0, "steps", "measurement delay in control steps", lo=0, hi=1000)

    # --- episode end ------------------------------------------------------------------------
    x_limit: float = pfield(200e-6, "m", "|x| <= x_limit; beyond it is a failure (only a "
                            "diverging simulation gets there)", lo=1e-6, hi=1.0)

    # --- reward -----------------------------------------------------------------------------
    w_track: float = pfield(1.0, "1", "weight of H(e_pos / track_scale) (errors of "
                            "smc_gym.metrics.contact_sample_errors)", lo=0, hi=1e6)
    track_scale: float = pfield(0.1e-6, "m", "position error that costs w_track per step",
                                lo=1e-12, hi=1e-3)
    w_force: float = pfield(1.0, "1", "weight of H((exceed + deficit) / force_scale)",
                            lo=0, hi=1e6)
    force_scale: float = pfield(1.0, "N", "force error that costs w_force per step",
                                lo=1e-6, hi=1e6)
    w_rate: float = pfield(0.01, "1", "weight of (a_k - a_{k-1})^2, a the action in [-1, 1]",
                           lo=0, hi=1e6)
    step_cost_max: float = pfield(100.0, "1", "bound of the per-step cost; a failure step "
                                  "costs step_cost_max (2 max_steps - k + 1)", gt=0, hi=1e6)

    def __post_init__(self) -> None:
        validate_params(self)

    @property
    def tones(self) -> tuple[tuple[float, float, float], ...]:
        """``(amplitude [m], angular frequency [rad/s], phase [rad])`` of the N_TONE tones."""
        return ((self.ref_amp, self.ref_freq, self.ref_phase),
                (self.ref_amp2, self.ref_freq2, self.ref_phase2),
                (self.ref_amp3, self.ref_freq3, self.ref_phase3),
                (self.ref_amp4, self.ref_freq4, self.ref_phase4))

    def x_ref(self, t: np.ndarray | float) -> np.ndarray:
        """The position reference at times ``t`` [m] (the kernel's, in NumPy)."""
        t = np.asarray(t, dtype=np.float64)
        return self.ref_offset + sum(a * np.cos(w * t + ph) for a, w, ph in self.tones)

    # --- derived quantities (nominal values: no scales) -------------------------------------
    @property
    def d_eff(self) -> float:
        """Nominal gain stroke / v_max [m/V]."""
        return self.stroke / self.v_max

    @property
    def mass(self) -> float:
        """Effective mass k / (2 pi f_res)^2 [kg] (nominal stiffness)."""
        return self.stiffness / (2.0 * math.pi * self.f_res) ** 2

    @property
    def f_block(self) -> float:
        """Nominal blocking force stiffness * stroke [N] (800 N for the defaults)."""
        return self.stiffness * self.stroke

    @property
    def v_mid(self) -> float:
        """Amplifier command for action 0: the middle of [v_min, v_max] [V]."""
        return 0.5 * (self.v_max + self.v_min)

    @property
    def v_half(self) -> float:
        """Half the amplifier range: V_cmd = v_mid + v_half * action [V]."""
        return 0.5 * (self.v_max - self.v_min)


def hysteresis_of(p: PiezoParams) -> tuple[float, np.ndarray, np.ndarray]:
    """``(p0, r, w)`` of an episode's PI operator (``H[V] = V`` with ``hysteresis`` off)."""
    if not p.hysteresis:
        return pi_operator(0.0, 0.0, p.v_max)
    return pi_operator(p.hyst_width, p.hyst_small, p.v_max)


def validate_params(p: PiezoParams) -> None:
    """``ConfigError`` (one line) for parameters outside their ranges or meaningless."""
    check_fields(p)
    validate_timing(p)
    if not p.v_min < p.v_max:
        raise ConfigError(f"v_min must be < v_max, got {p.v_min:g} V >= {p.v_max:g} V")
    if p.hysteresis:
        try:
            pi_operator(p.hyst_width, p.hyst_small, p.v_max)
        except ValueError as e:
            raise ConfigError(str(e)) from None


@dataclass(frozen=True)
class PiezoNominal:
    """What a controller may know besides the observation: the nominal model.

    The PSt150/5/60's data-sheet model without the episode's scales (``gain_scale``,
    ``stiffness_scale``): gain ``d_eff`` [m/V], stiffness [N/m], effective mass [kg],
    the amplifier range (``u_max`` = half of it, ``v_mid`` its middle: the command is
    ``V_cmd = v_mid + u_max * action``), the load cell's nominal stiffness [N/m], the sample
    time [s], and the nominal Prandtl-Ishlinskii hysteresis (thresholds ``hyst_r`` [V] and
    weights ``hyst_w`` [1], linear weight ``hyst_p0``; :func:`pi_operator`)
    that a practitioner would identify once, for inverse-hysteresis feed-forward. Built from the
    scenario's base parameters (nothing sampled), as for every task.
    """

    d_eff: float
    stiffness: float
    mass: float
    v_min: float
    v_max: float
    v_mid: float
    u_max: float
    k_load: float
    control_dt: float
    hyst_p0: float
    hyst_r: tuple[float, ...]
    hyst_w: tuple[float, ...]

    @classmethod
    def from_params(cls, p: PiezoParams) -> PiezoNominal:
        p0, r, w = hysteresis_of(p)
        return cls(d_eff=p.d_eff, stiffness=p.stiffness, mass=p.mass, v_min=p.v_min,
                   v_max=p.v_max, v_mid=p.v_mid, u_max=p.v_half, k_load=p.k_load,
                   control_dt=p.control_dt, hyst_p0=p0, hyst_r=tuple(r), hyst_w=tuple(w))
