"""Analytic controllers of the piezo task: the paper's discrete-time SMC with its force loop
(Sec. 3.2, the PZT experiment of Figs. 4-5), the practitioners' inverse-hysteresis compensation
with a PID or the SMC behind it, and zero.

The SMC is the contact task's law, :class:`smc_gym.baselines.contact.ContactSMC` (one
implementation of eq. 6 with the force loop of Sec. 3.1, its sign correction and its
force-limit reading: see that module's docstring), reading the piezo observation by name
(:func:`smc_gym.piezo.decode_observation`; the fields are the contact task's) and the nominal
model :class:`smc_gym.piezo.PiezoNominal`. It sees nothing else: no hysteresis model, which is
the paper's point ("the hysteresis characteristics of the system gain ... normally requires a
nonlinear compensation"; the SMC treats it as a disturbance)::

    sigma    = C (x_ref - x) + (v_ref - v) - theta        (Sec. 3.2: C dx + dx' - theta_dF)
    u(k)     = sat(u(k-1) + eta ((1 + D T) sigma(k) - sigma(k-1)))
    theta(k) = sat(theta(k-1) + eta_F ((1 + D_F T) sigma_F(k) - sigma_F(k-1)))
    sigma_F  = f_env - F_r

with u the offset of the amplifier command from the middle of its range (``V_cmd = v_mid + u``,
|u| <= u_max = v_half, so the action is u / u_max).

The paper's constants and their units
-------------------------------------
Sec. 3.2 gives C = 800, D = 2500 (both 1/s, unit-free otherwise) and D_F = 1900, eta_F = 0.25
with no unit. eta_F is the force loop's gain from a force error [N] to theta, a velocity
(sigma's unit); three readings of its length unit, tested by their consequence
(``tests/test_piezo_baselines.py``, the paper's T = 1e-4 s and constants, load cells of 1 to
200 N/um):

* **mm/(s N), 0.25e-3 m/(s N): the one used.** The force loop is then faster than the position
  loop it drives (6 times the one-step gain C / k_load on the paper's 20 N/um cell), so the
  force settles as the paper's manifolds predict, limited by the position loop: Fig. 5's force
  error 0.012 N RMS, 0.25 N at the transitions, and stable on every cell from 1 to 200 N/um.
* um/(s N), 0.25e-6 m/(s N) (the unit of the reference ``x_r`` in um): the force loop is an
  integrator of about 2 Hz on 20 N/um (``k_load eta_F D_F / C``), 300 times slower than D_F
  asks: it lags the slow reference by 0.5-0.7 N on 20-50 N/um cells and limit-cycles (20-26 N
  RMS) on 100 N/um and stiffer.
* m/(s N): a thousand times the first, the theta update then saturates every step.

The force loop's gain is the one constant whose unit decides whether the paper's design works;
the reading that makes it work as the paper describes is the mm one.

The paper gives no eta for the position loop and no sample time for the experiment. T = 1e-4 s
is the sample time of its simulation, and the only one with D T = 0.25 and D_F T = 0.19 < 1
(at 1e-3 the printed D and D_F would give factors of 3.5 and 2.9); the ``paper`` scenarios use
it. eta is eq. 6's own gain ``M Q^-1 / T`` for this plant: the stack is quasi-static at the
control rate (its resonance is ~12 kHz), so one increment Delta u moves x by d_eff Delta u
within a step and the measured velocity (a backward difference) by d_eff Delta u / T, and
sigma by ``-(C + 1/T) d_eff Delta u``; the one-step gain is then

    eta_db = T / (d_eff (1 + C T))      [V s/m]

from the nominal gain d_eff = stroke / v_max (:func:`deadbeat_gain`); ``lam`` is the fraction
of it used (eq. 6 literally: lam = 1).

Presets
-------
``PAPER`` (``smc-paper``): the constants above, lam = 1. It holds at the paper's T = 1e-4 s (the
``paper`` scenarios) and oscillates at the RL rate of 1 kHz, where D T = 2.5 and D_F T = 1.9.
``REFERENCE`` (``smc``, the entry every other is scored against): the paper's law with the five
gains a 600 CPU-s study chose on ``randomized`` at 1 kHz (``configs/tune/piezo_smc.yaml``:
C 2900, D 9676, lam 0.124, D_F 1240, eta_F 1.79e-4 m/(s N); validation geometric-mean cost
1.147), constrained to stay stable (u_hf at most 0.1) without hysteresis and on the stiffest
training cell under the largest force reference. At 1 kHz the paper's own gains chatter (lam =
1: D T = 2.5); tuned on the hysteretic plant alone, the best gains limit-cycle on a linear
stack, whose small-signal gain is higher. Nothing in its study sees a measurement delay:
``heldout``'s 2-step delay puts it in a limit cycle on most such episodes (docs/piezo.md).

Inverse-hysteresis compensation
-------------------------------
What practitioners put against a hysteretic stack: identify a Prandtl-Ishlinskii operator H once
(here the nominal one, ``PiezoNominal.hyst_*``) and drive the stack through its closed-form
inverse (:func:`smc_gym.piezo.pi_inverse`, itself a PI operator), so that the series
``H[H^-1[w]] = w`` is linear in the "equivalent volts" w and the free stack moves by about
``d_eff w``. :class:`InverseHysteresis` keeps the inverse's play states, batched over envs; at
``reset`` they are those of an inverse driven from its virgin state to ``H[v_mid]`` along the
virgin branch, matching the plant's plays at the start of an episode (the amplifier at the
command of action 0 reached from 0 V, :func:`smc_gym.piezo.physics.start_state`). Behind it:

* ``pi-pid`` (:class:`PiezoInvPID`): the feed-forward ``w_ff = x_t / d_eff`` of the target
  position plus a PID on the position error, both through the inverse::

      x_t   = x_ref - x_off                          (force limit: x_off >= 0, below)
      w     = x_t / d_eff + (kp e + ki T sum e + kd e_v) / d_eff,   e = x_t - x
      V_cmd = H^-1[clip(w, v_min, v_max)]

  The PID is in displacement units over the nominal gain: with the plant linearised, ``kp``
  and ``ki T`` are fractions of the position error corrected per step (dimensionless), so they
  follow control_dt. The force limit is the one every practitioner adds: while a force reference
  is active and the load cell reads more than ``contact_threshold``, the target is pulled back
  by ``x_off(k) = max(0, x_off(k-1) + g_F (f_env - F_r) / k_load)``, a fraction ``g_F`` of the
  position change that would null the force error on the nominal load cell; out of interaction
  x_off = 0 (the SMC's theta rule). The integral is clamped (anti-windup) to the amplifier range.
* ``smc-invhyst`` (:class:`PiezoInvSMC`): the SMC whose output is taken in equivalent volts,
  ``V_cmd = H^-1[w_0 + u]`` (``w_0 = H[v_mid]``, the start), so the SMC sees the linearised
  stack and only the mismatch between the nominal and the true hysteresis (and creep, gain,
  stiffness) is left to it as a disturbance. Its gains (``INVHYST``) are those of the same
  study behind the inverse (``configs/tune/piezo_invsmc.yaml``: the reference's box, budget,
  validation and constraints).

Both apply the inverse of the *nominal* operator: on an episode whose hysteresis has another
width or shape the compensation is partial (``tests/test_piezo_baselines.py`` measures how
much it linearises the plant with the nominal and with randomized hysteresis).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from smc_gym.baselines.contact import ContactSMC, ContactZero, SMCParams, ZeroParams
from smc_gym.baselines.protocol import as_mask
from smc_gym.params_base import require
from smc_gym.piezo import OBS_FIELDS, PiezoNominal, decode_observation, pi_inverse


def deadbeat_gain(nominal: PiezoNominal, C: float) -> float:
    """eq. 6's one-step gain for the quasi-static stack, T / (d_eff (1 + C T)) [V s/m]."""
    T = nominal.control_dt
    return T / (nominal.d_eff * (1.0 + C * T))


#: Sec. 3.2's PZT experiment: C = 800, D = 2500, D_F = 1900, eta_F = 0.25 mm/(s N) (the reading
#: of its unit in the module docstring); eta from
#: eq. 6's one-step gain (lam = 1); theta bounded by C times the stroke (the force loop can pull
#: the position reference back over the whole stroke).
PAPER = SMCParams(C=800.0, D=2500.0, eta=0.0, lam=1.0, D_F=1900.0, eta_F=0.25e-3,
                  theta_max=800.0 * 60e-6, contact_threshold=0.0)
#: The reference entry: the five gains a 600 CPU-s study chose on ``randomized`` at 1 kHz,
#: constrained to stay stable without hysteresis and on the stiffest training cell
#: (``configs/tune/piezo_smc.yaml``, docs/piezo.md "The ablation").
REFERENCE = replace(PAPER, C=2899.5, D=9675.7, lam=0.1238, D_F=1240.0, eta_F=1.785e-4)
#: The SMC behind the inverse hysteresis (``smc-invhyst``): the five gains the reference's study
#: chose with the inverse in front of the stack (``configs/tune/piezo_invsmc.yaml``, 600 CPU-s,
#: the same box, validation and constraints; validation geometric-mean cost 0.963 against the
#: reference's 1.147).
INVHYST = replace(REFERENCE, C=2297.7, D=9266.9, lam=0.10469, D_F=4117.2, eta_F=9.503e-5)


@dataclass
class PiezoSMC(ContactSMC):
    """The paper's discrete-time SMC with force loop on the piezo task (batched over envs).

    :class:`~smc_gym.baselines.contact.ContactSMC` with the piezo observation and nominal
    model; ``eta <= 0`` derives eta as ``lam`` times :func:`deadbeat_gain`. Schedulable
    (``SCHEDULED = ("C", "D", "eta", "D_F", "eta_F")``), so the gain-scheduled hybrid works.
    """

    nominal: PiezoNominal
    num_envs: int = 1
    params: SMCParams = field(default_factory=lambda: PAPER)
    task: str = "piezo"
    decode = staticmethod(decode_observation)
    obs_fields = OBS_FIELDS

    def __post_init__(self) -> None:
        p = self.params
        if p.eta <= 0:
            self.params = replace(p, eta=p.lam * deadbeat_gain(self.nominal, p.C))
        super().__post_init__()


@dataclass
class PiezoZero(ContactZero):
    """Action 0: the amplifier held at the middle of its range (60 V), open loop."""

    nominal: PiezoNominal
    num_envs: int = 1
    params: ZeroParams = field(default_factory=ZeroParams)
    task: str = "piezo"

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros((np.asarray(obs).shape[0], 1))


class InverseHysteresis:
    """The closed-form inverse of the nominal PI operator, with its play states batched over
    ``num_envs`` envs (module docstring): ``apply(w)`` is the voltage V with ``H[V] = w``."""

    def __init__(self, nominal: PiezoNominal, num_envs: int) -> None:
        r, w = np.asarray(nominal.hyst_r, float), np.asarray(nominal.hyst_w, float)
        self.p0, self.r, self.w = pi_inverse(nominal.hyst_p0, r, w)
        self.num_envs = num_envs
        # the plant's start: H driven from its virgin state to v_mid along the virgin branch
        v = nominal.v_mid
        self.w_start = nominal.hyst_p0 * v + float(np.dot(w, np.maximum(v - r, np.minimum(
            v + r, 0.0))))
        self._y_start = np.maximum(self.w_start - self.r, np.minimum(self.w_start + self.r, 0.0))
        self.y = np.tile(self._y_start, (num_envs, 1))

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.y[as_mask(mask, self.num_envs)] = self._y_start

    def apply(self, w: np.ndarray) -> np.ndarray:
        w = np.asarray(w, dtype=np.float64)[:, None]
        self.y = np.maximum(w - self.r, np.minimum(w + self.r, self.y))
        return self.p0 * w[:, 0] + np.sum(self.y * self.w, axis=1)  # row by row: batch-exact


@dataclass(frozen=True)
class InvPIDParams:
    """The inverse-hysteresis PID (module docstring). ``kp`` [1] and ``ki`` [1/s] are the shares
    of the position error corrected per step and per second, ``kd`` [s] the velocity-error gain,
    all over the nominal gain d_eff; ``g_F`` [1] the force-limit loop's share per step."""

    kp: float = 0.2
    ki: float = 300.0
    kd: float = 0.0
    g_F: float = 0.3
    feedforward: bool = True
    compensate: bool = True
    contact_threshold: float = 0.0

    def __post_init__(self) -> None:
        require(self, nonnegative=("kp", "ki", "kd", "g_F", "contact_threshold"))


@dataclass
class PiezoInvPID:
    """Inverse-hysteresis feed-forward plus PID with a force-limit loop (batched over envs).

    ``compensate=False`` drops the inverse (``V_cmd = w``), ``feedforward=False`` the
    ``x_t / d_eff`` term: the ablations of the tests.
    """

    nominal: PiezoNominal
    num_envs: int = 1
    params: InvPIDParams = field(default_factory=InvPIDParams)
    task: str = "piezo"

    def __post_init__(self) -> None:
        n = self.num_envs
        self.inverse = InverseHysteresis(self.nominal, n)
        self.integral = np.zeros(n)   # [m]
        self.x_off = np.zeros(n)      # [m]
        self.w = np.zeros(n)          # [V] (equivalent volts)
        self.volt = np.zeros(n)       # [V]

    def reset(self, mask: np.ndarray | None = None) -> None:
        m = as_mask(mask, self.num_envs)
        self.integral[m] = self.x_off[m] = self.w[m] = self.volt[m] = 0.0
        self.inverse.reset(m)

    def act(self, obs: np.ndarray) -> np.ndarray:
        p, nom = self.params, self.nominal
        s = decode_observation(obs)
        T, d = nom.control_dt, nom.d_eff
        limit = (s["limit"] > 0.5) & (s["f_env"] > p.contact_threshold)
        x_off = self.x_off + p.g_F * (s["f_env"] - s["f_ref"]) / nom.k_load
        self.x_off = np.where(limit, np.maximum(x_off, 0.0), 0.0)
        x_t = s["x_ref"] - self.x_off
        e = x_t - s["x"]
        # anti-windup: the integral's own share of w stays within the amplifier range
        span = (nom.v_max - nom.v_min) * d
        self.integral = np.clip(self.integral + p.ki * T * e, -span, span)
        fb = p.kp * e + self.integral + p.kd * s["e_v"]
        ff = x_t if p.feedforward else nom.v_mid * d
        w = np.clip((ff + fb) / d, nom.v_min, nom.v_max)
        volt = self.inverse.apply(w) if p.compensate else w
        self.w, self.volt = w, np.clip(volt, nom.v_min, nom.v_max)
        return ((self.volt - nom.v_mid) / nom.u_max)[:, None]

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {"w": self.w.copy(), "x_off": self.x_off.copy()}


@dataclass
class PiezoInvSMC(PiezoSMC):
    """The SMC behind the nominal inverse hysteresis: ``V_cmd = H^-1[w_0 + u]`` with u the
    SMC's own output (module docstring). Schedulable like :class:`PiezoSMC` (the schedule acts
    on the SMC; the inverse is fixed)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        self.inverse = InverseHysteresis(self.nominal, self.num_envs)
        self.volt = np.full(self.num_envs, self.nominal.v_mid)

    def reset(self, mask: np.ndarray | None = None) -> None:
        super().reset(mask)
        self.inverse.reset(as_mask(mask, self.num_envs))

    def act(self, obs: np.ndarray) -> np.ndarray:
        nom = self.nominal
        w = self.inverse.w_start + super().act(obs)[:, 0] * nom.u_max
        self.volt = np.clip(self.inverse.apply(w), nom.v_min, nom.v_max)
        return ((self.volt - nom.v_mid) / nom.u_max)[:, None]
