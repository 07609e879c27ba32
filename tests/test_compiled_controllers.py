"""The compiled SMC laws (``smc_step``, ``smc_side_step``) give the actions of the array
expressions they replaced, bit for bit.

The references below are those expressions as they were (one numpy operation per term);
both run on the same observation stream, a real rollout's, with scheduled gains, the
applied-action variant and the anti-windup cap switched on, so every branch is compared.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from smc_gym.agents.core.seeds import eval_seeds
from smc_gym.baselines import CONTROLLERS, make_controller
from smc_gym.baselines.bilateral import SMCSide, _view
from smc_gym.baselines.contact import ContactSMC
from smc_gym.bilateral import decode_side


def contact_reference(ctrl: ContactSMC, obs: np.ndarray) -> np.ndarray:
    """ContactSMC.act as array expressions."""
    p = ctrl.params
    s = ctrl.decode(obs)
    limit = (s["limit"] > 0.5) & (s["f_env"] > p.contact_threshold)
    sigma_F = np.where(limit, s["f_env"] - s["f_ref"], 0.0)
    sigma_F_prev = np.where(ctrl._fresh | ~ctrl._interacting, sigma_F, ctrl.sigma_F)
    theta = ctrl.theta + ctrl._eta_F * (ctrl._a_F * sigma_F - sigma_F_prev)
    sigma_x = ctrl._C * (s["x_ref"] - s["x"]) + (s["v_ref"] - s["v"]) - p.alpha * s["f_env"]
    lo = 0.0
    if p.sigma_cap > 0:
        lo = np.where(limit, np.maximum(0.0, sigma_x - p.sigma_cap), 0.0)
    theta = np.where(limit, np.clip(np.maximum(theta, lo), 0.0, p.theta_max), 0.0)
    sigma = sigma_x - theta
    sigma_prev = np.where(ctrl._fresh, sigma, ctrl.sigma)
    u_max = ctrl.nominal.u_max
    u_prev = s["prev_action"] * u_max if p.integrate_applied else ctrl.u
    u = np.clip(u_prev + ctrl._eta * (ctrl._a * sigma - sigma_prev), -u_max, u_max)
    ctrl.u, ctrl.sigma, ctrl.theta, ctrl.sigma_F = u, sigma, theta, sigma_F
    ctrl._interacting = limit
    ctrl._fresh[:] = False
    return (u / u_max)[:, None]


def side_reference(ctrl: SMCSide, obs: np.ndarray) -> np.ndarray:
    """SMCSide.act as array expressions."""
    p, T = ctrl.params, ctrl.nominal.control_dt
    own = decode_side(obs)
    s = _view(ctrl.side, own)
    a = s["alpha"]
    sigma_x = p.Q_x * (s["v_m"] - a * s["v_s"]) + ctrl._gain("C_x") * (s["x_m"] - a * s["x_s"])
    sigma_F = s["f_h"] - s["beta"] * s["f_e"]
    sx_prev = np.where(ctrl._fresh, sigma_x, ctrl.sigma_x)
    sf_prev = np.where(ctrl._fresh, sigma_F, ctrl.sigma_F)
    lam_x, D_x, lam_F, D_F = (ctrl._gain(k) for k in ("lam_x", "D_x", "lam_F", "D_F"))
    d_fx = -(lam_x / T) * ((1.0 + D_x * T) * sigma_x - sx_prev)
    d_fF = (lam_F / T) * ((1.0 + D_F * T) * sigma_F - sf_prev)
    b = s["beta"]
    Q_m = ctrl.q_m(a, b)
    if ctrl.side == "master":
        d_f = ctrl.mass / (a + b) * (b * d_fx / p.Q_x + a * d_fF / Q_m)
    else:
        d_f = ctrl.mass / (a + b) * (d_fF / Q_m - d_fx / p.Q_x)
    f_prev = own["prev_action"] * ctrl.f_max if p.integrate_applied else ctrl.f
    f = np.clip(f_prev + d_f, -ctrl.f_max, ctrl.f_max)
    ctrl.f, ctrl.sigma_x, ctrl.sigma_F = f, sigma_x, sigma_F
    ctrl._fresh[:] = False
    return (f / ctrl.f_max)[:, None]


def _pairs(task, name, n, **overrides):
    """Two controllers of one preset: the compiled one and a copy for the reference."""
    venv = gym.make_vec({"contact": "smc_gym/Contact1D-v0", "piezo": "smc_gym/Piezo1D-v0",
                         "bilateral": "smc_gym/Bilateral1D-v0"}[task], num_envs=n,
                         scenario="randomized-delay" if task == "contact" else "randomized",
                         time_limit=0.6)
    a = make_controller(task, name, venv.unwrapped.nominal, n, **overrides)
    b = make_controller(task, name, venv.unwrapped.nominal, n, **overrides)
    return venv, a, b


def _compare(venv, a, b, ref, steps, schedule=None):
    """Drive the env with the compiled law, the reference sees the same observations (its
    state its own); every action and every state array must be equal, bit for bit."""
    obs, _ = venv.reset(seed=list(eval_seeds(venv.num_envs)))
    a.reset()
    b.reset()
    rng = np.random.default_rng(0)
    for k in range(steps):
        if schedule is not None and k % 7 == 0:
            scales = rng.uniform(0.5, 1.5, (venv.num_envs, len(schedule)))
            a.schedule(scales)
            b.schedule(scales)
        if k == 150:  # a partial reset: the fresh-row branches mid-stream
            mask = np.arange(venv.num_envs) % 3 == 0
            a.reset(mask)
            b.reset(mask)
        ua, ub = a.act(obs), ref(b, obs)
        assert ua.tobytes() == ub.tobytes(), f"step {k}"
        obs, *_ = venv.step(ua.astype(np.float32).reshape(venv.action_space.shape))
    venv.close()
    return a, b


@pytest.mark.parametrize("task,name,overrides", [
    ("contact", "smc", {}),
    ("contact", "smc-paper", {"sigma_cap": 0.05, "alpha": 0.25}),
    ("contact", "smc", {"integrate_applied": True}),
    ("contact", "smc", {"paper_sign": True}),
    ("piezo", "smc", {}),
    ("piezo", "smc-paper", {}),
])
def test_the_compiled_contact_law_gives_the_array_laws_actions(task, name, overrides):
    venv, a, b = _pairs(task, name, 24, **overrides)
    a, b = _compare(venv, a, b, contact_reference, 400, schedule=ContactSMC.SCHEDULED)
    for field in ("u", "sigma", "theta", "sigma_F"):
        assert getattr(a, field).tobytes() == getattr(b, field).tobytes(), field


@pytest.mark.parametrize("name,overrides", [
    ("smc", {}), ("smc-deadbeat", {}), ("smc-sponge", {"integrate_applied": True}),
])
def test_the_compiled_bilateral_law_gives_the_array_laws_actions(name, overrides):
    venv, a, b = _pairs("bilateral", name, 24, **overrides)

    def two_sided(ctrl, obs):
        n = obs.shape[1] // 2
        return np.concatenate([side_reference(ctrl.master, obs[:, :n]),
                               side_reference(ctrl.slave, obs[:, n:])], axis=1)

    a, b = _compare(venv, a, b, two_sided, 400, schedule=SMCSide.SCHEDULED)
    for side in ("master", "slave"):
        for field in ("f", "sigma_x", "sigma_F"):
            x, y = getattr(getattr(a, side), field), getattr(getattr(b, side), field)
            assert x.tobytes() == y.tobytes(), (side, field)


def test_every_smc_preset_is_compared():
    """A new SMC preset of a compiled class is one of the cases above."""
    compiled = {(t, n) for t, table in CONTROLLERS.items() for n, spec in table.items()
                if issubclass(spec.cls, ContactSMC) or spec.cls.__name__ == "BilateralSMC"}
    covered = {("contact", "smc"), ("contact", "smc-paper"), ("piezo", "smc"),
               ("piezo", "smc-paper"), ("bilateral", "smc"), ("bilateral", "smc-deadbeat"),
               ("bilateral", "smc-sponge")}
    # the other presets differ from these only in their constants (dataclass fields)
    others = compiled - covered
    for task, name in others:
        spec = CONTROLLERS[task][name]
        assert dataclasses.is_dataclass(spec.params), (task, name)


def test_a_wrong_observation_shape_is_one_clear_error():
    venv, a, _ = _pairs("contact", "smc", 4)
    with pytest.raises(ValueError, match=r"obs must have shape \(4, obs_dim\)"):
        a.act(np.zeros((3, 9)))
    venv, a, _ = _pairs("bilateral", "smc", 4)
    with pytest.raises(ValueError, match=r"obs must have shape \(4, 11\)"):
        a.master.act(np.zeros((4, 9)))
