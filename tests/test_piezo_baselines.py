"""The paper's SMC on the piezo task: Fig. 5's position and force tracking with targets that
broken controllers fail, the presets' constants, the shared law, the hybrids' bit-for-bit
identities and the reward's ranking against the cost."""

import gymnasium as gym
import numpy as np
import pytest
from scipy import stats

from smc_gym.agents.core.rollout import rollout_batched, run_episode
from smc_gym.baselines import CONTROLLERS, Schedulable, make_controller
from smc_gym.baselines.contact import ContactSMC
from smc_gym.baselines.piezo import PAPER, REFERENCE, PiezoSMC, deadbeat_gain
from smc_gym.piezo.params import PiezoNominal, PiezoParams
from smc_gym.tasks import TASK_SPECS

#: Fig. 5 as targets: away from the load cell the stack tracks x_r; where tracking x_r would
#: press more than F_r, the force tracks F_r (after a settling window from each transition)
POSITION_RMS = 20e-9   # [m] RMS(x_ref - x) out of contact
FORCE_RMS = 1.0        # [N] RMS(f_env - F_r) in force tracking
SETTLE = 0.5           # [s] after the start and after each switch into force tracking


def fig5_errors(traj):
    """(position RMS out of contact [m], force RMS in force tracking [N], number of switches
    between the two)."""
    s, p = traj.signals, traj.meta["params"]
    t, f_ref = s["t"], p["force_limit"]
    wants_force = p["k_load"] * (s["x_ref"] - p["x_load"]) > f_ref  # tracking x_r would exceed
    free = s["x_ref"] < p["x_load"]
    switch = np.flatnonzero(np.diff(wants_force.astype(int)) == 1) + 1
    settled = t >= SETTLE
    for k in switch:
        settled &= ~((t >= t[k]) & (t < t[k] + SETTLE))
    pos = s["x_ref"][free & settled] - s["x"][free & settled]
    force = s["f_env"][wants_force & settled] - f_ref
    n_switch = int(np.abs(np.diff(wants_force.astype(int))).sum())
    return _rms(pos), _rms(force), n_switch


def _rms(a):
    return float(np.sqrt(np.mean(a * a))) if a.size else np.inf


def meets_fig5(traj, switches: int = 2) -> bool:
    """The targets, with at least ``switches`` transitions (2 in a whole period)."""
    pos, force, n_switch = fig5_errors(traj)
    return (pos < POSITION_RMS and force < FORCE_RMS and n_switch >= switches
            and not traj.meta["failure"])


@pytest.mark.parametrize("scenario", ["paper", "paper-limit21.5"])
def test_the_papers_smc_tracks_position_and_both_force_references(scenario):
    traj = run_episode("piezo", "smc-paper", scenario, 0)
    pos, force, n_switch = fig5_errors(traj)
    print(f"{scenario}: position RMS {pos * 1e9:.1f} nm, force RMS {force:.3f} N, "
          f"{n_switch} switches")
    assert meets_fig5(traj), (pos, force, n_switch)
    assert traj.metrics()["track_rmse"] < 2e-8


@pytest.mark.parametrize("controller,overrides", [
    ("zero", {}),                       # open loop at mid-range
    ("smc-paper", {"eta_F": 0.0}),      # the force loop off: it presses to the position reference
    ("smc-paper", {"C": 800.0, "lam": 0.02}),  # a far too slow position loop
], ids=["zero", "no-force-loop", "slow"])
def test_broken_controllers_fail_the_fig5_targets(controller, overrides):
    traj = run_episode("piezo", controller, "paper", 0, {"time_limit": 5.0}, overrides or None)
    assert not meets_fig5(traj, switches=1), fig5_errors(traj)


def test_the_reference_smc_meets_the_targets_at_both_rates():
    for scenario in ("paper", "nominal", "nominal-limit21.5"):
        env = {"time_limit": 5.0} if scenario == "paper" else None
        traj = run_episode("piezo", "smc", scenario, 0, env)
        assert meets_fig5(traj, switches=1 if env else 2), (scenario, fig5_errors(traj))


def test_the_reference_smc_holds_on_the_training_and_held_out_distributions():
    for scenario in ("randomized", "heldout"):
        trajs = rollout_batched("piezo", "smc", scenario, list(range(8)))
        m = [t.metrics() for t in trajs]
        assert not any(x["failed"] for x in m)
        assert max(x["track_rmse"] for x in m) < 5e-8, scenario
        assert np.mean([x["cost"] for x in m]) < 1.0, scenario
        zero = [t.metrics()["cost"] for t in rollout_batched("piezo", "zero", scenario,
                                                               list(range(8)))]
        assert np.mean(zero) > 10 * np.mean([x["cost"] for x in m])


def test_the_papers_full_one_step_gain_chatters_at_the_rl_rate():
    # D T = 2.5 at 1 kHz: the paper's constants belong to its T = 1e-4 s
    traj = run_episode("piezo", "smc-paper", "nominal", 0)
    m = traj.metrics()
    assert m["u_hf"] > 0.5 and m["track_rmse"] > 1e-6 and not meets_fig5(traj)


def test_presets_carry_the_papers_constants_in_si_units():
    assert (PAPER.C, PAPER.D, PAPER.D_F) == (800.0, 2500.0, 1900.0)
    assert PAPER.eta_F == pytest.approx(0.25e-6)  # 0.25 um/(s N)
    assert PAPER.lam == 1.0 and PAPER.eta == 0.0
    assert REFERENCE == PAPER.__class__(**{**PAPER.__dict__, "lam": 0.3})
    assert set(CONTROLLERS["piezo"]) >= {"smc", "smc-paper", "zero"}
    assert TASK_SPECS["piezo"].reference == "smc"


def test_eta_is_a_fraction_of_eq6s_one_step_gain_from_the_nominal_model():
    nominal = PiezoNominal.from_params(PiezoParams(control_dt=1e-4, sim_dt=1e-5))
    ctrl = make_controller("piezo", "smc", nominal)
    assert isinstance(ctrl, PiezoSMC) and isinstance(ctrl, ContactSMC)  # one law
    assert ctrl.eta == pytest.approx(0.3 * 1e-4 / (nominal.d_eff * (1 + 800 * 1e-4)))
    assert deadbeat_gain(nominal, 800.0) == pytest.approx(1e-4 / (0.4e-6 * 1.08))
    assert make_controller("piezo", "smc", nominal, eta=123.0).eta == 123.0


def test_the_smc_is_schedulable_and_batched():
    nominal = PiezoNominal.from_params(PiezoParams())
    ctrl = make_controller("piezo", "smc", nominal, num_envs=3)
    assert isinstance(ctrl, Schedulable) and ctrl.SCHEDULED == ("C", "D", "eta", "D_F", "eta_F")
    rng = np.random.default_rng(0)
    singles = [make_controller("piezo", "smc", nominal) for _ in range(3)]
    env = gym.make_vec("smc_gym/Piezo1D-v0", num_envs=3, scenario="randomized")
    obs, _ = env.reset(seed=1)
    for _ in range(50):
        a = ctrl.act(obs)
        b = np.concatenate([c.act(obs[i:i + 1]) for i, c in enumerate(singles)])
        assert np.array_equal(a, b)
        obs = env.step((a + rng.normal(0, 0.01, a.shape)).astype(np.float32))[0]


@pytest.mark.parametrize("kind", ["Residual", "Scheduled"])
def test_a_zero_hybrid_is_the_smc_bit_for_bit(kind):
    env = gym.make(f"smc_gym/Piezo1D{kind}-v0", time_limit=0.3)
    env.reset(seed=3)
    us, done = [], False
    while not done:
        _, _, term, trunc, info = env.step(np.zeros(env.action_space.shape, np.float32))
        us.append(info["u"])
        done = term or trunc
    ref = run_episode("piezo", "smc", "nominal", 3, {"time_limit": 0.3})
    assert np.array(us).tobytes() == ref.signals["u"].tobytes()
    venv = gym.make_vec(f"smc_gym/Piezo1D{kind}-v0", num_envs=2, time_limit=0.3)
    venv.reset(seed=[3, 4])
    info = venv.step(np.zeros((2, *env.action_space.shape), np.float32))[4]
    assert info["u"][0] == ref.signals["u"][0]


def test_ranking_by_return_agrees_with_ranking_by_cost():
    panel = [("smc", {}), ("smc-paper", {}), ("zero", {}), ("smc", {"eta_F": 0.0}),
             ("smc", {"lam": 0.05}), ("smc", {"D_F": 300.0}), ("smc", {"C": 100.0}),
             ("smc", {"lam": 0.6})]
    returns, costs = [], []
    for name, kw in panel:
        traj = run_episode("piezo", name, "nominal", 0, {"time_limit": 4.0}, kw or None)
        returns.append(traj.meta["return"])
        costs.append(traj.metrics()["cost"])
    rho = stats.spearmanr(returns, [-c for c in costs]).statistic
    print(list(zip([n for n, _ in panel], returns, costs)))
    assert rho >= 0.9
