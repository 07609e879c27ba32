"""The paper's claims as measurements (agents/claims/, one module per claim): Fig. 3, Fig. 5,
Fig. 7, the boundary layer's order in the sample time (Sec. 2.3) and the error dynamics with
Psi = D sigma (Sec. 2.4).

Each claim must be able to fail: the shipped controllers hold (Sec. 2.3: only if D ∝ 1/T) and
deliberately broken ones, run through the same function, do not. Episodes are short (Fig. 3:
1 s; Fig. 5: 4 s, one switch; Sec. 2.3: T = 1e-4..1e-3 s) except the benchmark's own Fig. 3 and
Fig. 5 rows."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from smc_gym.agents.claims.paper import (
    BL_R_MIN,
    CLAIM_FUNCTIONS,
    ED_TOL,
    FIG3_TRACK_RMSE,
    FIG5_POS,
    FIG5_SHARE,
    FIG5_U_HF_RMS,
    PLOTTERS,
    SLOPE_TOL_RELAY,
    SLOPE_TOL_SMC,
    boundary_layer,
    error_dynamics,
    fig3,
    fig5,
    fig7,
    plot_boundary_layer,
    plot_error_dynamics,
)
from smc_gym.agents.core.rollout import run_episode
from smc_gym.config import ConfigError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: a shorter sweep than the default (5e-5..1e-3 s): the same verdicts at half the cost
T_TEST = (1e-4, 2e-4, 5e-4, 1e-3)
#: Fig. 3 episodes of the verdict tests [s]: one contact phase after the 0.25 s start-up
FIG3_SHORT = 1.0
#: the shipped SMC with its gain cut to a tenth (lam 0.3 -> 0.03)
GAIN_CUT = {"lam": 0.03}
#: Fig. 5 episodes of the verdict tests [s]: the first switch of the reference (about 3 s) and
#: its settling window
FIG5_SHORT = 4.0


def row_keys_ok(r: dict) -> None:
    """A claim result renders as a row of the benchmark's table (agents/report.py)."""
    for key in ("claim", "where", "measured", "conditions", "verdict"):
        assert isinstance(r[key], str) and r[key] and "\n" not in r[key], key
    assert isinstance(r["holds"], bool)
    assert r["holds"] == (r["verdict"] == "holds")
    assert r["measured"].startswith(r["verdict"] + ":")
    assert isinstance(r["plots"], dict)
    json.dumps(r, allow_nan=False)


# --- claim 1: boundary layer (Sec. 2.3) ----------------------------------------------------

@pytest.fixture(scope="module")
def layer() -> dict:
    return boundary_layer(T_values=T_TEST)  # the shipped smc, with the relay and smc-paper


def slope(result: dict, name: str) -> float:
    s = result["series"][name]["slope"]
    assert s is not None, result["series"][name]
    return s


def test_every_sweep_run_finished(layer):
    assert set(layer["series"]) == {"checked", "checked-DT", "relay", "smc-paper"}
    for name, s in layer["series"].items():
        assert all(y is not None and y > 0 for y in s["max_abs_sigma"]), (name, s)
        assert not any(s["failure"]), (name, s["failure"])
        assert len(s["max_abs_sigma"]) == len(layer["T"]) == 4


def test_shipped_smc_holds_only_if_D_scales_with_1_over_T(layer):
    # sigma ~ T w / (lam D): with D fixed the shipped SMC's layer is O(T), with D = 0.3 / T it
    # is O(T^2); the paper states no such condition, so the row reads "no"
    assert layer["verdict"] == "holds only if D ∝ 1/T"
    assert layer["holds"] is False
    assert 0.8 <= slope(layer, "checked") <= 1.3
    assert abs(slope(layer, "checked-DT") - 2.0) <= SLOPE_TOL_SMC
    assert layer["series"]["checked-DT"]["r"] >= BL_R_MIN
    assert layer["series"]["checked-DT"]["meets_claim"]
    assert not layer["series"]["checked"]["meets_claim"]
    assert "holds only if D ∝ 1/T" in layer["measured"]


def test_relay_layer_shrinks_linearly_and_is_the_thickest(layer):
    relay = layer["series"]["relay"]
    assert abs(slope(layer, "relay") - 1.0) <= SLOPE_TOL_RELAY and relay["r"] > 0.99
    assert relay["matches_paper"]
    for name in ("checked", "checked-DT"):
        assert layer["series"][name]["below_relay"]
        assert all(r > 5 * s for r, s in zip(relay["max_abs_sigma"],
                                              layer["series"][name]["max_abs_sigma"]))


def test_paper_constants_do_not_shrink_with_T(layer):
    # eta and D fixed: sigma = w / (eta g0 D), a continuous PI's layer (reported, not judged)
    s = layer["series"]["smc-paper"]
    assert abs(slope(layer, "smc-paper")) <= 0.2 and not s["judged"] and not s["meets_claim"]


def test_sigma_is_read_between_the_samples(layer):
    # the true sigma at 5 points per interval agrees with the controller's own at the samples
    # (float32 observation) and its extremes fall on the sample instants
    for s in layer["series"].values():
        assert max(s["sigma_mismatch"]) < 1e-4
        assert all(b >= a for b, a in zip(s["max_abs_sigma"], s["max_abs_sigma_samples"]))
    for name in ("checked", "checked-DT", "smc-paper"):
        assert 1.0 <= layer["series"][name]["between_over_samples"] <= 1.01


def test_held_sample_run_is_the_run_at_T():
    # the env stepping at T / 5 with the output held is the same physics as control_dt = T:
    # the controller's sigma(k) of a plain run gives the same max at the samples
    from smc_gym.agents.claims.paper import BL_ENV, BL_SUBSTEPS, _layer_run
    T = 1e-3
    tr = run_episode("contact", "smc", "paper", 0,
                     {**BL_ENV, "control_dt": T, "sim_dt": T / BL_SUBSTEPS,
                      "time_limit": 751 * T})
    kT = np.arange(len(tr.signals["sigma"])) * T
    sel = (kT >= 0.25 - 1e-12) & (kT <= 0.75 + 1e-12)
    plain = float(np.max(np.abs(tr.signals["sigma"][sel])))
    _, at_samples, mismatch, failure = _layer_run("smc", (), T, 0.25, 0.75, 0, 5)
    assert not failure and mismatch < 1e-4
    assert at_samples == pytest.approx(plain, abs=1e-4)


def test_smc_with_D_proportional_to_1_over_T_holds():
    r = boundary_layer("smc", lambda T: {"D": 0.3 / T}, T_values=T_TEST, contrast=())
    assert r["verdict"] == "holds" and r["holds"] is True
    assert abs(slope(r, "checked") - 2.0) <= SLOPE_TOL_SMC
    assert r["series"]["checked"]["controller_overrides"][0] == {"D": pytest.approx(3000.0)}
    row_keys_ok(r)


@pytest.mark.parametrize(("controller", "overrides", "why"), [
    ("relay", None, "slope 0.9"),                   # O(T): the relay is what the SMC beats
    ("smc-paper", None, "slope -0.0"),              # eta fixed: O(1), and O(T) with D ~ 1/T
    ("smc", GAIN_CUT, "not below the relay's layer"),  # leaves sliding at the longer T
])
def test_broken_controllers_do_not_hold_sec23(controller, overrides, why):
    r = boundary_layer(controller, overrides, T_values=T_TEST, contrast=())
    assert r["verdict"] == "does not hold" and r["holds"] is False
    assert why in r["conditions"]
    row_keys_ok(r)


def test_boundary_layer_result_is_a_table_row(layer):
    row_keys_ok(layer)
    assert "Sec. 2.3" in layer["where"]
    assert f"{slope(layer, 'relay'):.2f}" in layer["measured"]
    assert f"{slope(layer, 'smc-paper'):.2f}" in layer["measured"]


# --- claim 2: error dynamics (Sec. 2.4) ----------------------------------------------------

@pytest.fixture(scope="module")
def errdyn() -> dict:
    return error_dynamics()  # the shipped smc


def test_shipped_smc_follows_the_second_order_equation(errdyn):
    assert errdyn["verdict"] == "holds" and errdyn["holds"] is True
    assert errdyn["controller"] == "smc" and errdyn["psi_is_D_sigma"]
    assert errdyn["judged_runs"] == ["nominal", "paper-plant"]
    run = errdyn["runs"]["nominal"]
    # measured 0.9 %; 2 % would catch a wrong mapping of C, D or Q (the first-order
    # prediction below misses by 25 %)
    assert run["rel_err"] < 0.02
    assert not run["saturated"] and run["u_peak"] < 0.5 * run["u_max"]
    assert run["rel_err_first_order"] > 0.1
    assert errdyn["roots"] == [-150.0, -300.0]
    assert errdyn["impedance"] == {"mass": 1.0, "damping": 450.0, "spring": 45000.0}
    assert errdyn["runs"]["eq6"]["rel_err"] < 0.01  # eq. 6's own gain, contrast


def test_error_dynamics_are_invariant_to_the_paper_disturbances(errdyn):
    run = errdyn["runs"]["paper-plant"]
    assert run["judged"] and not run["saturated"]
    assert run["rel_err"] < ED_TOL


@pytest.mark.parametrize("D", [150.0, 500.0])
def test_the_prediction_follows_D(D):
    r = error_dynamics(D=D)
    assert r["roots"] == [-150.0, -D]
    assert r["runs"]["nominal"]["rel_err"] < 0.02


def test_saturation_voids_the_claim():
    # e0 = 50 mm asks for m0 C D e0 / kt0 = 281 units > u_max = 100
    r = error_dynamics(e0=0.05)
    assert r["runs"]["nominal"]["saturated"]
    assert r["holds"] is False and r["verdict"] == "does not hold"
    assert "saturated" in r["measured"]


@pytest.mark.parametrize(("controller", "overrides", "fails"), [
    ("smc", GAIN_CUT, "nominal"),        # sigma's mode oscillates instead of decaying at D
    ("smc-paper", None, "paper-plant"),  # eta = 120 (lam = 0.077) does not remove F_dis
    ("relay", None, "nominal"),          # Psi = U sign(sigma), not D sigma; saturated
])
def test_broken_controllers_do_not_hold_sec24(controller, overrides, fails):
    r = error_dynamics(controller, overrides)
    assert r["verdict"] == "does not hold" and r["holds"] is False
    assert not r["runs"][fails]["ok"]
    row_keys_ok(r)


def test_relay_has_no_D():
    r = error_dynamics("relay")
    assert r["psi_is_D_sigma"] is False and r["D"] == 250.0
    assert "relay has no D" in r["measured"]


def test_error_dynamics_result_is_a_table_row(errdyn):
    row_keys_ok(errdyn)
    assert "Sec. 2.4" in errdyn["where"]
    run = errdyn["runs"]["nominal"]
    assert len(run["t"]) == len(run["e_measured"]) == len(run["e_predicted"]) == 1001
    assert run["e_measured"][0] == run["e_predicted"][0] == 0.005


# --- Fig. 3 (Sec. 3.2) ---------------------------------------------------------------------

@pytest.mark.slow  # the claim's full runs; the short-episode tests below keep its verdict
def test_fig3_shipped_smc_holds_on_the_benchmark_runs():
    r = fig3()  # the benchmark's row: the scenarios' 2 s
    assert r["verdict"] == "holds" and r["holds"] is True, r["failed_checks"]
    assert r["failed_checks"] == [] and len(r["checks"]) == 18
    runs = r["runs"]
    assert max(runs[k]["track_rmse"] for k in ("paper", "paper-limit40", "paper-limit12")) \
        <= FIG3_TRACK_RMSE
    for k, f0 in (("paper-limit40", 40.0), ("paper-limit12", 12.0)):
        assert runs[k]["F0"] == f0
        assert runs[k]["force_deficit_rms"] is not None and runs[k]["force_rms"] > 0
    assert runs["paper-alpha0.25"]["f_env_peak"] < runs["paper"]["f_env_peak"]
    row_keys_ok(r)
    assert set(r["plots"]) == {f"fig3_{k}.png" for k in runs}


@pytest.mark.parametrize(("controller", "overrides", "must_fail"), [
    ("smc", GAIN_CUT, ["paper: track_rmse", "paper-limit40: track_rmse"]),
    ("smc", {"eta_F": 0.0}, ["paper-limit40: force_exceed_rms",
                             "paper-limit12: force_exceed_max"]),
    ("relay", None, ["paper: u_hf", "paper-limit12: force_exceed_rms",
                     "paper-alpha0.25: yields (compliance)"]),
    ("smc-paper", None, ["paper-limit40: force_exceed_rms", "paper-limit12: track_rmse"]),
    ("smc", {"alpha": 1.0}, ["paper-limit40: force_deficit_rms",
                             "paper-limit12: force_deficit_rms"]),
])
def test_broken_controllers_do_not_hold_fig3(controller, overrides, must_fail):
    r = fig3(controller, overrides, time_limit=FIG3_SHORT)
    assert r["verdict"] == "does not hold" and r["holds"] is False
    for name in must_fail:
        assert name in r["failed_checks"], (name, r["failed_checks"])
    row_keys_ok(r)


def test_fig3_short_episodes_keep_the_shipped_verdict():
    r = fig3(time_limit=FIG3_SHORT)
    assert r["holds"] is True, r["failed_checks"]
    assert r["env_overrides"] == {"time_limit": FIG3_SHORT}


# --- Fig. 5 (Sec. 3.2, the PZT experiment) -------------------------------------------------

@pytest.mark.slow  # the claim's full runs (one period each); the short tests keep its verdict
def test_fig5_papers_constants_hold_but_on_a_stiffer_cell_than_they_know():
    """The paper's constants at its T (eta_F read in mm/(s N), baselines/piezo.py) hold Fig. 5
    on the paper's cell, at both force references and on a cell of half the stiffness; on a
    cell of twice the stiffness the controller assumes, the force overshoots F_r at the
    transitions by more than 5 % (measured 0.70 N against 0.575 N)."""
    r = fig5()
    assert r["controller"] == "smc-paper"
    assert r["failed_checks"] == ["paper-stiff: transitions"], r["failed_checks"]
    assert len(r["checks"]) == 20
    for key, f_r in (("paper", 11.5), ("paper-limit21.5", 21.5), ("paper-soft", 11.5)):
        run = r["runs"][key]
        assert run["F_r"] == f_r and len(run["switches"]) == 2  # out of and back into force
        assert run["pos_rms"] <= FIG5_POS and run["force_rms"] <= FIG5_SHARE * f_r
        assert run["transition_max"] <= FIG5_SHARE * f_r and run["u_hf_rms"] <= FIG5_U_HF_RMS
    row_keys_ok(r)
    assert set(r["plots"]) == {f"fig5_{k}.png" for k in r["runs"]}


class _ClippedTarget:
    """No force feedback after the first sample: the contact point is read once, from the
    first force reading and the nominal load cell, and the stack then tracks x_ref clipped at
    the position that presses F_r on that cell (the SMC with its force loop off, told of no
    force reference)."""

    label = "clipped target"

    def __init__(self, nominal, n):
        from smc_gym.baselines import make_controller
        from smc_gym.piezo import OBS_FIELDS

        self.ctrl = make_controller("piezo", "smc-paper", nominal, n, eta_F=0.0)
        self.k, self.idx = nominal.k_load, {f: i for i, (f, _) in enumerate(OBS_FIELDS)}
        self.scale = dict(OBS_FIELDS)
        self.x_c = None

    def reset(self, mask=None):
        self.ctrl.reset(mask)
        self.x_c = None

    def diagnostics(self):
        return {}

    def act(self, obs):
        o, i, sc = np.array(obs, dtype=np.float64), self.idx, self.scale
        x, f = o[:, i["x"]] * sc["x"], o[:, i["f_env"]] * sc["f_env"]
        f_r = o[:, i["f_ref"]] * sc["f_ref"]
        if self.x_c is None:
            self.x_c = x - f / self.k
        target = np.minimum(o[:, i["x_ref"]] * sc["x_ref"], self.x_c + f_r / self.k)
        clipped = target < o[:, i["x_ref"]] * sc["x_ref"]
        o[:, i["x_ref"]] = target / sc["x_ref"]
        o[:, i["v_ref"]] = np.where(clipped, 0.0, o[:, i["v_ref"]])
        for name in ("f_ref", "limit", "e_f"):
            o[:, i[name]] = 0.0
        return self.ctrl.act(o.astype(np.float32))


class _Chattering:
    """The paper's SMC plus a +-0.25 V square wave at 5 kHz on the command."""

    label = "chattering"

    def __init__(self, nominal, n):
        from smc_gym.baselines import make_controller

        self.ctrl = make_controller("piezo", "smc-paper", nominal, n)
        self.amp, self.k = 0.25 / nominal.u_max, 0

    def reset(self, mask=None):
        self.ctrl.reset(mask)
        self.k = 0

    def diagnostics(self):
        return {}

    def act(self, obs):
        self.k += 1
        return np.clip(self.ctrl.act(obs) + self.amp * (1 if self.k % 2 else -1), -1, 1)


@pytest.mark.parametrize(("controller", "overrides", "env", "must_fail"), [
    ("zero", None, None, ["paper: position RMS", "paper: force RMS", "paper: transitions"]),
    ("smc-paper", {"eta_F": 0.0}, None, ["paper: force RMS", "paper: transitions",
                                         "paper-limit21.5: force RMS"]),  # the force loop off
    ("smc-paper", {"lam": 0.02}, None, ["paper: position RMS"]),           # slow position loop
    (_ClippedTarget, None, None, ["paper-soft: force RMS", "paper-stiff: force RMS"]),
    (_Chattering, None, None, ["paper: no chattering", "paper-soft: no chattering"]),
    # eta_F read in um/(s N) on a 200 N/um cell: the force loop limit-cycles
    ("smc-paper", {"eta_F": 0.25e-6}, {"k_load": 200e6}, ["paper: force RMS"]),
    pytest.param("smc-paper", {"D_F": 190.0, "eta_F": 0.25e-6}, None,
                 ["paper: force RMS", "paper: transitions"],
                 marks=pytest.mark.slow),  # a slow force loop
], ids=["zero", "no-force-loop", "slow-position-loop", "no-force-feedback", "chattering",
        "um-reading-stiff-cell", "slow-force-loop"])
def test_what_fig5_must_fail_does_not_hold(controller, overrides, env, must_fail):
    r = fig5(controller, overrides, time_limit=FIG5_SHORT, env=env)
    assert r["verdict"] == "does not hold" and r["holds"] is False
    assert set(must_fail) <= set(r["failed_checks"]), r["failed_checks"]
    row_keys_ok(r)


@pytest.mark.parametrize(("controller", "fails"), [
    ("smc-paper", ["paper-stiff: transitions"]),  # as over the whole period
    pytest.param("pi-pid", [], marks=pytest.mark.slow)])
def test_fig5_short_episodes_keep_the_verdicts_of_the_whole_period(controller, fails):
    r = fig5(controller, time_limit=FIG5_SHORT)
    assert r["failed_checks"] == fails
    assert all(len(run["switches"]) == 1 for run in r["runs"].values())
    assert r["env_overrides"] == {"time_limit": FIG5_SHORT}


def test_fig5_without_a_switch_does_not_hold():
    r = fig5(time_limit=1.0)  # the reference stays in force tracking: no transition to judge
    assert "paper: transitions" in r["failed_checks"] and not r["holds"]


# --- Fig. 7 (Sec. 3.4) ---------------------------------------------------------------------

def test_fig7_shipped_smc_holds():
    r = fig7()
    assert r["verdict"] == "holds" and r["holds"] is True, r["failed_checks"]
    for run in r["runs"].values():
        assert run["x_hold"] == pytest.approx(0.06) and run["f_nom"] == pytest.approx(10.0)
        assert run["pos_nrmse"] is not None and run["force_nrmse"] is not None
    row_keys_ok(r)


@pytest.mark.parametrize(("controller", "overrides", "must_fail"), [
    ("force-reflect", None, ["sponge: pos_rmse", "steel: pos_rmse"]),
    ("dob", None, ["steel: force_rmse"]),
    ("smc", {"lam_x": 0.05, "lam_F": 0.05}, ["sponge: pos_rmse", "steel: force_rmse"]),
    ("smc", {"lam_F": 0.05}, ["steel: force_rmse"]),
    ("smc-sponge", None, ["steel: force_rmse"]),
])
def test_degraded_bilateral_controllers_do_not_hold_fig7(controller, overrides, must_fail):
    r = fig7(controller, overrides)
    assert r["verdict"] == "does not hold" and r["holds"] is False
    assert set(must_fail) <= set(r["failed_checks"]), r["failed_checks"]
    row_keys_ok(r)


# --- the benchmark's view ------------------------------------------------------------------

def test_claim_functions_check_the_shipped_controllers_by_default():
    import inspect

    assert set(CLAIM_FUNCTIONS) == {"fig3", "fig5", "fig7", "sec2.3", "sec2.4"} == set(PLOTTERS)
    for name, fn in CLAIM_FUNCTIONS.items():
        params = list(inspect.signature(fn).parameters.values())
        # Fig. 5 is the paper's own constants at its T = 1e-4 s (smc-paper); the reference
        # smc's gains are tuned for the benchmark's 1 kHz
        default = "smc-paper" if name == "fig5" else "smc"
        assert params[0].name == "controller" and params[0].default == default, name
        assert params[1].name == "controller_overrides" and params[1].default is None


@pytest.mark.slow  # about 20 s of fig5 and fig7 episodes
def test_plots_are_valid_pngs(layer, errdyn, tmp_path):
    for plot, result, name in ((plot_boundary_layer, layer, "layer.png"),
                               (plot_error_dynamics, errdyn, "errdyn.png")):
        path = tmp_path / name
        plot(result, path)
        data = path.read_bytes()
        assert data[:8] == PNG_SIGNATURE and len(data) > 10_000
    r = fig7("smc", {"lam_F": 0.05}, time_limit=1.0)  # a figure of the controller checked
    PLOTTERS["fig7"](r, tmp_path / "fig7.png", "steel")
    assert (tmp_path / "fig7.png").read_bytes()[:8] == PNG_SIGNATURE
    r = fig5("smc", time_limit=3.5)  # one switch, at about 3 s
    PLOTTERS["fig5"](r, tmp_path / "fig5.png", "paper-limit21.5")
    assert (tmp_path / "fig5.png").read_bytes()[:8] == PNG_SIGNATURE
    assert sorted(p.name for p in tmp_path.iterdir()) == ["errdyn.png", "fig5.png", "fig7.png",
                                                          "layer.png"]


# --- bad input -----------------------------------------------------------------------------

@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"T_values": [1e-4, 2e-4, 5e-4]}, "at least 4"),
    ({"T_values": [1e-4, 2e-4, 0.0, 5e-4]}, "> 0"),
    ({"T_values": [1e-4, -2e-4, 3e-4, 5e-4]}, "> 0"),
    ({"T_values": [1e-4, float("nan"), 3e-4, 5e-4]}, "> 0"),
    ({"T_values": [1e-4, 1e-4, 3e-4, 5e-4]}, "distinct"),
    ({"T_values": "abcd"}, "numbers"),
    ({"T_values": [1e-4, 2e-4, 5e-4, 1e-1]}, "fewer than 10 samples"),
    ({"window": (0.5, 0.25)}, "window"),
    ({"D_T": 0.0}, "D_T"),
    ({"n_fine": 3}, "n_fine"),
    ({"contrast": "smc-paper"}, "contrast"),
    ({"contrast": ("nope",)}, "unknown contact controller"),
    ({"controller": "nope"}, "unknown contact controller"),
    ({"controller": "pd"}, "no sliding function"),
    ({"controller_overrides": {"nope": 1}}, "nope"),
    ({"controller_overrides": lambda T: 3}, "must return a mapping"),
    ({"controller_overrides": 3}, "controller_overrides"),
])
def test_boundary_layer_bad_input(kwargs, needle):
    with pytest.raises(ValueError, match=needle) as exc:
        boundary_layer(**kwargs)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"e0": 0.0}, "e0"),
    ({"e0": 1.0}, "e0"),
    ({"control_dt": 0.0}, "control_dt"),
    ({"control_dt": -1e-4}, "control_dt"),
    ({"duration": 1e-4}, "duration"),
    ({"D": float("inf")}, "D"),
    ({"C": -1.0}, "C"),
    ({"tol": -0.1}, "tol"),
    ({"controller": "pd"}, "no sliding function"),
    ({"controller": "relay", "D": 100.0}, "D"),
    ({"controller_overrides": {"nope": 1}}, "nope"),
])
def test_error_dynamics_bad_input(kwargs, needle):
    with pytest.raises(ValueError, match=needle) as exc:
        error_dynamics(**kwargs)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("fn", [fig3, fig5, fig7])
@pytest.mark.parametrize(("kwargs", "needle", "exc_type"), [
    ({"controller": "nope"}, "unknown", ConfigError),
    ({"controller_overrides": {"nope": 1}}, "nope", ConfigError),
    ({"controller_overrides": [1]}, "controller_overrides", ValueError),
    ({"time_limit": 0.0}, "time_limit", ValueError),
    ({"time_limit": math.inf}, "time_limit", ValueError),
])
def test_figures_bad_input(fn, kwargs, needle, exc_type):
    with pytest.raises(exc_type, match=needle) as exc:
        fn(**kwargs)
    assert "\n" not in str(exc.value)
