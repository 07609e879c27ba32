"""``smc_gym/Piezo1D-v0``: a PZT stack tracking a position reference against a load cell."""

from __future__ import annotations

from typing import Any

import numpy as np

from smc_gym.env_base import SimEnv
from smc_gym.piezo import physics as ph
from smc_gym.piezo.params import PiezoNominal
from smc_gym.piezo.scenarios import SCENARIOS
from smc_gym.piezo.sim import PiezoSim

__all__ = ["Piezo1DEnv", "render_frame"]


class Piezo1DEnv(SimEnv):
    """Track a position reference with a hysteretic piezo stack that presses a load cell.

    ## Description
    The hardware experiment of Sec. 3.2 (Figs. 4-5) of Šabanović, "SMC Framework in Motion
    Control Systems": a Piezomechanik PSt150/5/60 stack (60 um, 800 N, 150 V) on an SVR150/3
    amplifier presses a load cell. The paper gives no plant model; ours
    (:mod:`smc_gym.piezo.physics`, every constant and its source in
    :class:`~smc_gym.piezo.params.PiezoParams`) is the electromechanical model of Goldfarb &
    Celanovic with a Prandtl-Ishlinskii hysteresis H and a creep element z::

        m x'' + b x' + k x = k d_eff (H[V] + z) - f_env
        f_env = max(0, k_load (x - x_load) + b_load x')  while x > x_load

    with the stack voltage V the output of a current-limited amplifier (first-order lag,
    slew-rate limit, range -30..150 V). The stack tracks x_ref = 20 + cos(0.5 t) um; the load
    cell sits at x_load = 19.5 um, so near the reference's maximum the stack presses it, and the
    contact force should stay below the force reference f_ref (11.5 or 21.5 N in the paper):
    position tracking, then force tracking, then position tracking again (Fig. 5).

    ## Action space
    ``Box(-1, 1, (1,), float32)``: the amplifier command ``V_cmd = v_mid + v_half * action``
    (-30 V at -1, 60 V at 0, 150 V at +1 with the defaults), held over the control interval.
    Actions outside [-1, 1] are clipped and counted (``info["n_clipped"]``); a non-finite action
    raises ``ValueError``.

    ## Observation space
    ``Box(11,)`` float32, each entry a signal divided by its scale and clipped to +-100. The
    names and order are the contact task's, so a controller that reads by name
    (``smc_gym.piezo.decode_observation``) serves both:

    | idx | name | signal | scale |
    |---|---|---|---|
    | 0 | x | measured position (noise, 16-bit quantisation, delay) | 50 um |
    | 1 | v | backward difference of measured positions over control_dt | 1 mm/s |
    | 2 | f_env | measured load-cell force (noise, quantisation, delay, >= 0) | 50 N |
    | 3 | x_ref | position reference | 50 um |
    | 4 | v_ref | velocity reference | 1 mm/s |
    | 5 | f_ref | force reference, 0 where none is active | 50 N |
    | 6 | limit | 1 when a force reference is active | 1 |
    | 7 | prev_action | action of the previous step | 1 |
    | 8 | e_x | x_ref - x (measured x) | 1 um |
    | 9 | e_v | v_ref - v (measured v) | 0.1 mm/s |
    | 10 | e_f | f_ref - f_env (measured), 0 where no reference is active | 5 N |

    ## Rewards
    The contact task's, from the same per-sample errors
    (:func:`smc_gym.metrics.contact_sample_errors`, the load cell as the obstacle)::

        j = w_track H(e_pos / track_scale) + w_force H((exceed + deficit) / force_scale)
            + w_rate (a_k - a_{k-1})^2,        r = -min(j, step_cost_max)

    with H the Huber-type cost of ``smc_gym.kernel.cost_term``; e_pos is x_ref - x where the
    reference is off the load cell, the distance to its surface off it when the reference is
    inside, an overshoot past x_ref in contact (from t = 0.25 s);
    exceed = max(0, f_env - f_ref) in contact from t = 0; deficit = max(0, f_star - f_env) under
    a force reference with the reference inside the load cell. A failure step pays
    ``-step_cost_max (2 max_steps - k + 1)``. Defaults: track_scale = 0.1 um, force_scale =
    1 N, w_rate = 0.01, step_cost_max = 100. ``smc_gym.piezo.metrics.piezo_metrics`` is the
    episode's cost built from the same terms.

    ## Starting state
    At rest with the amplifier at the command of action 0 (v_mid = 60 V) held until everything
    settled: the hysteresis on its virgin ascending branch from 0 V, the creep settled, the
    stack at its static equilibrium (against the load cell with the defaults: x = 20.6 um,
    pressing 22 N). So a controller that starts from action 0 (as the SMC's increment law does)
    starts without a jump. t = 0, with the scenario's parameters sampled from ``np_random``; the
    episode's ``PiezoParams`` are ``env.unwrapped.params`` after ``reset`` (the scenario is
    ``.scenario``, what a controller may know ``.nominal``, a
    :class:`~smc_gym.piezo.params.PiezoNominal`).

    ## Episode end
    Truncated at ``time_limit`` (one period of the reference, 12.566 s; 4 s windows in
    ``randomized`` and ``heldout``). Terminated on a failure (non-finite state or |x| >
    ``x_limit`` = 200 um), with ``info["failure"]`` the code (names in
    ``env.unwrapped.failures``).

    ## Info
    The same keys at every step and at reset, each a number: the true signals ``t, x, v, x_ref,
    v_ref, x_env, f_env, f_ref, f_star, u, v_stack`` (SI; ``x_env`` the load-cell surface,
    ``f_ref`` +inf where no force reference is active, ``f_star`` the force tracking would need
    capped at the reference and at what the stack can press, ``u`` the amplifier command and
    ``v_stack`` its output [V]), ``clipped``, ``n_clipped`` and ``failure``.

    ## Rendering
    ``render_mode="rgb_array"``: the frame of :func:`render_frame`; ``"human"``: that frame in a
    matplotlib window (see ``smc_gym.env_base.SimEnv``).

    ## Arguments
    ``gym.make("smc_gym/Piezo1D-v0", scenario="nominal", render_mode=None, **overrides)``:
    ``scenario`` is one of ``smc_gym.piezo.SCENARIOS.names()``; any ``PiezoParams`` field can be
    overridden by keyword, which pins it. Any other keyword is a ``TypeError`` worded as
    Python's.

    ## Version history
    * v0: initial release.
    """

    scenarios = SCENARIOS
    nominal_cls = PiezoNominal
    sim_cls = PiezoSim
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
    """RGB frame: the stack (blue) from its base, the load cell (grey) and the reference
    (green tick), over 0-30 um."""
    img = np.full((height, width, 3), 255, dtype=np.uint8)
    lo, hi = 0.0, 30e-6

    def col(pos: float) -> int:
        return int(np.clip((pos - lo) / (hi - lo) * (width - 1), 0, width - 1))

    mid = height // 2
    img[mid + 20:mid + 22, :] = 0  # base line
    img[20:mid + 20, col(sig[ph.S_XENV]):] = (170, 170, 170)
    img[mid - 10:mid + 10, :col(sig[ph.S_X]) + 1] = (40, 90, 200)
    r = col(sig[ph.S_XREF])
    img[mid + 22:mid + 34, max(0, r - 1):r + 2] = (30, 160, 60)
    return img
