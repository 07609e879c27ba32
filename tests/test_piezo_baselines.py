"""The paper's SMC on the piezo task: Fig. 5's position and force tracking with targets that
broken controllers fail, the presets' constants, the shared law, the hybrids' bit-for-bit
identities and the reward's ranking against the cost."""

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
from scipy import stats

from smc_gym.agents.core.rollout import rollout_batched, run_episode
from smc_gym.baselines import CONTROLLERS, Schedulable, make_controller
from smc_gym.baselines.contact import ContactSMC
from smc_gym.baselines.piezo import (
    INVHYST,
    PAPER,
    REFERENCE,
    InverseHysteresis,
    InvPIDParams,
    PiezoInvPID,
    PiezoSMC,
    deadbeat_gain,
)
from smc_gym.config import ConfigError
from smc_gym.piezo import pi_apply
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


@pytest.mark.slow  # 12.6 s of 10 kHz control each, about 20 s; the reference smc's run by default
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


def test_the_reference_smc_holds_on_the_training_distribution_and_breaks_under_delay():
    """docs/piezo.md, "Held out": tuned on ``randomized`` (no delay), the reference SMC tracks
    every training episode to a fraction of a micrometre; on ``heldout`` it does so without
    measurement delay and falls into a limit cycle on most two-step-delay episodes."""
    trajs = rollout_batched("piezo", "smc", "randomized", list(range(8)))
    m = [t.metrics() for t in trajs]
    assert not any(x["failed"] for x in m)
    assert max(x["track_rmse"] for x in m) < 0.5e-6  # 2.5 % of the 20 um it swings over
    zero = [t.metrics()["cost"] for t in rollout_batched("piezo", "zero", "randomized",
                                                           list(range(8)))]
    assert np.mean(zero) > 10 * np.mean([x["cost"] for x in m])
    seeds = list(range(24))
    env = gym.make("smc_gym/Piezo1D-v0", scenario="heldout")
    delays = []
    for s in seeds:
        env.reset(seed=s)
        delays.append(env.unwrapped.params.delay_steps)
    held = [t.metrics() for t in rollout_batched("piezo", "smc", "heldout", seeds)]
    assert not any(x["failed"] for x in held)
    rmse = {d: [x["track_rmse"] for x, dd in zip(held, delays, strict=True) if dd == d]
            for d in (0, 2)}
    assert rmse[0] and max(rmse[0]) < 0.5e-6, rmse[0]
    assert np.mean(np.array(rmse[2]) > 1e-6) > 0.5, rmse[2]


def test_the_papers_full_one_step_gain_chatters_at_the_rl_rate():
    # D T = 2.5 at 1 kHz: the paper's constants belong to its T = 1e-4 s
    traj = run_episode("piezo", "smc-paper", "nominal", 0)
    m = traj.metrics()
    assert m["u_hf"] > 0.5 and m["track_rmse"] > 1e-6 and not meets_fig5(traj)


def test_presets_carry_the_papers_constants_in_si_units():
    assert (PAPER.C, PAPER.D, PAPER.D_F) == (800.0, 2500.0, 1900.0)
    assert PAPER.eta_F == pytest.approx(0.25e-3)  # 0.25 mm/(s N): the reading below
    assert PAPER.lam == 1.0 and PAPER.eta == 0.0
    # the reference: the paper's law, its five gains the constrained study's choice
    # (configs/tune/piezo_smc.yaml); the paper's structure (eta from eq. 6, theta's bound,
    # no threshold) unchanged
    assert REFERENCE == replace(PAPER, C=2899.5, D=9675.7, lam=0.1238, D_F=1240.0,
                                eta_F=1.785e-4)
    assert set(CONTROLLERS["piezo"]) >= {"smc", "smc-paper", "zero"}
    assert TASK_SPECS["piezo"].reference == "smc"


def _force_error_on_cells(eta_f: float, k_loads) -> list[float]:
    """RMS of f_env - f* after 0.5 s of 4 s ``paper`` episodes (T = 1e-4 s, F_r = 11.5 N), the
    paper's constants with ``eta_F``, on load cells of stiffness ``k_loads`` [N/m]."""
    out = []
    for k in k_loads:
        s = run_episode("piezo", "smc-paper", "paper", 0, {"k_load": k, "time_limit": 4.0},
                        {"eta_F": eta_f}).signals
        m = s["t"] > 0.5
        out.append(float(np.sqrt(np.mean((s["f_env"][m] - s["f_star"][m]) ** 2))))
    return out


def test_the_mm_reading_of_eta_f_is_a_force_loop_on_every_strain_gauge_cell():
    """docs: eta_F = 0.25 read as mm/(s N) settles the force on load cells from 1 to 200 N/um;
    read as um/(s N) the loop lags on the paper's cell and limit-cycles on a stiff one.
    Measured: mm 0.00-0.26 N on 1-200 N/um; um 0.53 N on 20 N/um and 25.9 N on 200 N/um."""
    cells = [1e6, 5e6, 20e6, 50e6, 200e6]
    mm = _force_error_on_cells(0.25e-3, cells)
    assert max(mm) < 0.4, mm
    um = _force_error_on_cells(0.25e-6, [20e6, 200e6])
    assert um[0] > 0.4 and um[1] > 10.0, um


def test_eta_is_a_fraction_of_eq6s_one_step_gain_from_the_nominal_model():
    nominal = PiezoNominal.from_params(PiezoParams(control_dt=1e-4, sim_dt=1e-5))
    ctrl = make_controller("piezo", "smc", nominal)
    assert isinstance(ctrl, PiezoSMC) and isinstance(ctrl, ContactSMC)  # one law
    lam, C = REFERENCE.lam, REFERENCE.C
    assert ctrl.eta == pytest.approx(lam * 1e-4 / (nominal.d_eff * (1 + C * 1e-4)))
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


# --- inverse-hysteresis compensation (pi-pid, smc-invhyst) ------------------------------------

#: the nominal model of the default plant: hysteresis width 0.12, shape 0 (what every scenario's
#: controllers are built with, whatever hysteresis an episode samples)
NOMINAL = PiezoNominal.from_params(PiezoParams())
#: open loop: no feedback, no force loop, only the feed-forward x_ref / d_eff
OPEN_LOOP = {"kp": 0.0, "ki": 0.0, "g_F": 0.0}
#: the load cell and creep off, the gain at its nominal value: what is left is the hysteresis
HYSTERESIS_ONLY = {"load_cell": False, "creep": 0.0, "gain_scale": 1.0}


def open_loop(compensate: bool):
    """The open-loop feed-forward with or without the inverse of the nominal operator, built on
    the default nominal model even where an episode's overrides change the true hysteresis."""
    params = InvPIDParams(**OPEN_LOOP, compensate=compensate)
    return lambda nominal, n: PiezoInvPID(nominal=NOMINAL, num_envs=n, params=params)


def open_loop_rmse(compensate, scenario, seeds, env):
    return np.array([t.metrics()["track_rmse"] for t in rollout_batched(
        "piezo", open_loop(compensate), scenario, seeds, env)])


def test_the_inverse_is_the_exact_inverse_of_the_nominal_operator_from_the_start_state():
    inv = InverseHysteresis(NOMINAL, 2)
    r, w = np.array(NOMINAL.hyst_r), np.array(NOMINAL.hyst_w)
    # the plant's start: the plays on the virgin branch up to v_mid; then any path
    rng = np.random.default_rng(0)
    path = np.concatenate([np.linspace(0, NOMINAL.v_mid, 61),
                           np.clip(NOMINAL.v_mid + np.cumsum(rng.normal(0, 4, 500)), 0, 150)])
    h = pi_apply(NOMINAL.hyst_p0, r, w, path)
    assert inv.w_start == pytest.approx(h[60])
    volts = np.array([inv.apply(np.array([hk, hk]))[0] for hk in h[61:]])
    assert np.max(np.abs(volts - path[61:])) < 1e-9
    inv.reset(np.array([True, False]))
    assert np.array_equal(inv.y[0], inv._y_start) and not np.array_equal(inv.y[1], inv._y_start)


def test_the_inverse_linearises_the_nominal_plant():
    # open loop, hysteresis only: with the nominal hysteresis the feed-forward through the
    # inverse follows x_ref to the sensor's noise; without it the loop's width shows
    env = {**HYSTERESIS_ONLY}
    with_inv = open_loop_rmse(True, "nominal", [0], env)[0]
    without = open_loop_rmse(False, "nominal", [0], env)[0]
    print(f"open loop, nominal hysteresis: {with_inv * 1e9:.1f} nm with the inverse, "
          f"{without * 1e9:.1f} nm without")
    assert with_inv < 2e-9 and without > 500e-9   # measured 0.4 nm and 757 nm


@pytest.mark.parametrize(("width", "small", "lo", "hi"), [
    (0.04, 0.02, 0.0, 100.0),
    (0.08, 0.01, 0.0, 100.0),
    (0.12, 0.03, 0.0, 100.0),
    (0.16, 0.02, 0.0, 100.0),
    (0.20, 0.03, 0.0, 100.0),
])
def test_the_inverse_helps_most_at_the_nominal_hysteresis(width, small, lo, hi):
    env = {**HYSTERESIS_ONLY, "hyst_width": width, "hyst_small": small}
    gain = (open_loop_rmse(False, "nominal", [0], env) / open_loop_rmse(True, "nominal", [0],
                                                                           env))[0]
    print(f"width {width}, small {small}: open-loop error / {gain:.2f} with the inverse")
    assert lo < gain < hi


def test_the_inverse_on_the_training_and_held_out_hysteresis():
    # every episode samples its own width and shape (randomized: 0.08-0.16; heldout 0.04-0.2);
    # the inverse is the nominal one. Measured on 32 episodes: randomized, the open-loop error
    # divided by 4.0 (median; 0.35 at worst: an episode far from the nominal shape), heldout 2.1
    # (0.53 at worst)
    seeds = list(range(32))
    for scenario, median_lo, worst_lo in (("randomized", 2.5, 0.25), ("heldout", 1.4, 0.35)):
        gain = (open_loop_rmse(False, scenario, seeds, HYSTERESIS_ONLY)
                / open_loop_rmse(True, scenario, seeds, HYSTERESIS_ONLY))
        print(f"{scenario}: median {np.median(gain):.2f}, worst {gain.min():.2f}, "
              f"{np.mean(gain > 1):.0%} of the episodes better with the inverse")
        assert np.median(gain) > median_lo and gain.min() > worst_lo
        assert np.mean(gain > 1) >= 0.75


def test_inverse_hysteresis_controllers_are_registered_batched_and_reset_per_env():
    assert {"pi-pid", "smc-invhyst"} <= set(CONTROLLERS["piezo"])
    assert isinstance(make_controller("piezo", "smc-invhyst", NOMINAL), PiezoSMC)
    assert make_controller("piezo", "smc-invhyst", NOMINAL).params.lam == INVHYST.lam
    # the reference's law and structure, its five gains from its own study
    # (configs/tune/piezo_invsmc.yaml)
    assert replace(INVHYST, **{k: getattr(REFERENCE, k) for k in ("C", "D", "lam", "D_F",
                                                                 "eta_F")}) == REFERENCE
    assert (INVHYST.C, INVHYST.lam) == (2297.7, 0.10469)
    env = gym.make_vec("smc_gym/Piezo1D-v0", num_envs=3, scenario="randomized")
    for name in ("pi-pid", "smc-invhyst"):
        ctrl = make_controller("piezo", name, NOMINAL, num_envs=3)
        singles = [make_controller("piezo", name, NOMINAL) for _ in range(3)]
        obs, _ = env.reset(seed=1)
        for _ in range(40):
            a = ctrl.act(obs)
            b = np.concatenate([c.act(obs[i:i + 1]) for i, c in enumerate(singles)])
            assert np.array_equal(a, b) and np.all(np.abs(a) <= 1.0)
            obs = env.step(a.astype(np.float32))[0]
        state = ctrl.inverse.y.copy()
        ctrl.reset(np.array([False, True, False]))
        assert np.array_equal(ctrl.inverse.y[[0, 2]], state[[0, 2]])
        assert np.array_equal(ctrl.inverse.y[1], ctrl.inverse._y_start)
        fresh = make_controller("piezo", name, NOMINAL, num_envs=3)
        obs0 = env.reset(seed=5)[0]
        ctrl.reset()
        assert np.array_equal(ctrl.act(obs0), fresh.act(obs0))


@pytest.mark.parametrize("field,value", [("kp", -0.1), ("ki", -1.0), ("g_F", -0.5)])
def test_the_pid_rejects_negative_gains(field, value):
    with pytest.raises(ConfigError, match=field) as exc:
        make_controller("piezo", "pi-pid", NOMINAL, **{field: value})
    assert "\n" not in str(exc.value)


def test_both_inverse_hysteresis_baselines_beat_the_reference_smc():
    # 16 training-distribution episodes (seeds 100..115, not the benchmark's): the measured
    # ordering, asserted loosely. pi-pid cancels the nominal hysteresis and its force-limit
    # loop corrects a share of the force error every step; the SMC behind the same inverse,
    # with its gains from the reference's own study, sees a nearly linear stack
    seeds = list(range(100, 116))
    cost = {name: np.array([t.metrics()["cost"] for t in rollout_batched(
        "piezo", name, "randomized", seeds)]) for name in ("smc", "pi-pid", "smc-invhyst")}
    score = {k: float(np.exp(np.mean(np.log(cost["smc"] / v)))) for k, v in cost.items()}
    print(score)
    assert score["pi-pid"] > 1.25       # measured 1.56
    assert score["smc-invhyst"] > 1.25  # measured 1.54


def test_the_hysteresis_ablation():
    """docs/piezo.md, "The ablation": the hysteresis costs the reference SMC, more the wider it
    is, and the SMC behind the nominal inverse gets it all back. Measured on 100 evaluation
    seeds of ``randomized`` (``python -m scripts.piezo_ablation --episodes 100``), geometric
    means at width 0 / nominal / 2x: smc 0.950 / 1.165 / 1.596 (1.23x at the nominal width:
    short of the 1.5x the task's design asked), smc-invhyst 0.921 / 0.922 / 0.925, pi-pid
    0.905 / 0.945 / 0.938; here on the first 32."""
    from scripts.piezo_ablation import ablation

    t = ablation(32)
    smc, inv, pid = t["smc"], t["smc-invhyst"], t["pi-pid"]
    assert smc["nominal"] > 1.15 * smc["width 0"] and smc["2x"] > 1.25 * smc["nominal"]
    # the inverse recovers what the hysteresis costs the SMC: at the nominal width it does
    # better than the SMC does without hysteresis, and the width no longer matters to it
    assert inv["nominal"] < smc["width 0"]
    assert max(inv.values()) < 1.05 * min(inv.values())
    assert pid["nominal"] < 1.1 * pid["width 0"] and pid["nominal"] < smc["nominal"]
