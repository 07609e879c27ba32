"""``smc_gym/Contact1D-v0``: a 1-DOF mass tracking a reference against a moving obstacle."""

from __future__ import annotations

from typing import Any

import numpy as np

from smc_gym.contact import physics as ph
from smc_gym.contact.params import ContactNominal
from smc_gym.contact.scenarios import SCENARIOS
from smc_gym.contact.sim import ContactSim
from smc_gym.env_base import SimEnv, action_values, check_action

__all__ = ["Contact1DEnv", "action_values", "check_action", "render_frame"]


class Contact1DEnv(SimEnv):
    """Track a position reference with a 1-DOF mass that hits a moving obstacle.

    ## Description
    The plant of Sec. 3.2 (eq. 10) of Šabanović, "SMC Framework in Motion Control Systems":

        x' = v,    m(t) v' = K_t(t) u - F_dis(t) - F_fric - f_env

    with m(t) = 0.1 (1 + 0.25 cos 64.28 t) kg, K_t(t) = 0.64 (1 + 0.2 cos 128.28 t) N/unit,
    F_dis = 15 (1 + cos 4 pi t + sin 12 pi t) N, stiction/Stribeck friction (see
    :class:`~smc_gym.contact.params.ContactParams` for the reading of the paper's garbled text)
    and |u| <= 100. The mass tracks x_ref = 0.35 sin(2 pi t) m and runs into an obstacle at
    x_env = 0.15 (1 + 0.3 sin 8 pi t) m, which pushes back with
    f_env = max(0, 1000 (x - x_env) + 5 (v - v_env)) N while x > x_env. In force-limit scenarios
    the contact force should stay below f_ref = F0 (1 + 0.25 sin 10 pi t) N.

    ## Action space
    ``Box(-1, 1, (1,), float32)``; u = u_max * action, held over the control interval. Actions
    outside [-1, 1] are clipped and counted (``info["n_clipped"]``); a non-finite action raises
    ``ValueError``.

    ## Observation space
    ``Box(11,)`` float32, each entry a signal divided by its scale and clipped to +-100 (reached
    only by a diverging episode or extreme overrides):

    | idx | name | signal | scale |
    |---|---|---|---|
    | 0 | x | measured position (noise, delay) | 0.5 m |
    | 1 | v | measured velocity (noise, delay) | 5 m/s |
    | 2 | f_env | measured contact force (noise, delay, >= 0) | 100 N |
    | 3 | x_ref | position reference | 0.5 m |
    | 4 | v_ref | velocity reference | 5 m/s |
    | 5 | f_ref | force limit, 0 where none is active | 100 N |
    | 6 | limit | 1 when a force limit is active | 1 |
    | 7 | prev_action | action of the previous step | 1 |
    | 8 | e_x | x_ref - x (measured x) | 0.01 m |
    | 9 | e_v | v_ref - v (measured v) | 0.1 m/s |
    | 10 | e_f | f_ref - f_env (measured f_env), 0 where no limit is active | 10 N |

    The error channels 8-10 repeat what 0-5 carry, at a finer scale; they come last so that
    code reading the first eight by index or name is unaffected.

    ``smc_gym.contact.decode_observation`` turns an observation back into SI signals.

    ## Rewards
    The reward mirrors the benchmark's metrics: per step, with the scored errors ``(e_pos,
    exceed, deficit)`` of the step's true signals by ``smc_gym.metrics.contact_sample_errors``
    (the function the metrics aggregate) and the weights of ``ContactParams``::

        j = w_track H(e_pos / track_scale) + w_force H((exceed + deficit) / force_scale)
            + w_rate (a_k - a_{k-1})^2
        r = -min(j, step_cost_max)

    with H(q) = q^2 for |q| <= 1 and 2|q| - 1 beyond (a Huber cost: precise near the
    reference, still informative far from it; ``smc_gym.kernel.cost_term``).

    e_pos is x_ref - x where the reference is outside the obstacle, the distance to the
    obstacle surface off the obstacle when it is inside, an overshoot past x_ref in contact
    (all from t = 0.25 s); exceed = max(0, f_env - f_ref) in contact from
    t = 0; deficit = max(0, f_star - f_env) under a limit with the reference inside.
    So pressing into the obstacle or staying away both cost. On a failure step the reward is
    ``-step_cost_max (2 max_steps - k + 1)`` with k the step count after the step: the worst
    return the rest of the episode could have earned plus that of a whole episode, so ending
    an episode early never pays and failing never returns more than surviving (the cost's
    mirror: a failure costs ``smc_gym.metrics.failure_cost``, more than any surviving episode).
    Defaults: w_track = 1, track_scale = 0.01 m, w_force = 1, force_scale = 10 N, w_rate =
    0.01, step_cost_max = 100 (all configurable).

    ## Starting state
    x = x0 = 0 m, v = v0 = 0 m/s at t = 0 with the scenario's parameters sampled from
    ``np_random``; the episode's ``ContactParams`` are ``env.unwrapped.params`` after ``reset``
    (the scenario is ``.scenario``, what a controller may know ``.nominal``).

    ## Episode end
    Truncated at ``time_limit`` (2 s). Terminated on a failure (non-finite state or |x| >
    ``x_limit`` = 2 m), with ``info["failure"]`` the code saying why (its name is
    ``env.unwrapped.failures[code]``).

    ## Info
    The same keys at every step and at reset, each a number: the true signals ``t, x, v,
    x_ref, v_ref, x_env, f_env, f_ref, f_star, u`` (SI; ``f_ref`` is +inf where no limit is
    active; ``f_star`` = min(f_ref, k_env max(0, x_ref - x_env), max(0, K_t(t) u_max - F_dis(t)
    - F_c)), the force tracking would need capped at the limit and at what the actuator can
    deliver with the true parameters, always finite), ``clipped`` (this action was clipped),
    ``n_clipped`` (clipped actions so far) and ``failure`` (0 = none, else an index into
    ``failures``: 1 non-finite state, 2 left the workspace). A reset reports the first state,
    with ``clipped`` False and ``n_clipped`` and ``failure`` 0.

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns the frame of :func:`render_frame`.
    ``render_mode="human"``: the frame is drawn in a matplotlib window at reset and every
    ``1 / render_fps`` s of episode time (``metadata["render_fps"]`` = 50), paced to real time;
    without a display (Agg) it is drawn into the figure ``env.unwrapped.window`` only.
    ``close()`` closes the window.

    ## Arguments
    ``gym.make("smc_gym/Contact1D-v0", scenario="nominal", render_mode=None, **overrides)``:
    ``scenario`` is one of ``smc_gym.contact.SCENARIOS.names()``; any ``ContactParams`` field can
    be overridden by keyword, which pins it (it is then not sampled). Any other keyword is a
    ``TypeError`` worded as Python's (``... got an unexpected keyword argument 'foo'``).

    ## Version history
    * v0: initial release.
    """

    scenarios = SCENARIOS
    nominal_cls = ContactNominal
    sim_cls = ContactSim
    physics = ph
    act_dim = 1
    failures = ph.FAILURES

    def __init__(self, scenario: str = "nominal", render_mode: str | None = None,
                 **overrides: Any) -> None:
        super().__init__(scenario, render_mode, **overrides)

    @staticmethod
    def render_frame(sig: np.ndarray, params: Any) -> np.ndarray:
        return render_frame(sig)


def render_frame(sig: np.ndarray, width: int = 400, height: int = 120) -> np.ndarray:
    """RGB frame: the mass (blue), the obstacle (grey) and the reference (green tick)."""
    img = np.full((height, width, 3), 255, dtype=np.uint8)
    lo, hi = -0.5, 0.5

    def col(pos: float) -> int:
        return int(np.clip((pos - lo) / (hi - lo) * (width - 1), 0, width - 1))

    img[height // 2 + 20:height // 2 + 22, :] = 0  # ground
    img[20:height // 2 + 20, col(sig[ph.S_XENV]):] = (170, 170, 170)
    c = col(sig[ph.S_X])
    img[height // 2 - 10:height // 2 + 20, max(0, c - 8):c + 1] = (40, 90, 200)
    r = col(sig[ph.S_XREF])
    img[height // 2 + 22:height // 2 + 34, max(0, r - 1):r + 2] = (30, 160, 60)
    return img
