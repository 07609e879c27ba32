"""Analytic controllers of the contact task: discrete-time SMC (eq. 6, Sec. 3.1-3.2), relay SMC,
PD and zero.

All of them read only the observation (``smc_gym.contact.decode_observation``) and the nominal
model :class:`smc_gym.contact.ContactNominal`.

Derivation of the discrete SMC and its signs
--------------------------------------------
Take the plant ``m v' = K_t u - F`` (F collects disturbance, friction and contact force) and the
sliding function of Sec. 3.2 written as *reference minus actual*::

    sigma = C (x_ref - x) + (v_ref - v) - theta - alpha f_env

Then ``sigma' = -(K_t/m) u + d`` with d smooth: sigma *falls* when u rises. Eq. 6 with the
Lyapunov choice ``Psi(sigma) = D sigma`` (so that ``sigma' = -D sigma`` in sliding mode) gives,
for a sigma defined as actual minus reference, ``u(k) = u(k-1) - eta (sigma(k) - sigma(k-1) +
D T sigma(k))``. With reference minus actual, sigma changes sign and so does the bracket::

    u(k) = sat(u(k-1) + eta ((1 + D T) sigma(k) - sigma(k-1)))

The paper prints ``(1 - D T)``. Combined with sigma = reference minus actual (and eta > 0), the
sigma dynamics with the ideal gain ``eta = m / (T K_t)`` become ``sigma(k+1) = (1 + D T)
sigma(k)``, which diverges; with ``(1 + D T)`` they become ``sigma(k+1) = (1 - D T) sigma(k)``.
``tests/test_contact_baselines.py`` runs both signs on the paper scenario and checks that the
printed one diverges. The law is a discrete PI controller on sigma: proportional gain eta,
integral gain eta D [1/s], independent of T.

The force loop of Sec. 3.1 has the same structure with ``sigma_F = f_env - f_ref``::

    theta(k) = sat(theta(k-1) + eta_F ((1 + D_F T) sigma_F(k) - sigma_F(k-1)))

A positive theta lowers the position the mass settles at (``C (x_ref - x) = theta`` in sliding
mode), so theta must grow when the force exceeds its reference: the same sign correction.
Because f_ref is a *limit*, not a force to track, theta is saturated to ``[0, theta_max]``: it can
only pull the mass back. The loop acts only during interaction (measured f_env above
``contact_threshold``); otherwise theta = 0, the paper's "theta = 0 when the systems are not in
interaction", and the loop restarts from sigma_F(k-1) = sigma_F(k) at the next contact. Under a
limit theta is already back at about 0 when contact ends (it follows f_env - f_ref, and the force
falls below the limit before the mass separates), so the switch does not kick u.

Presets
-------
``smc-paper`` uses the constants of Sec. 3.2 (C = 100, D = 250, eta = 120, D_F = 100, eta_F =
0.1). ``smc`` (the strong default) is the result of the tuning documented in
``docs/tuning.md``: eta is set from the nominal model as a fraction ``lam`` of the one-step
(deadbeat) gain ``m0 / (T kt0)``, so it follows control_dt, and C, D, D_F, eta_F were searched on
the ``paper-limit12``, ``paper-limit40`` and ``nominal-limit12`` scenarios with training seeds
only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from smc_gym.baselines.protocol import as_mask, check_scales
from smc_gym.contact import OBS_FIELDS, ContactNominal, decode_observation
from smc_gym.params_base import require

# --- the compiled law -----------------------------------------------------------------------

#: the observation channels :func:`smc_step` reads, in the order of its ``cols`` argument
SMC_INPUTS = ("x", "v", "x_ref", "v_ref", "f_env", "f_ref", "limit", "prev_action")


def input_columns(fields: tuple[tuple[str, float], ...]) -> tuple[np.ndarray, np.ndarray]:
    """Column and scale of each of :data:`SMC_INPUTS` in an observation layout ``fields``
    ((name, scale) pairs: the contact task's ``OBS_FIELDS``, or another task's with the same
    names)."""
    names = [name for name, _ in fields]
    cols = np.array([names.index(n) for n in SMC_INPUTS], dtype=np.int64)
    return cols, np.array([fields[c][1] for c in cols], dtype=np.float64)


@njit(cache=True)
def _maximum(a, b):
    """np.maximum of two floats: NaN if either is NaN, else the larger (``a`` on a tie)."""
    if a != a or b != b:
        return np.nan
    return a if a >= b else b


@njit(cache=True)
def _clip(x, lo, hi):
    """np.clip of a float: NaN stays NaN."""
    if x != x:
        return x
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@njit(cache=True)
def smc_step(obs, cols, scales, C, eta, eta_F, a, a_F, alpha, theta_max, contact_threshold,
             sigma_cap, u_max, integrate_applied, u, sigma, theta, sigma_F, fresh,
             interacting, out):
    """One step of :class:`ContactSMC` for every row of ``obs`` (float64), in place: the law
    of the module docstring with the per-env gains ``C, eta, eta_F`` and factors ``a = 1 + D T``,
    ``a_F = 1 + D_F T``; writes the state ``u, sigma, theta, sigma_F, fresh, interacting`` and
    the action ``out[i] = u / u_max``. The same float operations in the same order as the
    array expressions it replaces, so its actions are theirs bit for bit."""
    for i in range(obs.shape[0]):
        x = obs[i, cols[0]] * scales[0]
        v = obs[i, cols[1]] * scales[1]
        x_ref = obs[i, cols[2]] * scales[2]
        v_ref = obs[i, cols[3]] * scales[3]
        f_env = obs[i, cols[4]] * scales[4]
        f_ref = obs[i, cols[5]] * scales[5]
        limit = (obs[i, cols[6]] * scales[6] > 0.5) and (f_env > contact_threshold)
        # the force loop acts only during interaction (Sec. 3.1), restarting from
        # sigma_F(k-1) = sigma_F(k); the first step of an episode has no previous sample
        s_F = f_env - f_ref if limit else 0.0
        s_F_prev = s_F if (fresh[i] or not interacting[i]) else sigma_F[i]
        th = theta[i] + eta_F[i] * (a_F[i] * s_F - s_F_prev)
        sigma_x = C[i] * (x_ref - x) + (v_ref - v) - alpha * f_env
        if limit:
            lo = _maximum(0.0, sigma_x - sigma_cap) if sigma_cap > 0 else 0.0
            th = _clip(_maximum(th, lo), 0.0, theta_max)
        else:
            th = 0.0
        s = sigma_x - th
        s_prev = s if fresh[i] else sigma[i]
        u_prev = obs[i, cols[7]] * scales[7] * u_max if integrate_applied else u[i]
        u_new = _clip(u_prev + eta[i] * (a[i] * s - s_prev), -u_max, u_max)
        u[i], sigma[i], theta[i], sigma_F[i] = u_new, s, th, s_F
        interacting[i] = limit
        fresh[i] = False
        out[i, 0] = u_new / u_max


@dataclass(frozen=True)
class SMCParams:
    """Discrete-time SMC of Sec. 3.2. ``eta <= 0`` means: derive eta from ``lam``."""

    C: float = 100.0        # [1/s] sliding-function slope, Sec. 3.2
    D: float = 250.0        # [1/s] convergence rate of sigma, Sec. 3.2
    eta: float = 120.0      # [unit s/m] gain, Sec. 3.2; <= 0: eta = lam m0 / (T kt0)
    lam: float = 0.0        # fraction of the deadbeat gain, used when eta <= 0
    D_F: float = 100.0      # [1/s] force-loop rate, Sec. 3.2
    eta_F: float = 0.1      # [m/(s N)] force-loop gain, Sec. 3.2
    alpha: float = 0.0      # [m/(s N)] compliance; the paper's compliant run uses 0.25
    theta_max: float = 50.0  # [m/s] bound of the force-loop output (0.5 m of position at C=100)
    contact_threshold: float = 0.0  # [N] measured f_env above this counts as interaction
    sigma_cap: float = 0.0  # [m/s] in limited contact keep sigma <= sigma_cap via theta; 0: off
    paper_sign: bool = False  # use the printed (1 - D T) factors (diverges; for the record)
    #: u(k-1) of the increment law: False, the controller's own previous output; True, the
    #: applied previous action read from the observation (what a residual hybrid may want,
    #: agents/residual.py). Alone the two differ only by the float32 rounding of the action.
    integrate_applied: bool = False

    def __post_init__(self) -> None:
        require(self, positive=("C",), nonnegative=("D", "D_F", "eta_F", "alpha", "theta_max",
                                                    "contact_threshold", "sigma_cap"))
        if self.eta <= 0 and not self.lam > 0:
            raise ValueError(f"lam must be > 0 when eta is derived (eta <= 0), got {self.lam}")


PAPER = SMCParams()
TUNED = SMCParams(C=150.0, D=300.0, eta=0.0, lam=0.3, D_F=3000.0, eta_F=0.2,
                  contact_threshold=2.0)
#: TUNED re-tuned for measurement delay: the position-loop gains searched on
#: ``randomized-delay`` (training seeds; docs/tuning.md, "Re-tuned for measurement delay").
DELAY = SMCParams(C=150.0, D=100.0, eta=0.0, lam=0.3, D_F=3000.0, eta_F=0.2,
                  contact_threshold=2.0)


@dataclass(frozen=True)
class RelayParams:
    C: float = 100.0   # [1/s] sliding-function slope
    U: float = 100.0   # [unit] relay amplitude

    def __post_init__(self) -> None:
        require(self, positive=("C", "U"))


@dataclass(frozen=True)
class PDParams:
    kp: float = 8000.0   # [unit/m]
    kd: float = 80.0     # [unit s/m]

    def __post_init__(self) -> None:
        require(self, nonnegative=("kp", "kd"))


@dataclass(frozen=True)
class ZeroParams:
    pass


@dataclass
class ContactSMC:
    """Discrete-time SMC with compliance and force-limit loop (batched over envs).

    Schedulable (``baselines.protocol.Schedulable``): C, D, eta, D_F and eta_F may be scaled
    per env and per step by a gain-scheduling hybrid.
    """

    nominal: ContactNominal
    num_envs: int = 1
    params: SMCParams = field(default_factory=SMCParams)
    task: str = "contact"
    SCHEDULED = ("C", "D", "eta", "D_F", "eta_F")
    #: observation -> SI signals by name; a task whose observation has the same names at other
    #: scales (the piezo task) reuses this law with its own decoder
    decode = staticmethod(decode_observation)
    #: the layout ``decode`` reads: (name, scale) of every observation channel
    obs_fields = OBS_FIELDS

    def __post_init__(self) -> None:
        p, T = self.params, self.nominal.control_dt
        self._inputs = input_columns(self.obs_fields)
        self.eta = p.eta if p.eta > 0 else p.lam * self.nominal.m0 / (T * self.nominal.kt0)
        n = self.num_envs
        self._scales = np.ones((n, len(self.SCHEDULED)))
        self._set_gains()
        self.u = np.zeros(n)
        self.sigma = np.zeros(n)
        self.theta = np.zeros(n)
        self.sigma_F = np.zeros(n)
        self._fresh = np.ones(n, dtype=bool)
        self._interacting = np.zeros(n, dtype=bool)

    def _set_gains(self) -> None:
        # per-env gains; a scale of exactly 1 leaves each product, hence every action, as is
        p, T, s = self.params, self.nominal.control_dt, self._scales
        sign = -1.0 if p.paper_sign else 1.0
        self._C, self._eta, self._eta_F = p.C * s[:, 0], self.eta * s[:, 2], p.eta_F * s[:, 4]
        self._a = 1.0 + sign * (p.D * s[:, 1]) * T      # (1 + D T)
        self._a_F = 1.0 + sign * (p.D_F * s[:, 3]) * T  # (1 + D_F T)

    def schedule(self, scales: np.ndarray) -> None:
        self._scales = check_scales(scales, self.num_envs, self.SCHEDULED).copy()
        self._set_gains()

    def reset(self, mask: np.ndarray | None = None) -> None:
        m = as_mask(mask, self.num_envs)
        self.u[m] = self.sigma[m] = self.theta[m] = self.sigma_F[m] = 0.0
        self._fresh[m] = True
        self._interacting[m] = False
        if (self._scales[m] != 1.0).any():
            self._scales[m] = 1.0
            self._set_gains()

    def act(self, obs: np.ndarray) -> np.ndarray:
        p = self.params
        obs = np.asarray(obs, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[0] != self.num_envs:
            raise ValueError(f"obs must have shape ({self.num_envs}, obs_dim), got {obs.shape}")
        out = np.empty((self.num_envs, 1))
        cols, scales = self._inputs
        smc_step(obs, cols, scales, self._C, self._eta, self._eta_F, self._a, self._a_F,
                 p.alpha, p.theta_max, p.contact_threshold, p.sigma_cap, self.nominal.u_max,
                 p.integrate_applied, self.u, self.sigma, self.theta, self.sigma_F,
                 self._fresh, self._interacting, out)
        return out

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {"sigma": self.sigma.copy(), "theta": self.theta.copy()}


@dataclass
class ContactRelay:
    """Relay SMC u = U sign(sigma), sigma = C (x_ref - x) + (v_ref - v): chatters by design."""

    nominal: ContactNominal
    num_envs: int = 1
    params: RelayParams = field(default_factory=RelayParams)
    task: str = "contact"

    def __post_init__(self) -> None:
        self.sigma = np.zeros(self.num_envs)

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.sigma[as_mask(mask, self.num_envs)] = 0.0

    def act(self, obs: np.ndarray) -> np.ndarray:
        s = decode_observation(obs)
        self.sigma = self.params.C * (s["x_ref"] - s["x"]) + (s["v_ref"] - s["v"])
        u = np.minimum(self.params.U, self.nominal.u_max) * np.sign(self.sigma)
        return (u / self.nominal.u_max)[:, None]

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {"sigma": self.sigma.copy()}


@dataclass
class ContactPD:
    """PD position controller u = sat(kp (x_ref - x) + kd (v_ref - v)); no force loop."""

    nominal: ContactNominal
    num_envs: int = 1
    params: PDParams = field(default_factory=PDParams)
    task: str = "contact"

    def reset(self, mask: np.ndarray | None = None) -> None:
        as_mask(mask, self.num_envs)

    def act(self, obs: np.ndarray) -> np.ndarray:
        s = decode_observation(obs)
        u = self.params.kp * (s["x_ref"] - s["x"]) + self.params.kd * (s["v_ref"] - s["v"])
        return np.clip(u / self.nominal.u_max, -1.0, 1.0)[:, None]

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {}


@dataclass
class ContactZero:
    """u = 0: the open-loop floor of every metric."""

    nominal: ContactNominal
    num_envs: int = 1
    params: ZeroParams = field(default_factory=ZeroParams)
    task: str = "contact"

    def reset(self, mask: np.ndarray | None = None) -> None:
        as_mask(mask, self.num_envs)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros((np.asarray(obs).shape[0], 1))

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {}
