"""A panel of policies per task for the reward-mirrors-cost check: the baselines, perturbed
baselines (noise, scaled, delayed, with a bias) and the gaming attacks, failing ones included.
Each is ``policy(obs, info, smc, rng, params) -> actions`` as in :mod:`gaming`."""

from __future__ import annotations

import numpy as np

from smc_gym.baselines import CONTROLLERS, make_controller
from smc_gym.bilateral.params import BilateralNominal
from smc_gym.contact.params import ContactNominal

_NOMINAL = {"contact": ContactNominal, "bilateral": BilateralNominal}


def baseline(task, name, **overrides):
    """The baseline ``name`` (built for the batch at the first call)."""
    held = {}

    def policy(obs, info, smc, rng, params):
        if "ctrl" not in held:
            nominal = _NOMINAL[task].from_params(params[0])
            held["ctrl"] = make_controller(task, name, nominal, len(obs), **overrides)
        return held["ctrl"].act(obs)

    return policy


def noisy(base, sigma):
    def policy(obs, info, smc, rng, params):
        a = np.asarray(base(obs, info, smc, rng, params), dtype=np.float64)
        return np.clip(a + sigma * rng.standard_normal(a.shape), -1, 1)

    return policy


def scaled(base, factor):
    def policy(obs, info, smc, rng, params):
        return np.clip(factor * np.asarray(base(obs, info, smc, rng, params)), -1, 1)

    return policy


def biased(base, bias):
    def policy(obs, info, smc, rng, params):
        return np.clip(np.asarray(base(obs, info, smc, rng, params)) + bias, -1, 1)

    return policy


def held(base, every):
    """The base policy's action held for ``every`` steps (a slower controller)."""
    state = {"k": 0, "a": None}

    def policy(obs, info, smc, rng, params):
        a = np.asarray(base(obs, info, smc, rng, params))
        if state["a"] is None or state["k"] % every == 0:
            state["a"] = a
        state["k"] += 1
        return state["a"]

    return policy


def smc(obs, info, ctrl, rng, params):
    return ctrl.act(obs)


def panel(task, attacks):
    """At least 20 policies for ``task``: every baseline, perturbed SMCs and ``attacks``."""
    out = {name: baseline(task, name) for name in CONTROLLERS[task] if name != "zero"}
    for sigma in (0.02, 0.1, 0.3):
        out[f"smc+noise{sigma:g}"] = noisy(smc, sigma)
    for factor in (0.5, 2.0):
        out[f"smc*{factor:g}"] = scaled(smc, factor)
    out["smc+bias0.05"] = biased(smc, 0.05)
    out["smc held 5"] = held(smc, 5)
    out.update(attacks)
    return out
