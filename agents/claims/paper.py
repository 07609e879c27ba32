"""The paper's claims as measurements: Fig. 3, Fig. 5, Fig. 7 and two analytic claims of Sec. 2.

Each measurement is a pure function that runs short episodes of the env's physics with the
``baselines`` controllers (nothing re-implemented; the metrics are those of
``smc_gym.metrics``) and returns a plain JSON-able dict with the keys ``claim`` (what the paper
says), ``where`` (its place in the paper), ``measured`` (one sentence with the numbers, led by
the verdict), ``holds`` (bool), ``verdict`` (a string), ``conditions`` (the table's "under"
column), ``plots`` and the raw data. ``smc-gym benchmark configs/benchmark/paper.yaml`` puts
each one in a row of its table.

Every claim function takes the controller it checks as its first argument (a name of
``smc_gym.baselines.CONTROLLERS``, default the shipped ``smc``) and its field overrides as the
second
(what ``--set controller.X=`` sets), so a deliberately broken controller runs through the same
check; ``tests/test_claims.py`` runs the shipped SMC and broken ones through each. A claim
``holds`` only if every part of it holds; ``checks`` (Figs. 3, 5, 7) lists each judged
quantity with its bound and ``failed_checks`` the ones that failed.

Notation: the code's sliding function (``baselines/contact.py``) is
``sigma = C (x_ref - x) + (v_ref - v)`` [m/s], the paper's ``sigma_q = Q q' + C q - (Q q_ref' +
C q_ref)`` (eq. 2, Sec. 2.4) with the sign flipped (reference minus actual) and ``Q = 1``. The
SMC's increment law ``u(k) = u(k-1) + eta ((1 + D T) sigma(k) - sigma(k-1))`` is eq. 6 with
``Psi(sigma) = D sigma`` (the docstring of ``baselines/contact.py`` derives it and the sign);
eq. 6's gain ``M Q^-1 T^-1`` is ``eta = m0 / (T kt0)``, i.e. ``lam = 1`` in ``SMCParams``.

1. Boundary layer against the sample time (Sec. 2.3, last paragraph; Sec. 1 and Sec. 4)
---------------------------------------------------------------------------------------
The paper: the discrete-time SMC keeps the motion within an ``o(T^2)`` boundary layer of the
manifold, the relay implementation chatters in an ``o(T)`` one, from ``sigma(kT + tau) -
sigma(kT) = -int_kT^{kT+tau} Psi dt + o(T^2)``: a statement about the motion *between* the
samples, 0 <= tau <= T. We read the little-o as "of the order of" (big-O), the usual meaning in
this literature, and the layer as max |sigma(t)| over continuous time once sliding is reached.

Measurement (:func:`boundary_layer`): free motion on the ``paper`` scenario with the obstacle
off (no contact, so no force loop: theta = 0), friction off, sensor noise and delay pinned to 0
(``noise_x = noise_v = noise_f = 0``, ``delay_steps = 0``; noise would set a T-independent
floor). Friction is off because the claim is made "for systems with smooth disturbances"
(Sec. 1) and the Karnopp/Stribeck friction of Sec. 3.2 jumps with sign(v) at every velocity
reversal. The smooth disturbances stay on: F_dis and the time variation of m and K_t (Sec.
3.2), which the equivalent control has to follow. The reference is the paper's x_ref = 0.35
sin(2 pi t).

Between the samples. The env reports its true signals once per step; its substeps at
``sim_dt`` are internal. So for each T the env steps at ``T / BL_FINE`` (``BL_FINE`` = 5) with
``sim_dt = T / 10`` as in a run at ``control_dt = T`` (two substeps per env step), and the
controller, built with ``control_dt = T``, acts at every fifth step and its output is held in
between: the zero-order hold the env applies over its substeps, so the physics is the same
(positions agree with a run at ``control_dt = T`` to 4e-15 m). The true sigma = C (x_ref - x)
+ (v_ref - v) is computed from the true state and the reference of every step (free motion:
theta = 0 and f_env = 0, so this is the controller's own sliding function; at the sample
instants it agrees with the controller's ``sigma`` diagnostic, which reads the float32
observation, to 5e-6 m/s, recorded as ``sigma_mismatch``). No physics is re-implemented and
none changed. The statistic is max |sigma(t)| over t in :data:`BL_WINDOW` = [0.25, 0.75] s at
all these points (``max_abs_sigma``; at the sample instants alone ``max_abs_sigma_samples``):
the reaching phase ends before 0.05 s in every run, and the window holds one full 0.5 s period
of F_dis (2 Hz and 6 Hz). The slope of log max|sigma| against log T is a least-squares fit
(``scipy.stats.linregress``). Finding: between the samples the layer is no thicker than at the
samples (``between_over_samples`` = 1.000 for every series): with u held, sigma is smooth
between two samples and its extremes fall on the sample instants, where u changes; the
curvature in between is O(T^2) w, far below every layer measured here.

Which gains are held fixed decides the order, so the checked controller is swept as given
(``checked``; eta = lam m0 / (T kt0) follows T where it is derived from ``lam``, as in the
shipped ``smc``), and, if it has a D, with ``D = D_T / T`` (``checked-DT``, D_T = 0.3,
:data:`BL_D_T`: Psi contracts sigma by a fixed fraction per sample), beside ``relay`` (``u = U
sign(sigma)``, U = 100 = u_max of Sec. 3.2, with the checked controller's C so the sigmas are
comparable) and the contrasts of ``contrast`` (default ``smc-paper``, the constants of Sec. 3.2
as printed: eta = 120, D = 250, C = 100, all fixed; reported, not judged).

What to expect. Over one interval ``sigma(k+1) - sigma(k) = T (h - g u(k)) + O(T^2)`` with
g = K_t/m and h the rest of sigma'. Differencing and inserting the increment law gives
``sigma(k+1) = (2 - lam'(1 + D T)) sigma(k) - (1 - lam') sigma(k-1) + T^2 w`` with lam' =
lam (g/g0) and w = d(g u_eq)/dt, the rate of change of the equivalent control: the one-step-old
F_eq(k-1) of eq. 6 leaves the O(T^2) error per sample that the paper's argument names. In
steady state these errors accumulate over the 1/(D T) samples Psi needs to remove them:
``sigma ~ T^2 w / (lam' D T) = T w / (lam' D)``. So

* D T fixed (D = 1/T with lam = 1 is the one-step law): sigma = O(T^2);
* D fixed, eta ~ 1/T (the shipped ``smc``): sigma = O(T), about ten times below the relay;
* eta and D fixed (``smc-paper``): sigma = w / (eta g0 D), independent of T (a continuous PI);
  with D = D_T / T but eta fixed, lam' ~ T and sigma = O(T) again;
* relay: sigma moves by T (g U +- h) per sample and changes sign every few samples: O(T).

Verdict. A series shows an order if its slope is within :data:`SLOPE_TOL_SMC` = 0.3 of 2
(:data:`SLOPE_TOL_RELAY` = 0.2 of 1 for the relay; see there for the margins), its log-log fit
has r >= :data:`BL_R_MIN` = 0.99 (a layer that leaves sliding at the longer T, as with a gain
cut to a tenth, is no power law) and, for the SMC, its layer is below the relay's at every T
(the contrast the paper draws). ``verdict`` is "holds" if ``checked`` shows O(T^2) and the
relay O(T); "holds only if D ∝ 1/T" if only ``checked-DT`` does; "does not hold" otherwise.
``holds`` is True only for "holds": the paper states no condition on D, and its own example
keeps D and eta fixed. Measured on the default sweep (T = 5e-5..1e-3 s): the shipped ``smc``
1.06 as given, 2.04 with D = 0.3/T, relay 0.97, ``smc-paper`` -0.01 (0.99 with D = 0.3/T): the
shipped SMC "holds only if D ∝ 1/T"; the relay (0.98), the paper's constants and the gain cut
to a tenth (``lam`` = 0.03: its layer leaves sliding at T >= 5e-4 s and is above the relay's
at every T) "do not hold".

2. Error dynamics with Psi(sigma) = D sigma (Sec. 2.4)
------------------------------------------------------
The paper: with Psi(sigma_q) = D sigma_q the tracking error obeys ``Q e'' + (C + D Q) e' + C D e
= 0`` (e = q - q_ref): mass Q, damping C + D Q, spring C D. The printed text says ``Psi(sigma_q)
= -D sigma_q``; with sigma' = -Psi(sigma) of Sec. 2.2 that sign would make sigma grow and would
not give the printed equation with its positive coefficients, so we read Psi = D sigma. The
code's sigma is -sigma_q with Q = 1, and Psi is odd, so sigma' = -D sigma either way and the
equation is ``e'' + (C + D) e' + C D e = 0``; it factors as (Q s + C)(s + D), roots -C/Q and -D.

Measurement (:func:`error_dynamics`): free motion (obstacle off, noise and delay 0) with x_ref
= 0 (``ref_amp = 0``) and an initial error x0 = e0 = 5 mm, v0 = 0; T = 1e-4 s (Sec. 3.2),
0.1 s (ten time constants 1/C). The prediction is the ODE's exact solution at the sample
instants (``scipy.linalg.expm``) with the checked controller's C and D, from the same e(0),
e'(0); the error measure is max_k |e_measured(kT) - e_predicted(kT)| / |e0|. The largest input
the ODE asks for is ``m0 C D e0 / (Q kt0)`` (28 units for the shipped C = 150, D = 300 at e0 =
5 mm, below u_max = 100); ``holds`` requires both judged runs below u_max. Runs:

* ``nominal`` (judged): the checked controller on the nominal plant (no disturbance, friction
  or parameter variation), the plant the derivation assumes;
* ``paper-plant`` (judged): the same on the Sec. 3.2 plant (F_dis, friction, m(t), K_t(t)):
  the equation is derived for system (1) with its disturbances, which the equivalent control
  removes (the invariance of eq. 4), so it is part of the claim;
* ``eq6`` (contrast): eq. 6's own gain (lam = 1) with the same C and D on the nominal plant.

Tolerance :data:`ED_TOL` = 5 % of |e0|: the discrete loop realises sigma(k+1) = (1 - D T)
sigma(k) instead of exp(-D T) and F_eq is one sample old, O(D T) = 3 % effects on the D mode at
T = 1e-4 s. Measured: the shipped ``smc`` 0.87 % (nominal) and 2.8 % (Sec. 3.2 plant): holds;
eq. 6's gain 0.47 %. Does not hold: the gain cut to a tenth (13 %, 36 %; lam = 0.03 makes the
discrete loop's sigma mode oscillate instead of decaying at D), the paper's constants (3.1 %
nominal but 13 % on its own plant: eta = 120 is lam = 0.077, too weak to remove F_dis within
the layer), the relay (20 %, saturated; its Psi is U sign(sigma), not D sigma, and it is
predicted with the paper's D = 250). The force loop plays no part in free motion (force loop
off: the same 0.87 %, 2.8 %). On the Sec. 3.2 plant the SMC also has to supply the disturbance
force (up to 45 N, up to 88 units at the lowest K_t), so a negative e0 (moving against F_dis)
saturates there. For contrast the result also gives the error of the "ideal sliding"
prediction e' = -(C/Q) e (sigma = 0 from t = 0), which ignores the D transient (25 %): a
measure of how much the second-order equation explains.

3. Fig. 3: tracking, compliance and force limit on the contact task (Sec. 3.2)
------------------------------------------------------------------------------
What the paper shows. The figure itself is not in the text we have, only its caption and the
text around it: the 1-DOF plant of eq. 10 with m(t), K_t(t), F_dis(t) and stiction, T = 1e-4
s, x_ref = 0.35 sin(2 pi t), an obstacle at x_e = 0.15 (1 + 0.3 sin 8 pi t) with F_e = 1000
(x - x_e) + 5 (x' - x_e'), run with compliance alpha = 0.25 and no limit, and with the force
limited by F_e^ref = F0 (1 + 0.25 sin 10 pi t), F0 = 40 and 12 N. The text: "despite large
changes of the system parameters and disturbance, the motion of the system is tracking the
reference", the force is held at the (time-varying) limit, compliance yields to the obstacle,
and the structure keeps "stability of the system under different control tasks and smooth
transition between them". A figure at print resolution would show overlapping position curves
for any error below about 1 % of the 0.35 m amplitude, which every controller tried meets
(the relay, the paper's constants, a gain cut to a tenth: 0.2-0.4 mm), so the tracking level
is taken from the paper's own discrete-time analysis instead, and the other parts from the
text's numbers. Runs (:data:`FIG3_RUNS`, seed 0, the scenarios' 2 s): ``paper`` (no limit),
``paper`` with alpha = 0.25, ``paper-limit40``, ``paper-limit12``. Checks, all on the metrics
of ``smc_gym.metrics.contact_metrics``:

* every run finishes without failure ("keeps stability");
* tracking: ``track_rmse`` <= :data:`FIG3_TRACK_RMSE` = 0.2 mm on the three runs without
  compliance (compliance moves the mass off the reference by design; its track_rmse is
  reported). Source: eq. 8, sigma' + D sigma = -Q M^-1 (F_eq(k) - F_eq(k-1)) ~ -T w, puts the
  steady layer at |sigma| ~ T w / D and the tracking error at |sigma| / C. With the paper's
  C = 100, D = 250, T = 1e-4 s and the rate w of the equivalent control on the Sec. 3.2 plant
  (|F_dis'| <= 15 (4 pi + 12 pi) = 754 N/s and |K_t'| u_eq up to ~1400 N/s on m = 0.1 kg: w ~
  1e4 m/s^3 typical, 2.2e4 at most) this is e ~ 0.04 mm (0.09 mm at most). Margin: 5x the
  typical estimate, for the contact transitions the estimate leaves out. Measured: the shipped
  ``smc`` 0.045, 0.045, 0.14 mm (the 12 N run is limited by its force-loop transitions);
  the gain cut to a tenth 0.38-0.40 mm, the paper's constants 0.22-0.51 mm, the relay 0.23 mm.
* force held at the limit, not above it: ``force_exceed_rms`` <= :data:`FIG3_EXCEED_RMS` =
  5 % of F0 (2 N at 40 N, 0.6 N at 12 N). Source: the limit's own modulation, 0.25 F0; the
  force follows it only if the exceedance is well inside it; we take a fifth. Measured: 2.0 %
  and 2.5 % (margin 2x); the paper's constants 24 % and 92 %, the relay and the force loop off
  66 % and 390 %.
* smooth transition into force control: ``force_exceed_max`` <= :data:`FIG3_EXCEED_MAX` =
  25 % of F0, the contact-onset overshoot within the limit's modulation. Measured: 16 % and
  8 % (margin 1.5x); the gain cut 19 % and 17 %; the paper's constants 62 % and 210 %.
* force held at the limit, not below it: ``force_deficit_rms`` <= :data:`FIG3_DEFICIT_RMS` =
  25 % of F0, a deficit below the force tracking would press with (capped at the limit and the
  actuator) within the limit's modulation. Looser than the exceedance because the metric's
  f_star = k_env (x_ref - x_env) leaves out the contact damping b (x' - x_e'): a mass that
  tracks x_ref perfectly while the reference leaves the obstacle (x' ~ -2 m/s) shows a deficit
  of ~10 N there, and the saturated actuator cannot always follow the obstacle. Measured: 8.9 %
  and 11 % (margin 2.3x); a controller that yields too much (``alpha`` = 1 under the limit) 50 %
  and 32 %; the paper's constants 14 % and 62 %.
* no chattering: ``u_hf`` (share of u's power above 50 Hz) <= :data:`FIG3_U_HF` = 0.1 on every
  run: every printed frequency of the plant is below 21 Hz (K_t(t) at 128 rad/s), and Sec. 2.3
  contrasts the discrete SMC with the chattering relay. Measured: at most 0.021 (margin 5x);
  the relay 0.76, eq. 6's full gain (lam = 1) with the shipped force loop 0.52.
* compliance yields: the compliant run's peak contact force below the stiff run's (88.6 N ->
  72.8 N). A controller without ``alpha`` (the relay) cannot yield and fails this check.

Does not hold (the margins above): the gain cut to a tenth (tracking), the force loop off
(``eta_F`` = 0: exceedance), the relay (tracking, exceedance, u_hf, no compliance), the
paper's constants (tracking, exceedance, and the deficit at 12 N), ``alpha`` = 1 (deficit,
tracking, u_hf).

5. Fig. 5: position and force tracking of the PZT stack (Sec. 3.2, the experiment)
----------------------------------------------------------------------------------
What the paper shows: a PSt150/5/60 stack on an SVR150/3 amplifier pressing a load cell, with
``sigma = C dx + dx' - theta_dF``, C = 800, D = 2500, D_F = 1900, eta_F = 0.25; "the position
reference is x_r = 20 + cos(0.5t) micrometers and the force reference is either 11,5 or 21,5 N.
The transitions from position tracking to force tracking and vice versa are clearly shown in
figures. In all situations systems behaves as predicted." Neither the figure nor a plant model
is in the text we have; the plant is the piezo task's (``smc_gym.piezo``, docs/piezo.md), the
load cell at 19.5 um inside the reference's 19-21 um so both references bind every period.
Runs (:data:`FIG5_RUNS`, seed 0, one period of 12.566 s at the paper's T = 1e-4 s):
``paper`` (F_r = 11.5 N) and ``paper-limit21.5``. Where tracking x_r would press more than F_r
(``k_load (x_r - x_load) > F_r``, the true parameters) the stack should track the force, and
the position elsewhere (free, or in contact below F_r); the reference passes between the two
twice a period. Settling windows of :data:`FIG5_SETTLE` = 0.5 s after the start (the episode
starts at rest at 60 V, pressing 22 N) and after every switch of the reference are not judged
for the RMS values. Checks:

* every run finishes without failure;
* position tracking: RMS(x_r - x) over the position-tracking samples (free, and in contact
  below F_r) <= :data:`FIG5_POS` = 50 nm, 2.5 % of the reference's 2 um peak to peak (a gap
  a printed figure on a 19-21 um axis would begin to show). In contact the stack works against
  the load cell's stiffness and its loop is slower than in free motion. Measured: the shipped
  ``smc`` 8 nm free and 32 nm in contact at both references, ``smc-paper`` 3 and 10 nm,
  ``pi-pid`` 0.4 and 2.4 nm; the position loop at a sixth (``lam`` = 0.05) and a fifteenth
  (0.02) of its gain 72-180 and 190-350 nm, ``zero`` 0.7-1.4 um;
* force tracking: RMS(f_env - F_r) over the force-tracking samples <= :data:`FIG5_FORCE` =
  1 N, 9 % of 11.5 N and 5 % of 21.5 N (a line width or two on a 0-30 N axis). Measured:
  ``smc`` 0.58 and 0.41 N (margin 1.7x; its force loop lags the moving reference by 0.5-1 N
  on the way), ``pi-pid`` 0.004 N; the force loop off (``eta_F`` = 0) 13 and 6 N, at a tenth
  of its rate (``D_F`` = 190) 5.0 and 2.9 N, the slow position loop 1.8-2.8 and 0.9-1.7 N,
  ``zero`` 10.7 N at 11.5 N (0.71 N at 21.5 N: at mid-range the stack happens to press about
  22 N);
* the transitions ("clearly shown"): the largest |f_env - f*| within 0.5 s either side of every
  switch of the reference <= :data:`FIG5_TRANSITION` = 2 N, with ``f* = min(F_r, k_load (x_r -
  x_load)^+)`` the force ideal tracking presses (``f_star`` of the env): the force leaves F_r
  when and as x_r asks and meets F_r without overshoot. Measured: ``smc`` 1.0 and 0.8 N (margin
  2x), ``pi-pid`` 0.06 N; the force loop off 5.6 and 4.1 N (it presses on past F_r), at a tenth
  of its rate 6.6 and 3.6 N, the slow position loop 4.0-8.8 N, ``zero`` 15.7 and 5.1 N. A run
  without a switch fails this check (nothing to judge).

Does not hold: ``zero`` (position, force at 11.5 N, transitions), the force loop off (force,
transitions), the slow position loop (position, force, transitions).

4. Fig. 7: transparency of the bilateral system (Sec. 3.4)
----------------------------------------------------------
What the paper shows: positions of master and slave (a) and their forces (b) in contact with a
soft (sponge) and a hard (steel rod) environment; the text: the controller "is capable of
handling both" and "guaranties the functional relation between master and slave system
(equality of positions and forces)". The figure is not in the text we have, and the paper
gives no controller constants for it, so the targets are a reading of "equal" curves. Runs
(:data:`FIG7_RUNS`, seed 0, the scenarios' 3.6 s): ``sponge`` and ``steel``. Checks, on the
metrics of ``smc_gym.metrics.bilateral_metrics`` over fixed scales of the scenario (the ones
the metrics' own normalisation is moving to), computed here from its parameters: the
commanded travel x_hold = alpha x_w + op_depth (60 mm on both) and the nominal operator force
k_h |op_depth| (10 N on both):

* both runs finish without failure ("capable of handling both");
* positions equal: ``pos_rmse`` = RMS(x_m - alpha x_s) <= :data:`FIG7_POS` = 0.25 % of the
  travel (0.15 mm). Reading: two curves on an axis spanning the travel look like one when they
  differ by less than a line width, about 0.5 % of the span; the RMS gap at half of that.
  Measured: the shipped ``smc`` 0.047 % and 0.071 % (margin 3.5x); ``force-reflect`` (slave PD
  on the master) 0.32 % and 0.49 %, the SMC with both gains cut to a tenth (``lam_x`` =
  ``lam_F`` = 0.05) 0.49 % and 0.73 %.
* forces equal: ``force_rmse`` = RMS(f_h - beta f_e) over contact <= :data:`FIG7_FORCE` = 5 %
  of the nominal operator force (0.5 N). Reading: a force difference the operator cannot tell
  apart (force discrimination thresholds of the hand are commonly put at 5-10 %), the impact
  transients of the hard wall included (``impact_force_err`` is reported beside it). Measured:
  the shipped ``smc`` 1.4 % and 3.2 % (margin 1.6x, set by steel's impact); ``dob`` 4.9 % and
  8.7 %, the force gain cut to a tenth (``lam_F`` = 0.05) 3.8 % and 7.1 %, ``smc-sponge`` on
  steel 250 % (it chatters).

The fixed scales make the targets independent of the pending change of ``pos_nrmse`` and
``force_nrmse`` (today over RMS(x_m) and RMS(beta f_e) in contact); both are reported. With the
force error over all samples instead of the contact ones (the announced ``force_nrmse``) the
verdicts are the same: the shipped SMC 1.5 % and 2.4 %, ``dob`` 6.3 % and the force gain cut
5.8 % on steel.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import scipy.linalg
import scipy.stats

from smc_gym.agents.core.io import atomic_write_bytes
from smc_gym.agents.core.rollout import Trajectory, run_episode
from smc_gym.baselines import CONTROLLERS, make_controller
from smc_gym.baselines.contact import PAPER
from smc_gym.config import ConfigError, replace_fields
from smc_gym.metrics import HF_CUTOFF
from smc_gym.tasks import TASK_SPECS

TASK = "contact"
SCENARIO = "paper"

# --- claim 1: boundary layer (Sec. 2.3) -----------------------------------------------------

#: Sample times T [s] of the default sweep: 1.3 decades around the paper's 1e-4 s (Sec. 3.2).
BL_T_VALUES: tuple[float, ...] = (5e-5, 1e-4, 2e-4, 5e-4, 1e-3)
#: Steady-state window [s] of max |sigma|: after the reaching phase (< 0.05 s), one period of
#: F_dis (Sec. 3.2: 15 (1 + cos 4 pi t + sin 12 pi t), period 0.5 s).
BL_WINDOW: tuple[float, float] = (0.25, 0.75)
#: D T of the series with D = D_T / T: Psi removes this fraction of sigma per sample.
BL_D_T = 0.3
#: physics substeps per control step in the sweep (sim_dt = T / BL_SUBSTEPS)
BL_SUBSTEPS = 10
#: points per sample interval at which sigma is read (every BL_SUBSTEPS / BL_FINE substeps;
#: T / BL_FINE = 1e-5 s at the shortest T, the env's shortest step)
BL_FINE = 5
#: controllers swept as shipped beside the checked one, reported and not judged
BL_CONTRAST: tuple[str, ...] = ("smc-paper",)
#: Orders the paper gives (Sec. 2.3): discrete-time SMC O(T^2), relay O(T).
PAPER_ORDER_SMC = 2.0
PAPER_ORDER_RELAY = 1.0
#: Accepted distance of a fitted slope from the paper's order. The relay's discrete limit
#: cycle changes pattern with T (it turns every 1-3 samples), which moves max|sigma| by up to
#: a factor 2 between neighbouring T; over 1.3 decades that tilts the slope by up to ~0.2. The
#: D ∝ 1/T layer is a smooth forced response, T^2 w / (lam' D T) to leading order; the next
#: terms are smaller by about T times the fastest disturbance frequency (128 rad/s: 0.13 at
#: T = 1 ms) and tilt the slope by less than 0.1: 0.3 leaves room for other sweeps.
SLOPE_TOL_RELAY = 0.2
SLOPE_TOL_SMC = 0.3
#: Least correlation of the log-log fit for a slope to count as an order: a layer that grows
#: out of sliding at the longer T (a gain too small to hold sigma) is no power law.
BL_R_MIN = 0.99
#: Relay amplitude [unit]: the actuator limit of Sec. 3.2 (-100 < u < 100).
RELAY_U = 100.0

#: The free-motion plant of the boundary-layer sweep (module docstring).
BL_ENV: dict[str, Any] = {"obstacle": False, "friction": False, "noise_x": 0.0, "noise_v": 0.0,
                          "noise_f": 0.0, "delay_steps": 0}

# --- claim 2: error dynamics (Sec. 2.4) ----------------------------------------------------

#: Initial error e0 = x0 - x_ref(0) [m]; peak input m0 C D e0 / kt0 = 28 units < u_max for the
#: shipped C = 150, D = 300 (19.5 for the paper's C = 100, D = 250).
ED_E0 = 0.005
#: Sample time [s] of the paper's example (Sec. 3.2: T = 0.0001 s).
ED_T = 1e-4
#: Length [s]: ten time constants 1/C of the slow root.
ED_DURATION = 0.1
#: Accepted max |e_measured - e_predicted| / |e0| for ``holds``. The discrete loop realises
#: sigma(k+1) = (1 - D T) sigma(k) instead of exp(-D T) and F_eq is one sample old, which are
#: O(D T) = 3 % effects on the D mode at T = 1e-4 s (D = 300); we accept 5 %.
ED_TOL = 0.05
#: Velocity coefficient of the sliding function: the code's sigma has Q = 1 (Sec. 2.4).
Q_CODE = 1.0

#: The nominal plant of the error-dynamics runs (the model eq. 6 is derived for).
ED_ENV_IDEAL: dict[str, Any] = {"obstacle": False, "friction": False, "disturbance": False,
                                "param_variation": False, "noise_x": 0.0, "noise_v": 0.0,
                                "noise_f": 0.0, "delay_steps": 0, "ref_amp": 0.0, "v0": 0.0}
#: The Sec. 3.2 plant in free motion: disturbance, friction and parameter variation on.
ED_ENV_PAPER: dict[str, Any] = {**ED_ENV_IDEAL, "friction": True, "disturbance": True,
                                "param_variation": True}


#: Overrides of a checked controller: its fields, or a function of the sample time T [s] that
#: returns them (``lambda T: {"D": 0.3 / T}``)
Overrides = Mapping[str, Any] | Callable[[float], Mapping[str, Any]] | None


def _ov_of_T(ov: Overrides) -> Callable[[float], dict[str, Any]]:
    if ov is None:
        return lambda T: {}
    if isinstance(ov, Mapping):
        fixed = dict(ov)
        return lambda T: dict(fixed)
    if callable(ov):
        def of_T(T: float) -> dict[str, Any]:
            out = ov(T)
            if not isinstance(out, Mapping):
                raise ValueError(f"controller_overrides(T) must return a mapping of controller "
                                 f"fields, got {out!r} for T = {T:g} s")
            return dict(out)
        return of_T
    raise ValueError(f"controller_overrides must be a mapping of controller fields or a "
                     f"function of T returning one, got {ov!r}")


def _contact_params(controller: str, ov: Mapping[str, Any]) -> Any:
    """The parameter set of contact controller ``controller`` with ``ov`` applied (the checks
    ``make_controller`` makes: a bad name or field is a one-line ``ConfigError``)."""
    table = CONTROLLERS[TASK]
    if controller not in table:
        raise ConfigError(f"unknown {TASK} controller {controller!r}; accepted: "
                          f"{', '.join(table)}")
    return replace_fields(table[controller].params, ov, what=f"{controller} controller field")


@functools.lru_cache(maxsize=512)
def _layer_run(controller: str, ov_items: tuple[tuple[str, Any], ...], T: float, t0: float,
               t1: float, seed: int, n_fine: int) -> tuple[float | None, float | None, float,
                                                          str]:
    """One free-motion run of the sweep, the controller sampling at T with its output held.

    The env steps at ``T / n_fine`` (``sim_dt = T / BL_SUBSTEPS`` as in a run at T, so the
    physics is the same substeps to rounding) and the controller acts at every ``n_fine``-th
    step; the true sigma = C (x_ref - x) + (v_ref - v) is read from the signals of every step.
    Returns (max |sigma| over t in [t0, t1] at every point, the same at the sample instants
    kT only, max |sigma_controller(k) - sigma(kT)| over the run, failure).
    """
    ov = dict(ov_items)
    n_steps = math.ceil(t1 / T - 1e-9) + 1
    spec = TASK_SPECS[TASK]
    env = gym.make(spec.env_id, scenario=SCENARIO, **BL_ENV, control_dt=T / n_fine,
                   sim_dt=T / BL_SUBSTEPS, time_limit=n_steps * T)
    nominal = dataclasses.replace(env.unwrapped.nominal, control_dt=T)
    ctrl = make_controller(TASK, controller, nominal, 1, **ov)
    C = float(ctrl.params.C)
    obs, info = env.reset(seed=seed)
    ctrl.reset()
    keys = ("t", "x", "v", "x_ref", "v_ref")
    rec = np.full((n_steps * n_fine + 1, len(keys)), np.nan)
    rec[0] = [info[k] for k in keys]
    sig_ctrl = np.full(n_steps, np.nan)
    failure, j, done = "", 0, False
    for k in range(n_steps):
        action = ctrl.act(obs[None, :])[0].astype(np.float32)
        sig_ctrl[k] = ctrl.diagnostics()["sigma"][0]
        for _ in range(n_fine):
            obs, _, terminated, truncated, info = env.step(action)
            j += 1
            rec[j] = [info[key] for key in keys]
            if terminated or truncated:
                failure, done = str(env.unwrapped.failures[int(info["failure"])]), True
                break
        if done:
            break
    env.close()
    rec = rec[:j + 1]
    t = rec[:, 0]
    sigma = C * (rec[:, 3] - rec[:, 1]) + (rec[:, 4] - rec[:, 2])
    k_done = min(n_steps, j // n_fine + 1)
    mismatch = float(np.nanmax(np.abs(sig_ctrl[:k_done] - sigma[::n_fine][:k_done])))
    win = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    at_samples = win & (np.arange(t.size) % n_fine == 0)
    if failure or not win.any() or not np.isfinite(sigma[win]).all():
        return None, None, mismatch, failure
    return (float(np.max(np.abs(sigma[win]))), float(np.max(np.abs(sigma[at_samples]))),
            mismatch, failure)


def _check_T_values(T_values: Sequence[float], window: tuple[float, float]) -> list[float]:
    try:
        Ts = [float(T) for T in T_values]
    except (TypeError, ValueError):
        raise ValueError(f"T_values must be a sequence of numbers, got {T_values!r}") from None
    if len(Ts) < 4:
        raise ValueError(f"T_values needs at least 4 sample times for a slope fit, got {len(Ts)}")
    bad = [T for T in Ts if not (math.isfinite(T) and T > 0)]
    if bad:
        raise ValueError(f"sample times must be finite and > 0 s, got {bad[0]!r}")
    if len(set(Ts)) != len(Ts):
        raise ValueError(f"sample times must be distinct, got {sorted(Ts)}")
    t0, t1 = (float(w) for w in window)
    if not (math.isfinite(t0) and math.isfinite(t1) and 0 <= t0 < t1):
        raise ValueError(f"window must be (start, end) with 0 <= start < end [s], got {window!r}")
    too_long = [T for T in Ts if T > (t1 - t0) / 10]
    if too_long:
        raise ValueError(f"sample time {too_long[0]:g} s leaves fewer than 10 samples in the "
                         f"window {t0:g}..{t1:g} s")
    return sorted(Ts)


def _fit(Ts: list[float], ys: list[float | None]) -> dict[str, float | None]:
    pts = [(T, y) for T, y in zip(Ts, ys) if y is not None and y > 0]
    if len(pts) < 2:
        return {"slope": None, "slope_stderr": None, "intercept": None, "r": None}
    fit = scipy.stats.linregress(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]))
    stderr = float(fit.stderr) if len(pts) > 2 else None
    return {"slope": float(fit.slope), "slope_stderr": stderr, "intercept": float(fit.intercept),
            "r": float(fit.rvalue)}


def _layer_series(label: str, controller: str, ov_of_T: Callable[[float], dict[str, Any]],
                  Ts: list[float], window: tuple[float, float], seed: int, n_fine: int,
                  order: float, judged: bool) -> dict[str, Any]:
    t0, t1 = window
    between: list[float | None] = []
    samples: list[float | None] = []
    mismatch: list[float] = []
    failures: list[str] = []
    overrides: list[dict[str, Any]] = []
    for T in Ts:
        ov = ov_of_T(T)
        b, s, mis, fail = _layer_run(controller, tuple(sorted(ov.items())), T, t0, t1, seed,
                                     n_fine)
        between.append(b)
        samples.append(s)
        mismatch.append(mis)
        failures.append(fail)
        overrides.append({k: float(v) if isinstance(v, int | float) and not isinstance(v, bool)
                          else v for k, v in ov.items()})
    fit = _fit(Ts, between)
    tol = SLOPE_TOL_RELAY if order == PAPER_ORDER_RELAY else SLOPE_TOL_SMC
    matches = (fit["slope"] is not None and None not in between
               and abs(fit["slope"] - order) <= tol and fit["r"] >= BL_R_MIN)
    return {"label": label, "controller": controller, "controller_overrides": overrides,
            "judged": judged, "max_abs_sigma": between, "max_abs_sigma_samples": samples,
            "sigma_mismatch": mismatch, "failure": failures, **fit,
            "slope_samples": _fit(Ts, samples)["slope"], "paper_order": order,
            "slope_tol": tol, "matches_paper": bool(matches)}


def _why(sr: Mapping[str, Any], Ts: list[float]) -> str:
    """Why a series of the sweep does not show its order: slope, fit, failures, relay."""
    out = []
    if None in sr["max_abs_sigma"]:
        out.append("failed at T = " + ", ".join(
            f"{T:g} s" for T, y in zip(Ts, sr["max_abs_sigma"]) if y is None))
    if sr["slope"] is not None:
        out.append(f"slope {sr['slope']:.2f}")
        if abs(sr["slope"] - sr["paper_order"]) <= sr["slope_tol"] and sr["r"] < BL_R_MIN:
            out.append(f"log-log fit r = {sr['r']:.3f} < {BL_R_MIN:g}: no power law")
    if sr.get("below_relay") is False and sr["controller"] != "relay":
        above = [f"{T:g}" for T, y, r in zip(Ts, sr["max_abs_sigma"], sr.get("_relay", []))
                 if y is not None and r is not None and y >= r]
        out.append("not below the relay's layer" + (f" at T = {', '.join(above)} s"
                                                    if above else ""))
    return ", ".join(out) or "no fit"


def boundary_layer(controller: str = "smc", controller_overrides: Overrides = None, *,
                   T_values: Sequence[float] = BL_T_VALUES,
                   window: tuple[float, float] = BL_WINDOW, D_T: float = BL_D_T,
                   contrast: Sequence[str] = BL_CONTRAST, n_fine: int = BL_FINE,
                   seed: int = 0) -> dict[str, Any]:
    """Claim 1 (Sec. 2.3): max |sigma(t)| in steady state, between the samples too, against
    the sample time T, for ``controller`` and for the relay.

    ``controller``: a contact controller with a sliding function (``smc``, ``smc-paper``,
    ``relay``, ...; default the shipped ``smc``); ``controller_overrides``: its fields, or a
    function of T returning them; ``T_values`` [s]: at least 4 distinct positive sample times;
    ``window`` [s]: the steady-state window of t; ``D_T``: D T of the series with D = D_T / T;
    ``contrast``: controllers swept as given and reported, not judged; ``n_fine``: points per
    sample interval at which sigma is read (a divisor of ``BL_SUBSTEPS``; T / n_fine >= 1e-5 s,
    the env's shortest step); ``seed``: the episode seed (the settings are deterministic).

    ``verdict``: "holds" if the controller's layer is O(T^2) and the relay's O(T); "holds only
    if D ∝ 1/T" if it is O(T^2) only with D = D_T / T; else "does not hold". ``holds`` is
    ``verdict == "holds"``. A failed episode gives ``None`` in ``max_abs_sigma`` and its reason
    in ``failure``; that series then matches no order. See the module docstring.
    """
    Ts = _check_T_values(T_values, window)
    if not (math.isfinite(D_T) and 0 < D_T < 2):
        raise ValueError(f"D_T must be in (0, 2) (the discrete loop's stable range), got {D_T!r}")
    if not isinstance(n_fine, int) or isinstance(n_fine, bool) or n_fine < 1 \
            or BL_SUBSTEPS % n_fine:
        raise ValueError(f"n_fine must be a divisor of BL_SUBSTEPS = {BL_SUBSTEPS}, got "
                         f"{n_fine!r}")
    if isinstance(contrast, str):
        raise ValueError(f"contrast must be a sequence of controller names, got {contrast!r}")
    t0, t1 = float(window[0]), float(window[1])
    ov_of_T = _ov_of_T(controller_overrides)
    params = _contact_params(controller, ov_of_T(Ts[0]))
    for name in contrast:
        _contact_params(name, {})
    if not hasattr(params, "C"):
        raise ValueError(f"controller {controller!r} has no sliding function (no field C); "
                         f"the boundary layer is measured on sigma = C (x_ref - x) + (v_ref - v)")
    C = float(params.C)
    label = _ctrl_label(controller, {} if callable(controller_overrides) else ov_of_T(Ts[0]))
    if callable(controller_overrides) and not isinstance(controller_overrides, Mapping):
        label += " (overrides as a function of T)"
    series: dict[str, dict[str, Any]] = {}
    series["checked"] = _layer_series(label, controller, ov_of_T, Ts, (t0, t1), seed, n_fine,
                                      PAPER_ORDER_SMC, True)
    has_D = hasattr(params, "D")
    if has_D:
        series["checked-DT"] = _layer_series(
            f"{label}, D = {D_T:g} / T", controller, lambda T: {**ov_of_T(T), "D": D_T / T},
            Ts, (t0, t1), seed, n_fine, PAPER_ORDER_SMC, True)
    series["relay"] = _layer_series(
        f"relay, U = {RELAY_U:g}, C = {C:g}", "relay", lambda T: {"C": C, "U": RELAY_U}, Ts,
        (t0, t1), seed, n_fine, PAPER_ORDER_RELAY, True)
    for name in contrast:
        if name != controller and name not in series:
            series[name] = _layer_series(f"{name} as shipped (contrast)", name, lambda T: {},
                                         Ts, (t0, t1), seed, n_fine, PAPER_ORDER_SMC, False)
    relay = series["relay"]["max_abs_sigma"]
    for sr in series.values():
        if sr is not series["relay"]:
            ys = sr["max_abs_sigma"]
            sr["below_relay"] = bool(None not in ys and None not in relay
                                     and all(y < r for y, r in zip(ys, relay)))
            sr["_relay"] = relay
            sr["meets_claim"] = bool(sr["matches_paper"] and sr["below_relay"])
            sr["between_over_samples"] = max(
                (b / s for b, s in zip(ys, sr["max_abs_sigma_samples"]) if b and s),
                default=None)
    relay_ok = series["relay"]["matches_paper"]
    if series["checked"]["meets_claim"] and relay_ok:
        verdict = "holds"
    elif has_D and series["checked-DT"]["meets_claim"] and relay_ok:
        verdict = "holds only if D ∝ 1/T"
    else:
        verdict = "does not hold"

    def sl(name: str, key: str = "slope") -> str:
        s = series[name][key]
        return "n/a" if s is None else f"{s:.2f}"

    names = [n for n in series if n not in ("checked", "checked-DT", "relay")]
    measured = (f"{verdict}: slope of log max|sigma(t)| over t in [{t0:g}, {t1:g}] s, between "
                f"the samples, against log T for T = {Ts[0]:g}..{Ts[-1]:g} s: {sl('checked')} "
                f"for {label}"
                + (f", {sl('checked-DT')} with D = {D_T:g}/T" if has_D else " (no D to scale)")
                + f", {sl('relay')} for the relay"
                + "".join(f", {sl(n)} for {n}" for n in names)
                + " (paper: 2 for the discrete SMC, 1 for the relay); at the sample instants "
                  "alone " + ", ".join(sl(n, "slope_samples") for n in series))
    if verdict == "holds only if D ∝ 1/T":
        conditions = (f"order T^2 only with D proportional to 1/T (D T = {D_T:g}); as given the "
                      f"layer is order T^{sl('checked')}")
    elif verdict == "holds":
        conditions = "order T^2 as given"
    else:
        conditions = (f"not order T^2 as given ({_why(series['checked'], Ts)})"
                      + (f" nor with D = {D_T:g}/T ({_why(series['checked-DT'], Ts)})"
                         if has_D else "")
                      + ("" if relay_ok else f"; the relay is not order T "
                         f"({_why(series['relay'], Ts)})"))
    conditions += (f"; free motion, sigma from the true state at {n_fine} points per sample "
                   f"interval, seed {seed}")
    for sr in series.values():
        sr.pop("_relay", None)
    return {
        "claim": "The discrete-time SMC of eq. 6 keeps the sliding variable in a boundary layer "
                 "of order T^2 in the sample time T, while the relay implementation chatters "
                 "in a layer of order T.",
        "where": "Sec. 2.3, last paragraph (after eq. 8); also Sec. 1 and Sec. 4",
        "measured": measured,
        "holds": verdict == "holds",
        "verdict": verdict,
        "conditions": conditions,
        "controller": controller,
        "T": Ts,
        "window": [t0, t1],
        "D_T": float(D_T),
        "n_fine": n_fine,
        "scenario": SCENARIO,
        "seed": int(seed),
        "env_overrides": dict(BL_ENV),
        "sim_dt_per_T": 1.0 / BL_SUBSTEPS,
        "plots": {"sec2.3_boundary_layer.png": "sec2.3"},
        "series": series,
    }


# --- claim 2 ---------------------------------------------------------------------------------

def _predict(C: float, D: float, Q: float, e0: float, de0: float, T: float,
             n: int) -> np.ndarray:
    """e(kT), k = 0..n, of Q e'' + (C + D Q) e' + C D e = 0 from e(0) = e0, e'(0) = de0:
    the exact solution at the samples (the state transition exp(A T) applied k times)."""
    A = np.array([[0.0, 1.0], [-C * D / Q, -(C + D * Q) / Q]])
    phi = scipy.linalg.expm(A * T)
    x = np.array([e0, de0])
    out = np.empty(n + 1)
    out[0] = e0
    for k in range(1, n + 1):
        x = phi @ x
        out[k] = x[0]
    return out


def _measured_error(traj: Trajectory) -> tuple[np.ndarray, np.ndarray, float, float]:
    """t [s], e = x - x_ref [m] at t = 0, T, 2T, ... (the initial state first), e(0), e'(0)."""
    s, p = traj.signals, traj.meta["params"]
    phase = p["ref_phase"]
    x_ref0 = p["ref_amp"] * math.sin(phase)  # the sine reference at t = 0
    v_ref0 = p["ref_amp"] * p["ref_freq"] * math.cos(phase)
    e0, de0 = p["x0"] - x_ref0, p["v0"] - v_ref0
    t = np.concatenate([[0.0], s["t"]])
    e = np.concatenate([[e0], s["x"] - s["x_ref"]])
    return t, e, float(e0), float(de0)


def error_dynamics(controller: str = "smc", controller_overrides: Mapping[str, Any] | None = None,
                   *, e0: float = ED_E0, control_dt: float = ED_T,
                   duration: float = ED_DURATION, C: float | None = None,
                   D: float | None = None, tol: float = ED_TOL,
                   seed: int = 0) -> dict[str, Any]:
    """Claim 2 (Sec. 2.4): the measured tracking error against the solution of
    ``Q e'' + (C + D Q) e' + C D e = 0`` (Q = 1) from the same e(0) = e0, e'(0) = 0.

    ``controller``: a contact controller with a sliding function (default the shipped
    ``smc``); ``controller_overrides``: its fields; ``C``, ``D`` [1/s]: shorthands for the
    overrides of the sliding-function slope and the rate of Psi (default the controller's
    own); the prediction uses the controller's C and D (a controller without D, the relay,
    is predicted with the paper's D = 250 and cannot hold: its Psi is not D sigma). ``e0``
    [m]: initial error (x0 = e0, x_ref = 0); ``control_dt`` [s]: the sample time;
    ``duration`` [s]; ``tol``: accepted max |e_measured - e_predicted| / |e0|. ``holds`` if
    both judged runs, the nominal plant and the Sec. 3.2 plant, stay within ``tol`` without
    saturating or failing.
    """
    for name, val in (("e0", e0), ("control_dt", control_dt), ("duration", duration),
                      ("tol", tol)) + tuple((n, v) for n, v in (("C", C), ("D", D))
                                            if v is not None):
        if not isinstance(val, int | float) or isinstance(val, bool) or not math.isfinite(val):
            raise ValueError(f"{name} must be a finite number, got {val!r}")
    if e0 == 0 or abs(e0) > 0.5:
        raise ValueError(f"e0 must be nonzero and |e0| <= 0.5 m, got {e0!r}")
    for name, val in (("control_dt", control_dt), ("duration", duration), ("C", C), ("D", D),
                      ("tol", tol)):
        if val is not None and val <= 0:
            raise ValueError(f"{name} must be > 0, got {val!r}")
    if duration < 10 * control_dt:
        raise ValueError(f"duration must hold at least 10 samples of control_dt = "
                         f"{control_dt:g} s, got {duration!r} s")
    ov = _overrides(controller_overrides)
    ov.update({n: float(v) for n, v in (("C", C), ("D", D)) if v is not None})
    params = _contact_params(controller, ov)
    if not hasattr(params, "C"):
        raise ValueError(f"controller {controller!r} has no sliding function (no field C)")
    C_ = float(params.C)
    has_D = hasattr(params, "D")
    D_ = float(params.D) if has_D else float(PAPER.D)
    if not D_ > 0:
        raise ValueError(f"D must be > 0 for the second-order prediction, got {D_!r}")
    n_steps = math.ceil(duration / control_dt - 1e-9)
    timing = {"control_dt": float(control_dt), "sim_dt": control_dt / BL_SUBSTEPS,
              "time_limit": n_steps * control_dt, "x0": float(e0)}
    label = _ctrl_label(controller, ov)
    runs_spec = (
        ("nominal", f"{label}, nominal plant", controller, ov, ED_ENV_IDEAL, True),
        ("paper-plant", f"{label}, Sec. 3.2 disturbance, friction, m(t), K_t(t)", controller,
         ov, ED_ENV_PAPER, True),
        ("eq6", f"eq. 6 gain (lam = 1), C = {C_:g}, D = {D_:g}, nominal plant (contrast)",
         "smc-paper", {"eta": 0.0, "lam": 1.0, "C": C_, "D": D_}, ED_ENV_IDEAL, False),
    )
    runs: dict[str, dict[str, Any]] = {}
    for key, run_label, ctrl, run_ov, env, judged in runs_spec:
        traj = run_episode(TASK, ctrl, SCENARIO, seed, {**env, **timing}, run_ov)
        t, e, e_init, de_init = _measured_error(traj)
        pred = _predict(C_, D_, Q_CODE, e_init, de_init, control_dt, len(t) - 1)
        first_order = e_init * np.exp(-(C_ / Q_CODE) * t)
        u_max = float(traj.meta["nominal"]["u_max"])
        u_peak = float(np.max(np.abs(traj.signals["u"])))
        failure = str(traj.meta["failure"])
        finite = bool(np.isfinite(e).all())
        rel = float(np.max(np.abs(e - pred)) / abs(e_init)) if finite else None
        rel_first = float(np.max(np.abs(e - first_order)) / abs(e_init)) if finite else None
        saturated = bool(u_peak >= u_max * (1 - 1e-9))
        runs[key] = {"label": run_label, "controller": ctrl, "controller_overrides": run_ov,
                     "env_overrides": {**env, **timing}, "judged": judged, "failure": failure,
                     "t": t.tolist(), "e_measured": e.tolist(), "e_predicted": pred.tolist(),
                     "e_first_order": first_order.tolist(), "e0": e_init, "de0": de_init,
                     "rel_err": rel, "rel_err_first_order": rel_first, "u_peak": u_peak,
                     "u_max": u_max, "saturated": saturated,
                     "ok": bool(rel is not None and not failure and not saturated
                                and rel <= tol)}
    judged_runs = [k for k, *_, j in runs_spec if j]
    holds = bool(has_D and all(runs[k]["ok"] for k in judged_runs))
    verdict = "holds" if holds else "does not hold"

    def pct(x: float | None) -> str:
        return "n/a" if x is None else f"{100 * x:.2g} %"

    def err(key: str) -> str:
        run = runs[key]
        return pct(run["rel_err"]) + (" (saturated)" if run["saturated"] else "") + \
            (f" (failed: {run['failure']})" if run["failure"] else "")

    main = runs["nominal"]
    measured = (f"{verdict}: max |e_measured - e_predicted| / |e0| with e0 = {e0 * 1e3:g} mm, "
                f"T = {control_dt:g} s, C = {C_:g}, D = {D_:g}: {err('nominal')} for {label} "
                f"on the nominal plant (peak |u| = {main['u_peak']:.3g} of {main['u_max']:g}), "
                f"{err('paper-plant')} on the Sec. 3.2 plant (target {pct(tol)} on both); "
                f"{err('eq6')} with eq. 6's gain; the first-order e' = -C e misses by "
                f"{pct(main['rel_err_first_order'])}"
                + ("" if has_D else f"; {controller} has no D (its Psi is not D sigma), "
                                    f"predicted with the paper's D = {D_:g}"))
    return {
        "claim": "With Psi(sigma) = D sigma the tracking error obeys Q e'' + (C + D Q) e' + C D e "
                 "= 0: an impedance of mass Q, damping C + D Q and spring C D.",
        "where": "Sec. 2.4, second paragraph (with Sec. 2.2's sigma' = -Psi(sigma) and eq. 6)",
        "measured": measured,
        "holds": holds,
        "verdict": verdict,
        "conditions": f"{label}; tolerance {pct(tol)} of |e0| on the nominal and the Sec. 3.2 "
                      f"plant; no saturation",
        "controller": controller, "controller_overrides": ov,
        "Q": Q_CODE, "C": C_, "D": D_, "psi_is_D_sigma": has_D,
        "roots": [-C_ / Q_CODE, -D_],
        "impedance": {"mass": Q_CODE, "damping": C_ + D_ * Q_CODE, "spring": C_ * D_},
        "e0": float(e0), "control_dt": float(control_dt), "duration": n_steps * control_dt,
        "tol": float(tol), "scenario": SCENARIO, "seed": int(seed), "judged": "nominal",
        "judged_runs": judged_runs,
        "plots": {"sec2.4_error_dynamics.png": "sec2.4"},
        "runs": runs,
    }


# --- plots -----------------------------------------------------------------------------------

def _save(fig: Any, path: str | Path) -> None:
    """Write ``fig`` as PNG to ``path`` atomically (Agg canvas; pyplot's state is untouched)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    write: Callable[[str], Any] = lambda tmp: fig.savefig(tmp, dpi=110, format="png")  # noqa: E731
    atomic_write_bytes(Path(path), write)


def plot_boundary_layer(result: dict[str, Any], path: str | Path) -> None:
    """Log-log max |sigma| (between the samples) against T for every series of
    :func:`boundary_layer`, with reference lines of slope 1 and 2 through the relay's and the
    D ∝ 1/T series' first points."""
    from matplotlib.figure import Figure

    Ts = np.asarray(result["T"])
    fig = Figure(figsize=(7, 5), constrained_layout=True)
    ax = fig.add_subplot()
    styles = {"checked": ("s-", "tab:green"), "checked-DT": ("o-", "tab:blue"),
              "relay": ("D-", "tab:red"), "smc-paper": ("^-", "tab:purple")}
    for name, s in result["series"].items():
        pts = [(T, y) for T, y in zip(Ts, s["max_abs_sigma"]) if y is not None]
        if not pts:
            continue
        fmt, color = styles.get(name, ("x-", "0.3"))
        slope = "n/a" if s["slope"] is None else f"{s['slope']:.2f}"
        ax.loglog(*zip(*pts), fmt, color=color, label=f"{s['label']}: slope {slope}")
    ref2 = "checked-DT" if "checked-DT" in result["series"] else "checked"
    for name, order, ls in (("relay", 1, "--"), (ref2, 2, ":")):
        y = result["series"].get(name, {}).get("max_abs_sigma", [None])
        if y and y[0] is not None:
            ax.loglog(Ts, y[0] * (Ts / Ts[0]) ** order, ls, color="0.5", lw=1,
                      label=f"reference slope {order} (O(T^{order}))")
    w = result["window"]
    ax.set_xlabel("sample time T = control_dt [s]")
    ax.set_ylabel(f"max |sigma(t)| over t in [{w[0]:g}, {w[1]:g}] s [m/s]")
    ax.set_title(f"Boundary layer against T (paper Sec. 2.3), free motion: "
                 f"{result.get('verdict', result['holds'])}", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="best")
    _save(fig, path)


def plot_error_dynamics(result: dict[str, Any], path: str | Path) -> None:
    """Measured e(t) against the Sec. 2.4 prediction (top) and their difference in % of |e0|
    (bottom), for every run of :func:`error_dynamics`."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 6.5), constrained_layout=True)
    ax = fig.subplots(2, 1, sharex=True)
    colors = ("tab:blue", "tab:orange", "tab:purple", "tab:green")
    main = result["runs"][result["judged"]]
    t = np.asarray(main["t"]) * 1e3
    ax[0].plot(t, np.asarray(main["e_predicted"]) * 1e3, "--", color="k", lw=1.5,
               label="predicted: Q e'' + (C + DQ) e' + CD e = 0")
    ax[0].plot(t, np.asarray(main["e_first_order"]) * 1e3, ":", color="0.5",
               label="ideal sliding e' = -(C/Q) e (contrast)")
    for (name, run), color in zip(result["runs"].items(), colors):
        tt = np.asarray(run["t"]) * 1e3
        e, pred = np.asarray(run["e_measured"]), np.asarray(run["e_predicted"])
        rel = "n/a" if run["rel_err"] is None else f"{100 * run['rel_err']:.2g} %"
        ax[0].plot(tt, e * 1e3, color=color, lw=1, label=f"measured, {run['label']}")
        ax[1].plot(tt, 100 * (e - pred) / abs(run["e0"]), color=color, lw=1,
                   label=f"{name}: max {rel}")
    ax[0].set_ylabel("e = x - x_ref [mm]")
    ax[0].set_title(f"Error dynamics with Psi = D sigma (paper Sec. 2.4), C = {result['C']:g}, "
                    f"D = {result['D']:g}, T = {result['control_dt']:g} s: "
                    f"{result.get('verdict', result['holds'])}", fontsize=10)
    ax[0].legend(fontsize=7, loc="upper right")
    ax[1].axhline(100 * result["tol"], color="0.6", lw=0.8, ls="--")
    ax[1].axhline(-100 * result["tol"], color="0.6", lw=0.8, ls="--", label="tolerance")
    ax[1].set_ylabel("(e_measured - e_predicted) / |e0| [%]")
    ax[1].set_xlabel("time [ms]")
    ax[1].legend(fontsize=7, loc="upper right")
    for a in ax:
        a.grid(alpha=0.3)
    _save(fig, path)


# --- the paper's figures: Fig. 3 (contact) and Fig. 7 (bilateral) ------------------------------

#: Fig. 3 (Sec. 3.2): the tracking run (no force limit), the compliant run (alpha = 0.25, no
#: force limit) and the force limits F0 = 40 N and 12 N, on the paper's plant and sample time
#: (seed 0, as the demo): (key, scenario, controller overrides of the run, label)
FIG3_RUNS = (("paper", "paper", {}, "tracking, no force limit"),
             ("paper-alpha0.25", "paper", {"alpha": 0.25}, "compliance alpha = 0.25"),
             ("paper-limit40", "paper-limit40", {}, "force limit F0 = 40 N"),
             ("paper-limit12", "paper-limit12", {}, "force limit F0 = 12 N"))
#: Fig. 3 targets (module docstring, "Fig. 3"): track_rmse [m] on every run
FIG3_TRACK_RMSE = 2e-4
#: force_exceed_rms, force_exceed_max and force_deficit_rms as fractions of F0 (limit runs)
FIG3_EXCEED_RMS = 0.05
FIG3_EXCEED_MAX = 0.25
FIG3_DEFICIT_RMS = 0.25
#: u_hf, the share of u's power above 50 Hz, on every run (no chattering)
FIG3_U_HF = 0.1
#: Fig. 7 (Sec. 3.4): contact with a soft (sponge) and a hard (steel rod) environment
FIG7_RUNS = (("sponge", "soft environment (sponge)"), ("steel", "hard environment (steel rod)"))
#: Fig. 7 targets (module docstring, "Fig. 7"): pos_rmse over the commanded travel
#: x_hold = alpha x_w + op_depth, force_rmse over the nominal operator force k_h |op_depth|
FIG7_POS = 0.0025
FIG7_FORCE = 0.05
FIG_SEED = 0


def _overrides(ov: Mapping[str, Any] | None, what: str = "controller_overrides"
               ) -> dict[str, Any]:
    if ov is None:
        return {}
    if not isinstance(ov, Mapping):
        raise ValueError(f"{what} must be a mapping of controller fields, got {ov!r}")
    return dict(ov)


def _ctrl_label(controller: str, ov: Mapping[str, Any]) -> str:
    if not ov:
        return controller
    return controller + " (" + ", ".join(f"{k} = {v:g}" if isinstance(v, int | float)
                                         and not isinstance(v, bool) else f"{k} = {v}"
                                         for k, v in ov.items()) + ")"


def _time_limit(time_limit: float | None) -> dict[str, Any]:
    if time_limit is None:
        return {}
    if (not isinstance(time_limit, int | float) or isinstance(time_limit, bool)
            or not math.isfinite(time_limit) or time_limit <= 0):
        raise ValueError(f"time_limit must be a finite number > 0 [s], got {time_limit!r}")
    return {"time_limit": float(time_limit)}


def _check(name: str, value: float | None, bound: float, unit: str = "") -> dict[str, Any]:
    """One judged quantity: ``value <= bound`` (``None``, a metric without samples, fails)."""
    ok = value is not None and math.isfinite(value) and value <= bound
    return {"name": name, "value": value, "bound": float(bound), "unit": unit, "ok": bool(ok)}


def _fig3_run(controller: str, scenario: str, ctrl: Mapping[str, Any], seed: int = FIG_SEED,
              env: Mapping[str, Any] | None = None) -> Trajectory:
    return run_episode("contact", controller, scenario, seed, dict(env or {}) or None,
                       dict(ctrl))


def fig3(controller: str = "smc", controller_overrides: Mapping[str, Any] | None = None, *,
         time_limit: float | None = None, seed: int = FIG_SEED) -> dict[str, Any]:
    """Fig. 3 (Sec. 3.2): the controller tracks, yields under compliance, holds the force at
    the limit and passes between the tasks smoothly; ``holds`` only if every check passes.

    ``controller``: a contact controller of ``smc_gym.baselines.CONTROLLERS`` (default the shipped
    ``smc``); ``controller_overrides``: its fields (``--set controller.X=``); each run adds its
    own (``alpha = 0.25`` for the compliant one; a controller without ``alpha`` cannot yield,
    and that check fails). ``time_limit`` [s]: episode length (default the scenarios' 2 s).
    Targets and their source in the module docstring ("Fig. 3").
    """
    ov = _overrides(controller_overrides)
    env = _time_limit(time_limit)
    runs: dict[str, dict[str, Any]] = {}
    checks: list[dict[str, Any]] = []
    for key, scenario, run_ov, label in FIG3_RUNS:
        try:
            tr = _fig3_run(controller, scenario, {**ov, **run_ov}, seed, env)
        except ConfigError as exc:
            if not run_ov:
                raise
            runs[key] = {"label": label, "scenario": scenario, "controller_overrides":
                         {**ov, **run_ov}, "ran": False, "error": str(exc)}
            checks.append({"name": f"{key}: yields (compliance)", "value": None, "bound": None,
                           "unit": "", "ok": False, "why": str(exc)})
            continue
        m = tr.metrics()
        f0 = float(tr.meta["params"]["force_limit"])
        run = {"label": label, "scenario": scenario, "controller_overrides": {**ov, **run_ov},
               "ran": True, "failed": bool(m["failed"]), "failure": str(tr.meta["failure"]),
               "F0": f0, "f_env_peak": float(np.max(tr.signals["f_env"])),
               **{k: m[k] for k in ("track_rmse", "track_max", "force_exceed_rms",
                                    "force_exceed_max", "force_deficit_rms", "force_rms",
                                    "impact_peak", "u_tv", "u_hf", "sat_frac")}}
        runs[key] = run
        checks.append({"name": f"{key}: finished without failure", "value": None,
                       "bound": None, "unit": "", "ok": not run["failed"],
                       "why": run["failure"]})
        if not run_ov:  # compliance moves the mass off the reference by design
            checks.append(_check(f"{key}: track_rmse", m["track_rmse"], FIG3_TRACK_RMSE, "m"))
        checks.append(_check(f"{key}: u_hf", m["u_hf"], FIG3_U_HF))
        if f0 > 0:
            checks.append(_check(f"{key}: force_exceed_rms", m["force_exceed_rms"],
                                 FIG3_EXCEED_RMS * f0, "N"))
            checks.append(_check(f"{key}: force_exceed_max", m["force_exceed_max"],
                                 FIG3_EXCEED_MAX * f0, "N"))
            checks.append(_check(f"{key}: force_deficit_rms", m["force_deficit_rms"],
                                 FIG3_DEFICIT_RMS * f0, "N"))
    comp, stiff = runs["paper-alpha0.25"], runs["paper"]
    if comp["ran"]:
        checks.append({"name": "paper-alpha0.25: yields (peak f_env below the stiff run's)",
                       "value": comp["f_env_peak"], "bound": stiff["f_env_peak"], "unit": "N",
                       "ok": bool(not comp["failed"]
                                  and comp["f_env_peak"] < stiff["f_env_peak"])})
    failed = [c["name"] for c in checks if not c["ok"]]
    holds = not failed
    verdict = "holds" if holds else "does not hold"

    def mm(key: str) -> str:
        r = runs[key]
        return "n/a" if not r.get("ran") or r["track_rmse"] is None else \
            f"{1e3 * r['track_rmse']:.3g}"

    def pct(key: str, metric: str) -> str:
        r = runs[key]
        v = r.get(metric)
        return "n/a" if v is None else f"{100 * v / r['F0']:.2g} %"

    limits = [k for k in ("paper-limit40", "paper-limit12")]
    u_hf = max((r["u_hf"] for r in runs.values() if r.get("ran")), default=float("nan"))
    measured = (f"{verdict}: track_rmse {mm('paper')}, {mm('paper-limit40')}, "
                f"{mm('paper-limit12')} mm without limit, F0 = 40, 12 N (target "
                f"{1e3 * FIG3_TRACK_RMSE:g} mm; {mm('paper-alpha0.25')} mm with compliance, not "
                f"judged); of F0 = 40 and 12 N: force above the "
                f"limit RMS {pct(limits[0], 'force_exceed_rms')}, "
                f"{pct(limits[1], 'force_exceed_rms')} (target {100 * FIG3_EXCEED_RMS:g} %), "
                f"max {pct(limits[0], 'force_exceed_max')}, {pct(limits[1], 'force_exceed_max')}"
                f" (target {100 * FIG3_EXCEED_MAX:g} %), deficit RMS "
                f"{pct(limits[0], 'force_deficit_rms')}, {pct(limits[1], 'force_deficit_rms')} "
                f"(target {100 * FIG3_DEFICIT_RMS:g} %); u_hf max {u_hf:.2g} (target "
                f"{FIG3_U_HF:g}); peak contact force {stiff['f_env_peak']:.3g} N without and "
                + (f"{comp['f_env_peak']:.3g} N with compliance alpha = 0.25" if comp["ran"]
                   else "no compliance run (the controller has no alpha)")
                + (f"; fails: {', '.join(failed)}" if failed else ""))
    label = _ctrl_label(controller, ov)
    return {"claim": "The SMC with the force loop tracks the position reference, yields under "
                     "compliance and keeps the contact force at the limit F0 = 40 and 12 N "
                     "against a moving obstacle, with smooth transitions between the tasks.",
            "where": "Sec. 3.2, Fig. 3", "measured": measured, "holds": bool(holds),
            "verdict": verdict,
            "conditions": f"{label}, seed {seed}, T = 1e-4 s, "
                          f"{'2 s' if not env else format(env['time_limit'], 'g') + ' s'};"
                          f" targets from Sec. 3.2 and eq. 8 (agents/claims/paper.py, Fig. 3)",
            **_record(controller, ov, seed, env, checks, failed, runs),
            "plots": {f"fig3_{k}.png": f"fig3:{k}" for k in runs if runs[k]["ran"]}}


def _record(controller, ov, seed, env, checks, failed, runs) -> dict[str, Any]:
    """What a figure claim ran and judged: the controller, its overrides, the seed, the env
    overrides, every check with the ones that failed, and the runs."""
    return {"controller": controller, "controller_overrides": ov, "seed": int(seed),
            "env_overrides": env, "checks": checks, "failed_checks": failed, "runs": runs}


def _fig7_scales(params: Mapping[str, Any]) -> tuple[float, float]:
    """The fixed scales of a bilateral scenario, those the metrics divide by
    (:func:`smc_gym.bilateral.params.normalisers`): the operator's commanded travel |alpha x_w
    + op_depth| [m] and the nominal operator force k_h |op_depth| [N]."""
    from smc_gym.bilateral.params import normalisers

    return normalisers(params["alpha"], params["x_w"], params["op_depth"], params["k_h"])


def fig7(controller: str = "smc", controller_overrides: Mapping[str, Any] | None = None, *,
         time_limit: float | None = None, seed: int = FIG_SEED) -> dict[str, Any]:
    """Fig. 7 (Sec. 3.4): positions and forces of master and slave equal on the soft and on the
    hard environment; ``holds`` only if both runs finish and both transparency targets pass.

    ``controller``: a bilateral controller of ``smc_gym.baselines.CONTROLLERS`` (default the shipped
    ``smc``); ``controller_overrides``: its fields; ``time_limit`` [s]: episode length (default
    the scenarios' 3.6 s). Targets and their source in the module docstring ("Fig. 7").
    """
    ov = _overrides(controller_overrides)
    env = _time_limit(time_limit)
    runs: dict[str, dict[str, Any]] = {}
    checks: list[dict[str, Any]] = []
    for scenario, label in FIG7_RUNS:
        tr = run_episode("bilateral", controller, scenario, seed, dict(env) or None, dict(ov))
        m = tr.metrics()
        x_hold, f_nom = _fig7_scales(tr.meta["params"])
        run = {"label": label, "failed": bool(m["failed"]), "failure": str(tr.meta["failure"]),
               "x_hold": x_hold, "f_nom": f_nom,
               **{k: m[k] for k in ("pos_rmse", "force_rmse", "pos_nrmse", "force_nrmse",
                                    "impact_force_err", "free_force_rms", "passivity_min",
                                    "contact_frac")}}
        runs[scenario] = run
        checks.append({"name": f"{scenario}: finished without failure", "value": None,
                       "bound": None, "unit": "", "ok": not run["failed"],
                       "why": run["failure"]})
        checks.append(_check(f"{scenario}: pos_rmse", m["pos_rmse"], FIG7_POS * x_hold, "m"))
        checks.append(_check(f"{scenario}: force_rmse", m["force_rmse"], FIG7_FORCE * f_nom,
                             "N"))
    failed = [c["name"] for c in checks if not c["ok"]]
    holds = not failed
    verdict = "holds" if holds else "does not hold"

    def frac(r: Mapping[str, Any], key: str, scale: str, digits: int = 2) -> str:
        return "n/a" if r[key] is None else f"{100 * r[key] / r[scale]:.{digits}g} %"

    measured = (f"{verdict}: " + "; ".join(
        f"{r['label']}: pos_rmse {1e3 * r['pos_rmse']:.2g} mm = {frac(r, 'pos_rmse', 'x_hold')}"
        f" of the travel {1e3 * r['x_hold']:g} mm, force_rmse "
        + ("n/a (no contact)" if r["force_rmse"] is None else f"{r['force_rmse']:.2g} N")
        + f" = {frac(r, 'force_rmse', 'f_nom')} of {r['f_nom']:g} N"
        for r in runs.values())
        + f" (targets {100 * FIG7_POS:g} % and {100 * FIG7_FORCE:g} %)"
        + (f"; fails: {', '.join(failed)}" if failed else ""))
    label = _ctrl_label(controller, ov)
    return {"claim": "The bilateral SMC keeps master and slave positions and forces equal "
                     "(x_m = alpha x_s, f_h = beta f_e) in contact with a soft and with a hard "
                     "environment.",
            "where": "Sec. 3.4, Fig. 7", "measured": measured, "holds": bool(holds),
            "verdict": verdict,
            "conditions": f"{label}, seed {seed}, control_dt = 1 ms; pos_rmse over the "
                          f"commanded travel alpha x_w + op_depth, force_rmse over k_h "
                          f"|op_depth| (agents/claims/paper.py, Fig. 7)",
            **_record(controller, ov, seed, env, checks, failed, runs),
            "plots": {f"fig7_{k}.png": f"fig7:{k}" for k in runs}}


# --- Fig. 5 (Sec. 3.2, the PZT experiment) -------------------------------------------------

#: the task of Fig. 5 (paper Sec. 3.2's experiment) and its runs: (key, scenario, load-cell
#: stiffness of the plant [N/m] or None for the scenario's, label). The controller's nominal
#: model is always the scenario's (a 20 N/um cell): the soft and stiff runs put another cell
#: against the stack without telling the controller ("In all situations systems behaves as
#: predicted"), which a controller that does not use its force measurement cannot pass.
FIG5_TASK = "piezo"
FIG5_RUNS = (("paper", "paper", None, "force reference F_r = 11.5 N"),
             ("paper-limit21.5", "paper-limit21.5", None, "force reference F_r = 21.5 N"),
             ("paper-soft", "paper", 10e6, "F_r = 11.5 N, a load cell of half the stiffness"),
             ("paper-stiff", "paper", 40e6, "F_r = 11.5 N, a load cell of twice the stiffness"))
#: Fig. 5's targets are shares of what the paper states, fixed before any run was measured
#: (module docstring, "Fig. 5"): FIG5_SHARE of the reference's 2 um peak to peak for the
#: position, of F_r for the force and at the transitions
FIG5_SHARE = 0.05
FIG5_REF_PP = 2e-6
FIG5_POS = FIG5_SHARE * FIG5_REF_PP
#: the start-up window [s] (the episode starts at rest at 60 V pressing about 22 N, not in the
#: paper's figure) and the window after each switch of the reference: five time constants of
#: the paper's slowest manifold, 1 / C (sigma = C dx + dx' settles at rate C)
FIG5_SETTLE = 0.5
FIG5_SWITCH_SETTLE = 5.0 / 800.0
#: the transitions: the largest |f_env - f*| within FIG5_TRANSITION_WINDOW [s] either side of
#: every switch of the reference, f* = min(F_r, k_load (x_r - x_load)^+) the force tracking
#: would press
FIG5_TRANSITION_WINDOW = 0.5
#: no chattering: the RMS of the command above HF_CUTOFF (50 Hz, the reference's content is
#: below 0.1 Hz) [V]; 0.1 V moves the free stack 40 nm, 2 % of the reference's peak to peak
FIG5_U_HF_RMS = 0.1


def fig5_analysis(traj: Trajectory) -> dict[str, Any]:
    """Fig. 5's quantities of one piezo episode (module docstring, "Fig. 5"): where the
    reference asks for force tracking, its switches, the RMS position and force errors over the
    judged samples and the largest force error in the transition windows."""
    s, p = traj.signals, traj.meta["params"]
    t, f_ref = s["t"], float(p["force_limit"])
    wants_force = p["k_load"] * (s["x_ref"] - p["x_load"]) > f_ref
    switches = [float(t[k + 1]) for k in np.flatnonzero(np.diff(wants_force.astype(int)))]
    settled = t >= FIG5_SETTLE
    window = np.zeros(t.shape, dtype=bool)
    for ts in switches:
        settled &= ~((t >= ts) & (t < ts + FIG5_SWITCH_SETTLE))
        window |= (t >= ts - FIG5_TRANSITION_WINDOW) & (t < ts + FIG5_TRANSITION_WINDOW)
    pos = (s["x_ref"] - s["x"])[~wants_force & settled]
    force = (s["f_env"] - f_ref)[wants_force & settled]
    dev = np.abs(s["f_env"] - s["f_star"])[window]
    u_hf_rms = _high_passed_rms(np.asarray(s["u"], dtype=np.float64)[t >= FIG5_SETTLE],
                                float(t[1] - t[0]) if t.size > 1 else 1.0)
    return {"F_r": f_ref, "switches": switches, "pos_rms": _rms(pos), "force_rms": _rms(force),
            "transition_max": float(dev.max()) if dev.size else None, "u_hf_rms": u_hf_rms,
            "wants_force": wants_force}


def _high_passed_rms(u: np.ndarray, dt: float) -> float | None:
    """RMS of ``u`` above HF_CUTOFF (a 4th-order Butterworth high-pass, forwards and backwards
    so that its phase does not matter), after the start-up window: the step from the start
    state is not chattering. A filter, not a periodogram: a periodogram of a few seconds of a
    slowly moving command leaks the trend's power above the cutoff."""
    from scipy import signal as sps

    if u.size < 64:
        return None
    sos = sps.butter(4, HF_CUTOFF, btype="highpass", fs=1.0 / dt, output="sos")
    return _rms(sps.sosfiltfilt(sos, u))


def _rms(a: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(a * a))) if a.size else None


def _fig5_run(controller: Any, scenario: str, k_load: float | None, ov: Mapping[str, Any],
              seed: int, env: Mapping[str, Any] | None) -> Trajectory:
    """One Fig. 5 run; with ``k_load`` the plant's load cell differs from the one in the
    controller's nominal model (the scenario's)."""
    nominal = gym.make(TASK_SPECS[FIG5_TASK].env_id, scenario=scenario).unwrapped.nominal

    def factory(_plant_nominal: Any, n: int):
        if isinstance(controller, str):
            return make_controller(FIG5_TASK, controller, nominal, n, **dict(ov))
        return controller(nominal, n)

    plant = {**dict(env or {}), **({} if k_load is None else {"k_load": k_load})}
    return run_episode(FIG5_TASK, factory, scenario, seed, plant or None)


def fig5(controller: Any = "smc-paper", controller_overrides: Mapping[str, Any] | None = None, *,
         time_limit: float | None = None, seed: int = FIG_SEED,
         env: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Fig. 5 (Sec. 3.2, the PZT experiment): the stack tracks x_r = 20 + cos(0.5 t) um away
    from the load cell and the force F_r = 11.5 or 21.5 N where x_r would press more, passing
    between the two where the reference does; ``holds`` only if every check passes.

    ``controller``: a piezo controller of ``smc_gym.baselines.CONTROLLERS`` (default the
    paper's constants, ``smc-paper``), or a ``factory(nominal, num_envs)`` with a ``label``;
    ``controller_overrides``: a named controller's fields; ``time_limit`` [s]: episode length
    (default the scenarios' one period, 12.566 s; a shorter one sees fewer switches, and the
    transition check asks for those it sees); ``env``: plant fields for every run (the soft and
    stiff runs keep their own ``k_load``). Targets and their source in the module docstring
    ("Fig. 5").
    """
    ov = _overrides(controller_overrides)
    name = controller if isinstance(controller, str) else str(
        getattr(controller, "label", type(controller).__name__))
    env = {**_time_limit(time_limit), **_overrides(env, "env")}
    runs: dict[str, dict[str, Any]] = {}
    checks: list[dict[str, Any]] = []
    for key, scenario, k_load, label in FIG5_RUNS:
        tr = _fig5_run(controller, scenario, k_load, ov, seed, env)
        m = tr.metrics()
        a = fig5_analysis(tr)
        run = {"label": label, "scenario": scenario, "k_load": k_load,
               "failed": bool(m["failed"]), "failure": str(tr.meta["failure"]),
               **{k: a[k] for k in ("F_r", "switches", "pos_rms", "force_rms",
                                    "transition_max", "u_hf_rms")},
               **{k: m[k] for k in ("track_rmse", "force_exceed_rms", "force_deficit_rms",
                                    "u_hf")}}
        runs[key] = run
        share = FIG5_SHARE * a["F_r"]
        checks.append({"name": f"{key}: finished without failure", "value": None,
                       "bound": None, "unit": "", "ok": not run["failed"],
                       "why": run["failure"]})
        checks.append(_check(f"{key}: position RMS", a["pos_rms"], FIG5_POS, "m"))
        checks.append(_check(f"{key}: force RMS", a["force_rms"], share, "N"))
        checks.append({**_check(f"{key}: transitions", a["transition_max"], share, "N"),
                       "why": f"largest |f_env - f*| within {FIG5_TRANSITION_WINDOW:g} s of the "
                              f"{len(a['switches'])} switches of the reference"})
        checks.append({**_check(f"{key}: no chattering", a["u_hf_rms"], FIG5_U_HF_RMS, "V"),
                       "why": "RMS of the command above 50 Hz"})
    failed = [c["name"] for c in checks if not c["ok"]]
    holds = not failed
    verdict = "holds" if holds else "does not hold"

    def num(v: float | None, scale: float, fmt: str) -> str:
        return "n/a" if v is None else format(v * scale, fmt)

    measured = (f"{verdict}: " + "; ".join(
        f"{key} (F_r = {r['F_r']:g} N): position RMS {num(r['pos_rms'], 1e9, '.3g')} nm "
        f"(target {1e9 * FIG5_POS:g}), force RMS {num(r['force_rms'], 1, '.3g')} N (target "
        f"{FIG5_SHARE * r['F_r']:.3g}), largest force error at the {len(r['switches'])} "
        f"transitions {num(r['transition_max'], 1, '.3g')} N (target "
        f"{FIG5_SHARE * r['F_r']:.3g}), command above 50 Hz {num(r['u_hf_rms'], 1, '.2g')} V "
        f"RMS (target {FIG5_U_HF_RMS:g})"
        for key, r in runs.items()) + (f"; fails: {', '.join(failed)}" if failed else ""))
    label = _ctrl_label(name, ov)
    length = f"{env['time_limit']:g} s" if "time_limit" in env else "one period (12.566 s)"
    return {"claim": "The SMC with the force loop tracks the position reference x_r = 20 + "
                     "cos(0.5 t) um and the force references 11.5 and 21.5 N on the PZT stack "
                     "with its hysteresis, with the transitions from position to force "
                     "tracking and back.",
            "where": "Sec. 3.2, Figs. 4-5", "measured": measured, "holds": bool(holds),
            "verdict": verdict,
            "conditions": f"{label}, seed {seed}, T = 1e-4 s, {length}; the plant of "
                          f"smc_gym.piezo (docs/piezo.md); targets in "
                          f"agents/claims/paper.py, Fig. 5",
            **_record(name, ov, seed, env, checks, failed, runs),
            "plots": {f"fig5_{k}.png": f"fig5:{k}" for k in runs}}


def plot_fig5(traj: Trajectory, analysis: Mapping[str, Any], title: str) -> Any:
    """Position and force against their references, the force-tracking intervals of the
    reference shaded, its switches dashed, the force f* that tracking would press dotted."""
    from matplotlib.figure import Figure

    s, um = traj.signals, 1e6
    t = s["t"]
    fig = Figure(figsize=(9, 6), layout="constrained")
    ax = fig.subplots(2, 1, sharex=True)
    ax[0].plot(t, s["x_ref"] * um, "--", color="k", lw=1, label="x_r = 20 + cos(0.5 t)")
    ax[0].plot(t, s["x"] * um, color="tab:blue", lw=1, label="x")
    ax[0].axhline(traj.meta["params"]["x_load"] * um, color="0.5", lw=0.8,
                  label="load-cell surface")
    ax[0].set_ylabel("position [um]")
    ax[1].plot(t, s["f_star"], ":", color="tab:green", lw=1.2,
               label="f* = min(F_r, k_load (x_r - x_load)+)")
    ax[1].plot(t, s["f_env"], color="tab:red", lw=1, label="f_env (load cell)")
    ax[1].axhline(analysis["F_r"], ls="--", color="k", lw=1, label=f"F_r = {analysis['F_r']:g} N")
    ax[1].set_ylabel("force [N]")
    ax[1].set_xlabel("time [s]")
    wf = np.asarray(analysis["wants_force"], dtype=bool)
    for a in ax:
        a.fill_between(t, 0, 1, where=wf, color="tab:orange", alpha=0.12,
                       transform=a.get_xaxis_transform(), label="force tracking (reference)")
        for k, ts in enumerate(analysis["switches"]):
            a.axvline(ts, color="tab:orange", ls="--", lw=1,
                      label="switch of the reference" if k == 0 else None)
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=7)
    ax[0].set_title(title, fontsize=10)
    return fig


def _plot_fig5(result: dict[str, Any], path: str | Path, key: str) -> None:
    r = result["runs"][key]
    tr = _fig5_run(result.get("controller", "smc"), r["scenario"],
                   result.get("controller_overrides") or {}, result.get("seed", FIG_SEED),
                   result.get("env_overrides"))
    who = _ctrl_label(result.get("controller", "smc"), result.get("controller_overrides") or {})
    title = (f"Fig. 5, {r['label']}: {who}, seed {result.get('seed', FIG_SEED)}: "
             f"{result.get('verdict')}")
    _save(plot_fig5(tr, fig5_analysis(tr), title), path)


def _plot_fig3(result: dict[str, Any], path: str | Path, key: str) -> None:
    from smc_gym.agents.core.plots import save_plot

    r = result["runs"][key]
    save_plot(_fig3_run(result.get("controller", "smc"), r["scenario"],
                        r["controller_overrides"], result.get("seed", FIG_SEED),
                        result.get("env_overrides")), Path(path))


def _plot_fig7(result: dict[str, Any], path: str | Path, key: str) -> None:
    from smc_gym.agents.core.plots import save_plot

    save_plot(run_episode("bilateral", result.get("controller", "smc"), key,
                          result.get("seed", FIG_SEED), result.get("env_overrides") or None,
                          result.get("controller_overrides") or None), Path(path))


#: ``smc-gym benchmark`` claims by name (configs/benchmark/paper.yaml); each called with no
#: arguments checks the shipped controller, and takes the controller to check as its first
CLAIM_FUNCTIONS: dict[str, Callable[..., dict[str, Any]]] = {
    "fig3": fig3, "fig5": fig5, "fig7": fig7, "sec2.3": boundary_layer,
    "sec2.4": error_dynamics}
#: plot specs ``name[:arg]`` of a claim's ``plots`` -> ``fn(result, path, arg)``
PLOTTERS: dict[str, Callable[..., None]] = {
    "fig3": _plot_fig3, "fig5": _plot_fig5, "fig7": _plot_fig7,
    "sec2.3": lambda r, p, _: plot_boundary_layer(r, p),
    "sec2.4": lambda r, p, _: plot_error_dynamics(r, p)}


__all__ = ["BL_T_VALUES", "BL_WINDOW", "CLAIM_FUNCTIONS", "PLOTTERS", "boundary_layer",
           "error_dynamics", "fig3", "fig5", "fig5_analysis", "fig7", "plot_boundary_layer",
           "plot_error_dynamics", "plot_fig5"]
