"""``smc_gym/Bilateral1D-v0``: master/slave bilateral teleoperation, one agent drives both."""

from __future__ import annotations

from typing import Any

import numpy as np

from smc_gym.bilateral import physics as ph
from smc_gym.bilateral.params import BilateralNominal, BilateralParams
from smc_gym.bilateral.scenarios import SCENARIOS
from smc_gym.bilateral.sim import BilateralSim
from smc_gym.env_base import SimEnv


class Bilateral1DEnv(SimEnv):
    """Bilateral control of a 1-DOF master/slave pair with an operator and a wall.

    ## Description
    The bilateral system of Sec. 3.4 of Šabanović, "SMC Framework in Motion Control Systems":
    two motors (the bench of Sec. 3.4 on a linear axis, m = 0.831 kg, |f| <= 85 N, friction;
    see :mod:`smc_gym.bilateral.params`). An operator holds the master: a hand impedance
    (m_h, b_h, k_h) = (0.5 kg, 20 N s/m, 500 N/m) pulled along an intended motion x_d(t) that
    approaches the wall, presses ``op_depth`` = 2 cm beyond it, holds and withdraws; it applies
    f_h = k_h (x_d - x_m) + b_h (x_d' - x_m') - m_h x_m''. The slave meets a wall at
    x_w = 4 cm: f_e = max(0, k_e (x_s - x_w) + b_e x_s') (``sponge`` 1e3 N/m, ``steel``
    1e6 N/m). The goal is transparency: x_m = alpha x_s and f_h = beta f_e, with f_h the force
    of the operator on the master and f_e the force of the slave on the wall, both positive
    towards the wall.

    ## Action space
    ``Box(-1, 1, (2,), float32)``: (f_m, f_s) = (f_max_m a[0], f_max_s a[1]) [N], held over the
    control interval. Actions outside [-1, 1] are clipped and counted (``info["n_clipped"]``);
    a non-finite action raises ``ValueError``.

    ## Observation space
    ``Box(low, high, (22,), float32)``: the master side's 11 entries followed by the slave
    side's 11 (the PettingZoo env gives each agent its own half). Each entry is a signal
    divided by its scale, clipped to +-100 (reached only by a diverging episode):

    | idx (master, slave) | name | signal | scale |
    |---|---|---|---|
    | 0, 11 | x_own | own encoder position (quantised) | 0.1 m |
    | 1, 12 | v_own | own velocity, backward difference of encoder positions over 1 step | 1 m/s |
    | 2, 13 | f_own | own force sensor (f_h on the master, f_e on the slave), noisy | 10 N |
    | 3, 14 | x_remote | other side's position, through the channel (delayed) | 0.1 m |
    | 4, 15 | v_remote | other side's velocity, delayed | 1 m/s |
    | 5, 16 | f_remote | other side's force, delayed | 10 N |
    | 6, 17 | alpha | position scaling | 1 |
    | 7, 18 | beta | force scaling | 1 |
    | 8, 19 | prev_action | this side's previous action | 1 |
    | 9, 20 | e_pos | x_m - alpha x_s from this side's measurements | 0.01 m |
    | 10, 21 | e_force | f_h - beta f_e from this side's measurements | 1 N |

    The error channels use what the side has: the master its own x_m, f_h and the slave's
    delayed x_s, f_e; the slave its own x_s, f_e and the master's delayed x_m, f_h. They have
    the same formula and sign on both sides, so one shared policy can act for either.

    What crosses the channel is each side's (x, v, f) measurement, ``delay_steps`` control
    steps late in each direction (0 by default). ``smc_gym.bilateral.decode_observation`` turns
    an observation back into SI signals.

    ## Rewards
    Per step, with J_x = w_pos H((x_m - alpha x_s) / (pos_tol pos_norm)) and J_F = w_force
    H((f_h - beta f_e) / (force_tol force_norm)) on the true signals, H(q) = q^2 for |q| <= 1
    and 2|q| - 1 beyond (``smc_gym.kernel.cost_term``), and the episode's fixed normalisers
    pos_norm = |alpha x_w + op_depth| (the commanded travel) and force_norm = k_h |op_depth|
    (the nominal operator force; ``smc_gym.bilateral.params.normalisers``), the ones the
    metrics divide by: the reward weighs the two errors as the episode ``cost`` does::

        r = -min(J_x + J_F + w_rate (da_m^2 + da_s^2), step_cost_max)

    (``info["reward_master"]`` and ``info["reward_slave"]`` are the PettingZoo agents'
    rewards, ``-min(J_F + w_shared J_x + w_rate da_m^2, step_cost_max)`` for the master and
    ``-min(J_x + w_shared J_F + w_rate da_s^2, step_cost_max)`` for the slave). On a failure
    step every reward is ``-step_cost_max (2 max_steps - k + 1)``, k the step count after the
    step: the worst return the rest of the episode could have earned plus that of a whole
    episode, so failing never pays. Defaults: w_pos = w_force = 1, pos_tol = force_tol = 0.1
    (6 mm and 1 N on ``sponge``, where one cost unit is 0.6 mm and 0.1 N), w_rate = 0.01,
    w_shared = 0.5, step_cost_max = 100 (all configurable).

    ## Starting state
    Both devices at rest at x = 0, the operator at x_d = 0, at t = 0; the scenario's
    parameters are sampled from ``np_random``; the episode's ``BilateralParams`` are
    ``env.unwrapped.params`` after ``reset`` (also ``.scenario`` and ``.nominal``).

    ## Episode end
    Truncated at ``time_limit`` (3.6 s). Terminated on a failure (non-finite state, |x| >
    ``x_limit`` = 0.5 m or |v| > ``v_limit`` = 5 m/s), with ``info["failure"]`` the code saying
    why (its name is ``env.unwrapped.failures[code]``).

    ## Info
    The same keys at every step and at reset, each a number: the true signals ``t, x_m, v_m,
    x_s, v_s, x_d, f_h, f_e, u_m, u_s`` (SI; u_m, u_s are the applied actuator forces),
    ``reward_master`` and ``reward_slave`` (the agents' rewards), ``clipped``, ``n_clipped`` and
    ``failure`` (0 = none, else an index into ``failures``: 1 non-finite state, 2 left the
    workspace, 3 over-speed). A reset reports the first state, with ``clipped`` False and the
    rewards, ``n_clipped`` and ``failure`` 0.

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns the frame of :func:`render_frame`.
    ``render_mode="human"``: the frame is drawn in a matplotlib window at reset and every
    ``1 / render_fps`` s of episode time (``metadata["render_fps"]`` = 50), paced to real time;
    without a display (Agg) it is drawn into the figure ``env.unwrapped.window`` only.
    ``close()`` closes the window.

    ## Arguments
    ``gym.make("smc_gym/Bilateral1D-v0", scenario="sponge", render_mode=None, **overrides)``:
    ``scenario`` is one of ``smc_gym.bilateral.SCENARIOS.names()``; any ``BilateralParams``
    field can be overridden by keyword, which pins it. Any other keyword is a ``TypeError``
    worded as Python's (``... got an unexpected keyword argument 'foo'``).

    ## Version history
    * v0: initial release.
    """

    scenarios = SCENARIOS
    nominal_cls = BilateralNominal
    sim_cls = BilateralSim
    physics = ph
    act_dim = 2
    failures = ph.FAILURES
    reward_column = ph.R_GYM
    reward_keys = (("reward_master", ph.R_MASTER), ("reward_slave", ph.R_SLAVE))

    def __init__(self, scenario: str = "sponge", render_mode: str | None = None,
                 **overrides: Any) -> None:
        super().__init__(scenario, render_mode, **overrides)

    @staticmethod
    def render_frame(sig: np.ndarray, params: Any) -> np.ndarray:
        return render_frame(sig, params)


def render_frame(sig: np.ndarray, params: BilateralParams, width: int = 400,
                 height: int = 160) -> np.ndarray:
    """RGB frame: master (top, blue) with the operator target (green), slave (bottom, orange)
    with the wall (grey)."""
    img = np.full((height, width, 3), 255, dtype=np.uint8)
    lo, hi = -0.05, 0.15

    def col(pos: float) -> int:
        return int(np.clip((pos - lo) / (hi - lo) * (width - 1), 0, width - 1))

    top, bot = height // 4, 3 * height // 4
    c = col(sig[ph.S_XM])
    img[top - 12:top + 12, max(0, c - 6):c + 1] = (40, 90, 200)
    d = col(sig[ph.S_XD])
    img[top + 14:top + 24, max(0, d - 1):d + 2] = (30, 160, 60)
    if params.wall:
        img[bot - 20:bot + 20, col(params.x_w):] = (170, 170, 170)
    c = col(sig[ph.S_XS])
    img[bot - 12:bot + 12, max(0, c - 6):c + 1] = (220, 120, 30)
    return img
