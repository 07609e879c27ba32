"""Analytic controllers of the bilateral task: the SMC of eqs. 16-18 (discrete-time as eq. 6),
acceleration-based bilateral control with disturbance observers (DOB), a naive
force-reflecting controller, and zero.

All of them read only the observation (``smc_gym.bilateral.decode_side``) and the nominal
model :class:`smc_gym.bilateral.BilateralNominal`. Sign convention (see
:mod:`smc_gym.bilateral.params`): positions and both forces are positive towards the wall;
ideal response x_m = alpha x_s, f_h = beta f_e.

The bilateral SMC, derivation and signs
----------------------------------------
Function vector (Sec. 3.4): zeta_x = x_m - alpha x_s (position error) and zeta_F = force
error. Manifolds (eq. 16)::

    sigma_x = Q_x zeta_x' + C_x zeta_x = Q_x (v_m - alpha v_s) + C_x (x_m - alpha x_s)
    sigma_F = f_h - beta f_e

Our reading of the garbled eq. 16 force line. The paper writes
``Z_m x_m + beta g_sext = C_m eps_F + Q_m eps_F' - (C_m x_s + Q_m x_s' - beta g_sext)`` with
``eps_F = x_m + x_s``; expanding the right-hand side gives back ``Z_m x_m + beta g_sext``, so
the line is an identity: the force manifold *is* zeta_F = 0, with the operator's force modelled
as an impedance of the motion, Z_m x_m = C_m x_m + Q_m x_m'. That is Sec. 2.4's force control
("if measured force is modeled as K_P dq + K_D dq' ... F = F_eq - M K_D^{-1} Psi(sigma_F)"):
sigma_F is the measured force error and Q_m, the damping of the force model, sets the control
gain (the ``1/Q_m`` of eq. 18). With our signs g_mext = -f_h and g_sext = f_e, so
zeta_F = -(f_h - beta f_e); we use sigma_F = f_h - beta f_e and carry the sign below.

Projection (eq. 17). With f_x = Q_x (f_m/m_m - alpha f_s/m_s) and
f_F = Q_m (f_m/m_m + beta f_s/m_s) (eq. 17 as printed, with the beta that eq. 18 needs; eq. 16's
``eps_F = x_m + x_s`` is its beta = 1 case)::

    sigma_x' =  f_x - d_x        (pushing the master ahead raises sigma_x)
    sigma_F' = -f_F + d_F        (a common-mode push lowers f_h and raises f_e)

where d_x, d_F collect friction, the operator and environment forces and the model error. The
common-mode direction of f_F moves (x_m, x_s) along (alpha, 1), which leaves zeta_x unchanged,
so the two channels are decoupled. Eq. 18 inverts the projection (checked in the tests)::

    f_m = m_m / (alpha + beta) (beta f_x / Q_x + alpha f_F / Q_m)
    f_s = m_s / (alpha + beta) (f_F / Q_m - f_x / Q_x)

Discrete time (eq. 6). With Psi(sigma) = D sigma and the equivalent control estimated from the
previous sample, f_eq(k-1) = f(k-1) - (sigma(k) - sigma(k-1)) / T (per unit gain), each channel
becomes an increment on the previously *applied* control::

    f_x(k) = f_x(k-1) - (lam_x / T) ((1 + D_x T) sigma_x(k) - sigma_x(k-1))
    f_F(k) = f_F(k-1) + (lam_F / T) ((1 + D_F T) sigma_F(k) - sigma_F(k-1))

(the sign of the f_F line follows sigma_F' = -f_F + d_F). ``lam = 1`` is eq. 6 exactly (one-step
deadbeat for a perfect model: sigma(k+1) = (1 - D T) sigma(k)); ``lam < 1`` trades that for
robustness to the unmodelled hand mass, the half-step lag of the encoder velocity and the wall.
Because eq. 18 is linear, the increments map to increments of f_m and f_s, and each side adds
its own increment to the force *it applied* at k-1 (clipped at its limit: the equivalent control
is estimated from what the actuator really did, which is also the anti-windup). That makes the
controller separable: the master half needs only the master observation (own signals fresh, the
slave's through the channel), the slave half only the slave observation; :class:`BilateralSMC`
is exactly the two halves side by side, and each half can play a PettingZoo agent.

Tuning (``docs/tuning_bilateral.md``): ``TUNED`` was searched on ``sponge`` and ``steel`` with
training seeds; the effective force-channel gain is
(alpha (m_h/T + b_h) + beta (b_e + k_e T/2)) / ((alpha + beta) Q_m), so Q_m is chosen for the
stiffest wall the controller should survive and lam_F keeps the loop stable for the softest.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from smc_gym.baselines.contact import _clip
from smc_gym.baselines.protocol import as_mask, check_scales
from smc_gym.bilateral import SIDE_OBS_DIM, SIDE_OBS_SCALE, BilateralNominal, decode_side
from smc_gym.params_base import require

SIDES = ("master", "slave")


@dataclass(frozen=True)
class BilateralSMCParams:
    """Bilateral SMC of eqs. 16-18, discrete-time as eq. 6 (see module docstring)."""

    Q_x: float = 1.0       # [1] weight of zeta_x' in sigma_x (eq. 16); scales out, kept for eq. 18
    C_x: float = 30.0      # [1/s] slope of the position manifold (eq. 16)
    D_x: float = 50.0      # [1/s] convergence rate of sigma_x, Psi = D_x sigma_x
    lam_x: float = 0.5     # [1] fraction of the one-step (eq. 6) gain in the position channel
    Q_m: float = 200.0     # [N s/m] damping of the force model Z_m (eq. 16), gain 1/Q_m (eq. 18)
    D_F: float = 50.0      # [1/s] convergence rate of sigma_F
    lam_F: float = 0.5     # [1] fraction of the one-step gain in the force channel
    m_h_hat: float = 0.25  # [kg] assumed hand mass added to the nominal master mass
    rho_F: float = 0.3     # [1] assumed ratio of environment to operator share of the force-
    #                        channel gain; schedules Q_m with alpha, beta (see docstring)
    #: f(k-1) of the increment law: False, the controller's own previous output; True, the
    #: applied previous action read from the observation (for residual hybrids,
    #: agents/residual.py).
    integrate_applied: bool = False

    def __post_init__(self) -> None:
        require(self, positive=("Q_x", "C_x", "Q_m"), nonnegative=("D_x", "D_F", "m_h_hat",
                                                                    "rho_F"))
        # lam < 0 flips a channel's sign: allowed on purpose (the tests show it is unstable)
        for name in ("lam_x", "lam_F"):
            if getattr(self, name) == 0:
                raise ValueError(f"{name} must be non-zero, got 0")


TUNED = BilateralSMCParams()
#: The untuned design: eq. 6 with its full one-step gain (lam = 1), no hand-mass allowance or
#: scheduling, Q_m = 400 N s/m ~ the operator's one-step impedance (m_h / T + b_h) / (1 + 1/4)
#: for alpha = beta = 1. Fine on ``free`` and ``sponge``, unstable on ``steel`` at 1 ms (tested):
#: the "naive controller" that makes ``steel`` a hard wall.
DEADBEAT = BilateralSMCParams(C_x=60.0, D_x=200.0, lam_x=1.0, Q_m=400.0, D_F=200.0, lam_F=1.0,
                              m_h_hat=0.0, rho_F=0.0)


#: The SMC re-tuned for the soft wall alone (the random search of
#: ``configs/tune/bilateral_smc_sponge.yaml``,
#: 400 candidates, training seeds 0-15; docs/tuning_bilateral.md): the same chance a learned
#: controller trained on ``sponge`` gets. It chatters on ``steel`` (force_nrmse ~0.74).
SPONGE = BilateralSMCParams(C_x=76.7, D_x=140.0, lam_x=0.255, Q_m=445.0, D_F=144.0, lam_F=0.942)


@dataclass(frozen=True)
class DOBParams:
    """Acceleration-based bilateral control with disturbance observers (4-channel, [ref 25, 30])."""

    kp: float = 3600.0    # [1/s^2] differential-mode (position) stiffness
    kv: float = 120.0     # [1/s] differential-mode damping (critical: 2 sqrt(kp))
    kf: float = 1.0       # [m/(s^2 N)] common-mode force gain, 1/kf = virtual mass [kg]
    g_dob: float = 300.0  # [rad/s] DOB cut-off

    def __post_init__(self) -> None:
        require(self, positive=("g_dob",), nonnegative=("kp", "kv", "kf"))


@dataclass(frozen=True)
class ForceReflectParams:
    """Naive position-force architecture: slave PD on the master position, master reflects f_e."""

    kp: float = 20000.0   # [N/m]
    kd: float = 200.0     # [N s/m]

    def __post_init__(self) -> None:
        require(self, nonnegative=("kp", "kd"))


@dataclass(frozen=True)
class ZeroParams:
    pass


def _view(side: str, s: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """One side's decoded observation -> master/slave signals as that side sees them."""
    if side == "master":
        return {"x_m": s["x_own"], "v_m": s["v_own"], "f_h": s["f_own"],
                "x_s": s["x_remote"], "v_s": s["v_remote"], "f_e": s["f_remote"],
                "alpha": s["alpha"], "beta": s["beta"]}
    return {"x_s": s["x_own"], "v_s": s["v_own"], "f_e": s["f_own"],
            "x_m": s["x_remote"], "v_m": s["v_remote"], "f_h": s["f_remote"],
            "alpha": s["alpha"], "beta": s["beta"]}


def _check_side(side: str) -> None:
    if side not in SIDES:
        raise ValueError(f"side must be one of {', '.join(SIDES)}, got {side!r}")


@njit(cache=True)
def smc_side_step(obs, obs_scale, master, scales, Q_x, C_x, D_x, lam_x, Q_m, D_F, lam_F,
                  rho_F, mass, f_max, T, integrate_applied, f, sigma_x, sigma_F, fresh, out):
    """One step of :class:`SMCSide` for every row of one side's observation ``obs`` (float64,
    the layout of ``SIDE_OBS_FIELDS``), in place: eqs. 16-18 in their discrete eq. 6 form (the
    module docstring), the gains scaled per env by ``scales`` (columns as
    ``SMCSide.SCHEDULED``) and each channel decoded with its scale ``obs_scale``
    (``SIDE_OBS_SCALE``). Writes ``f, sigma_x, sigma_F, fresh`` and ``out[i] = f / f_max``;
    the same float operations in the same order as the array expressions it replaces."""
    for i in range(obs.shape[0]):
        own_x, own_v, own_f = (obs[i, 0] * obs_scale[0], obs[i, 1] * obs_scale[1],
                               obs[i, 2] * obs_scale[2])
        rem_x, rem_v, rem_f = (obs[i, 3] * obs_scale[3], obs[i, 4] * obs_scale[4],
                               obs[i, 5] * obs_scale[5])
        a, b = obs[i, 6] * obs_scale[6], obs[i, 7] * obs_scale[7]
        if master:
            x_m, v_m, f_h, x_s, v_s, f_e = own_x, own_v, own_f, rem_x, rem_v, rem_f
        else:
            x_m, v_m, f_h, x_s, v_s, f_e = rem_x, rem_v, rem_f, own_x, own_v, own_f
        s_x = Q_x * (v_m - a * v_s) + (C_x * scales[i, 0]) * (x_m - a * x_s)
        s_F = f_h - b * f_e
        # first step of an episode: no previous sample, so sigma(k-1) = sigma(k)
        sx_prev = s_x if fresh[i] else sigma_x[i]
        sf_prev = s_F if fresh[i] else sigma_F[i]
        d_fx = -((lam_x * scales[i, 2]) / T) * ((1.0 + (D_x * scales[i, 1]) * T) * s_x
                                                  - sx_prev)                    # eq. 6, x
        d_fF = ((lam_F * scales[i, 5]) / T) * ((1.0 + (D_F * scales[i, 4]) * T) * s_F
                                                 - sf_prev)                     # eq. 6, F
        q_m = (Q_m * scales[i, 3]) * (a + rho_F * b) / (0.5 * (a + b) * (1.0 + rho_F))
        if master:                                                              # eq. 18
            d_f = mass / (a + b) * (b * d_fx / Q_x + a * d_fF / q_m)
        else:
            d_f = mass / (a + b) * (d_fF / q_m - d_fx / Q_x)
        f_prev = obs[i, 8] * obs_scale[8] * f_max if integrate_applied else f[i]
        f_new = _clip(f_prev + d_f, -f_max, f_max)
        f[i], sigma_x[i], sigma_F[i] = f_new, s_x, s_F
        fresh[i] = False
        out[i, 0] = f_new / f_max


@dataclass
class SMCSide:
    """One half (master or slave) of the bilateral SMC: acts on one side's observation (N, 9).

    Schedulable (``baselines.protocol.Schedulable``): C_x, D_x, lam_x, Q_m, D_F and lam_F may
    be scaled per env and per step by a gain-scheduling hybrid.
    """

    nominal: BilateralNominal
    side: str = "master"
    num_envs: int = 1
    params: BilateralSMCParams = field(default_factory=BilateralSMCParams)
    task: str = "bilateral"
    SCHEDULED = ("C_x", "D_x", "lam_x", "Q_m", "D_F", "lam_F")

    def __post_init__(self) -> None:
        _check_side(self.side)
        n = self.num_envs
        self._scales = np.ones((n, len(self.SCHEDULED)))
        self.f = np.zeros(n)        # force applied at k-1 [N]
        self.sigma_x = np.zeros(n)
        self.sigma_F = np.zeros(n)
        self._fresh = np.ones(n, dtype=bool)
        if self.side == "master":
            self.mass = self.nominal.m_m0 + self.params.m_h_hat
            self.f_max = self.nominal.f_max_m
        else:
            self.mass = self.nominal.m_s0
            self.f_max = self.nominal.f_max_s

    def schedule(self, scales: np.ndarray) -> None:
        self._scales = check_scales(scales, self.num_envs, self.SCHEDULED).copy()

    def _gain(self, name: str) -> np.ndarray:
        # a scale of exactly 1 leaves each product, hence every action, as it is unscheduled
        return getattr(self.params, name) * self._scales[:, self.SCHEDULED.index(name)]

    def reset(self, mask: np.ndarray | None = None) -> None:
        m = as_mask(mask, self.num_envs)
        self.f[m] = self.sigma_x[m] = self.sigma_F[m] = 0.0
        self._fresh[m] = True
        self._scales[m] = 1.0

    def q_m(self, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
        """Q_m scheduled with the scalings: ``Q_m (alpha + rho_F beta) / ((alpha + beta)
        (1 + rho_F) / 2)``, equal to ``Q_m`` at alpha = beta."""
        r = self.params.rho_F
        return self._gain("Q_m") * (alpha + r * beta) / (0.5 * (alpha + beta) * (1.0 + r))

    def act(self, obs: np.ndarray) -> np.ndarray:
        p = self.params
        obs = np.asarray(obs, dtype=np.float64)
        if obs.ndim != 2 or obs.shape != (self.num_envs, SIDE_OBS_DIM):
            raise ValueError(f"obs must have shape ({self.num_envs}, {SIDE_OBS_DIM}), got "
                             f"{obs.shape}")
        out = np.empty((self.num_envs, 1))
        smc_side_step(obs, SIDE_OBS_SCALE, self.side == "master", self._scales, p.Q_x, p.C_x,
                      p.D_x, p.lam_x, p.Q_m, p.D_F, p.lam_F, p.rho_F, self.mass, self.f_max,
                      self.nominal.control_dt, p.integrate_applied, self.f, self.sigma_x,
                      self.sigma_F, self._fresh, out)
        return out

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {"sigma_x": self.sigma_x.copy(), "sigma_F": self.sigma_F.copy()}


class _TwoSided:
    """A single-agent controller made of a master half and a slave half."""

    task = "bilateral"
    master: object
    slave: object

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.master.reset(mask)
        self.slave.reset(mask)

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        return np.concatenate([self.master.act(obs[:, :SIDE_OBS_DIM]),
                               self.slave.act(obs[:, SIDE_OBS_DIM:])], axis=1)

    def split(self) -> tuple[object, object]:
        """The (master, slave) halves, each usable as one PettingZoo agent's controller."""
        return self.master, self.slave


class BilateralSMC(_TwoSided):
    """The bilateral SMC of eqs. 16-18 on the single-agent env: both halves side by side.
    Schedulable like :class:`SMCSide`: the same scales go to both halves."""

    SCHEDULED = SMCSide.SCHEDULED

    def schedule(self, scales: np.ndarray) -> None:
        self.master.schedule(scales)
        self.slave.schedule(scales)

    def __init__(self, nominal: BilateralNominal, num_envs: int = 1,
                 params: BilateralSMCParams | None = None) -> None:
        self.nominal, self.num_envs = nominal, num_envs
        self.params = params or BilateralSMCParams()
        self.master = SMCSide(nominal, "master", num_envs, self.params)
        self.slave = SMCSide(nominal, "slave", num_envs, self.params)

    def diagnostics(self) -> dict[str, np.ndarray]:
        # the master's view: with no delay both halves compute the same manifolds
        return self.master.diagnostics()


@dataclass
class DOBSide:
    """One half of acceleration-based bilateral control with a disturbance observer.

    Acceleration references (same decoupling as eq. 18)::

        a_m - alpha a_s = -kp (x_m - alpha x_s) - kv (v_m - alpha v_s)   (differential mode)
        a_m + beta a_s  =  kf (f_h - beta f_e)                           (common mode)

    and f = m_n a_ref + d_hat, with the DOB d_hat = LPF_g[f + m_n g v] - m_n g v (first-order
    low-pass of cut-off g_dob, discretised exactly for a zero-order hold).
    """

    nominal: BilateralNominal
    side: str = "master"
    num_envs: int = 1
    params: DOBParams = field(default_factory=DOBParams)
    task: str = "bilateral"

    def __post_init__(self) -> None:
        _check_side(self.side)
        n = self.num_envs
        self.f = np.zeros(n)
        self.lpf = np.zeros(n)
        self.d_hat = np.zeros(n)
        self._fresh = np.ones(n, dtype=bool)
        master = self.side == "master"
        self.mass = self.nominal.m_m0 if master else self.nominal.m_s0
        self.f_max = self.nominal.f_max_m if master else self.nominal.f_max_s
        self._c = float(np.exp(-self.params.g_dob * self.nominal.control_dt))

    def reset(self, mask: np.ndarray | None = None) -> None:
        m = as_mask(mask, self.num_envs)
        self.f[m] = self.lpf[m] = self.d_hat[m] = 0.0
        self._fresh[m] = True

    def act(self, obs: np.ndarray) -> np.ndarray:
        p = self.params
        s = _view(self.side, decode_side(obs))
        a, b = s["alpha"], s["beta"]
        v_own = s["v_m"] if self.side == "master" else s["v_s"]
        mg = self.mass * p.g_dob
        z = self.f + mg * v_own
        self.lpf = np.where(self._fresh, mg * v_own, self._c * self.lpf + (1 - self._c) * z)
        self.d_hat = self.lpf - mg * v_own
        a_diff = -p.kp * (s["x_m"] - a * s["x_s"]) - p.kv * (s["v_m"] - a * s["v_s"])
        a_com = p.kf * (s["f_h"] - b * s["f_e"])
        if self.side == "master":
            a_ref = (b * a_diff + a * a_com) / (a + b)
        else:
            a_ref = (a_com - a_diff) / (a + b)
        self.f = np.clip(self.mass * a_ref + self.d_hat, -self.f_max, self.f_max)
        self._fresh[:] = False
        return (self.f / self.f_max)[:, None]

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {"d_hat": self.d_hat.copy()}


class BilateralDOB(_TwoSided):
    """Acceleration-based bilateral control with disturbance observers on both sides."""

    def __init__(self, nominal: BilateralNominal, num_envs: int = 1,
                 params: DOBParams | None = None) -> None:
        self.nominal, self.num_envs = nominal, num_envs
        self.params = params or DOBParams()
        self.master = DOBSide(nominal, "master", num_envs, self.params)
        self.slave = DOBSide(nominal, "slave", num_envs, self.params)

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {"d_hat_m": self.master.d_hat.copy(), "d_hat_s": self.slave.d_hat.copy()}


@dataclass
class BilateralForceReflect:
    """Position-force teleoperation: the slave tracks the master, the master reflects f_e.

    With the hand mass on the master it stays passive on every preset here (measured), but its
    position tracking is the loosest of all controllers.

    f_s = kp (x_m / alpha - x_s) + kd (v_m / alpha - v_s); f_m = -beta f_e_measured.
    """

    nominal: BilateralNominal
    num_envs: int = 1
    params: ForceReflectParams = field(default_factory=ForceReflectParams)
    task: str = "bilateral"

    def reset(self, mask: np.ndarray | None = None) -> None:
        as_mask(mask, self.num_envs)

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        sm = _view("master", decode_side(obs[:, :SIDE_OBS_DIM]))
        ss = _view("slave", decode_side(obs[:, SIDE_OBS_DIM:]))
        p, a = self.params, ss["alpha"]
        f_s = p.kp * (ss["x_m"] / a - ss["x_s"]) + p.kd * (ss["v_m"] / a - ss["v_s"])
        f_m = -sm["beta"] * sm["f_e"]
        return np.stack([np.clip(f_m / self.nominal.f_max_m, -1, 1),
                         np.clip(f_s / self.nominal.f_max_s, -1, 1)], axis=1)

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {}


@dataclass
class BilateralZero:
    """f_m = f_s = 0: the open-loop floor of every metric."""

    nominal: BilateralNominal
    num_envs: int = 1
    params: ZeroParams = field(default_factory=ZeroParams)
    task: str = "bilateral"

    def reset(self, mask: np.ndarray | None = None) -> None:
        as_mask(mask, self.num_envs)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros((np.asarray(obs).shape[0], 2))

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {}


#: Controllers that can play one PettingZoo agent: name -> (side class, default params).
SIDE_CONTROLLERS = {"smc": (SMCSide, TUNED), "dob": (DOBSide, DOBParams())}


def make_side_controller(name: str, side: str, nominal: BilateralNominal, num_envs: int = 1,
                         **overrides) -> SMCSide | DOBSide:
    """One half of a two-sided controller, for the PettingZoo agent ``side``."""
    from smc_gym.config import ConfigError, replace_fields

    if name not in SIDE_CONTROLLERS:
        raise ConfigError(f"unknown bilateral side controller {name!r}; accepted: "
                          f"{', '.join(SIDE_CONTROLLERS)}")
    _check_side(side)
    cls, params = SIDE_CONTROLLERS[name]
    params = replace_fields(params, overrides, what=f"{name} controller field")
    return cls(nominal=nominal, side=side, num_envs=num_envs, params=params)
