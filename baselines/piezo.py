"""Analytic controllers of the piezo task: the paper's discrete-time SMC with its force loop
(Sec. 3.2, the PZT experiment of Figs. 4-5) and zero.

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
Sec. 3.2 gives C = 800, D = 2500 (both 1/s, unit-free otherwise) and D_F = 1900, eta_F = 0.25.
The experiment's positions are in micrometres (``x_r = 20 + cos(0.5 t)`` um), so sigma and
theta are in um/s and eta_F = 0.25 um/(s N) = 0.25e-6 m/(s N) in SI. (Read in m/(s N) it
would move the position reference by 0.3 mm per newton, a thousand times the stroke.)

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
``REFERENCE`` (``smc``, the entry every other is scored against): the paper's constants with
lam = 0.3, the only change, set by hand. At 1 kHz lam = 1 and 0.5 chatter (u_hf 0.97 and 0.10,
track_rmse 7 um and 0.24 um on ``nominal``); 0.3 tracks to about a nanometre (u_hf 3e-4) on
``nominal`` and to a few on ``randomized`` and ``heldout``. On the paper scenarios, at T = 1e-4
s, it costs 12-16 % more than ``PAPER`` (1.38 vs 1.23 at 11.5 N, 0.69 vs 0.59 at 21.5 N; a
slower position loop; ``tests/test_piezo_baselines.py`` holds both to Fig. 5's targets). Tuning
it is the next phase's (``smc-gym tune``, with the learners' budget).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from smc_gym.baselines.contact import ContactSMC, ContactZero, SMCParams, ZeroParams
from smc_gym.piezo import PiezoNominal, decode_observation


def deadbeat_gain(nominal: PiezoNominal, C: float) -> float:
    """eq. 6's one-step gain for the quasi-static stack, T / (d_eff (1 + C T)) [V s/m]."""
    T = nominal.control_dt
    return T / (nominal.d_eff * (1.0 + C * T))


#: Sec. 3.2's PZT experiment: C = 800, D = 2500, D_F = 1900, eta_F = 0.25 um/(s N); eta from
#: eq. 6's one-step gain (lam = 1); theta bounded by C times the stroke (the force loop can pull
#: the position reference back over the whole stroke).
PAPER = SMCParams(C=800.0, D=2500.0, eta=0.0, lam=1.0, D_F=1900.0, eta_F=0.25e-6,
                  theta_max=800.0 * 60e-6, contact_threshold=0.0)
#: The reference entry: the paper's constants at 0.3 of the one-step gain (module docstring).
REFERENCE = replace(PAPER, lam=0.3)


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
