"""The paper's Sec. 2 claims as measurements (agents/claims.py): the boundary layer's order in
the sample time (Sec. 2.3) and the error dynamics with Psi = D sigma (Sec. 2.4)."""

from __future__ import annotations

import json

import pytest

from agents.claims import (
    ED_TOL,
    SLOPE_TOL_RELAY,
    SLOPE_TOL_SMC,
    boundary_layer,
    error_dynamics,
    plot_boundary_layer,
    plot_error_dynamics,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def layer() -> dict:
    return boundary_layer()  # the default sweep, T = 5e-5..1e-3 s: about 4 s


@pytest.fixture(scope="module")
def errdyn() -> dict:
    return error_dynamics()


def slope(result: dict, name: str) -> float:
    s = result["series"][name]["slope"]
    assert s is not None, result["series"][name]
    return s


# --- claim 1: boundary layer ---------------------------------------------------------------

def test_every_sweep_run_finished(layer):
    for name, s in layer["series"].items():
        assert all(y is not None and y > 0 for y in s["max_abs_sigma"]), (name, s)
        assert not any(s["failure"]), (name, s["failure"])
        assert len(s["max_abs_sigma"]) == len(layer["T"]) >= 4


def test_discrete_smc_with_D_T_fixed_is_steeper_than_the_relay(layer):
    # the paper's O(T^2) against O(T): at least half an order apart
    assert slope(layer, "smc-DT") > slope(layer, "relay") + 0.5


def test_relay_layer_shrinks_linearly(layer):
    # O(T): sigma moves by T (g U +- h) per sample; the band is SLOPE_TOL_RELAY = 0.2 (its
    # discrete limit cycle changes pattern with T, see agents/claims.py)
    assert abs(slope(layer, "relay") - 1.0) <= SLOPE_TOL_RELAY
    assert layer["series"]["relay"]["r"] > 0.99


def test_discrete_smc_layer_is_order_T_squared_when_D_scales_with_1_over_T(layer):
    assert abs(slope(layer, "smc-DT") - 2.0) <= SLOPE_TOL_SMC
    assert layer["series"]["smc-DT"]["r"] > 0.99


def test_fixed_gains_do_not_give_order_T_squared(layer):
    # sigma ~ T w / (lam D): with D fixed the layer is O(T); with eta and D fixed it is the
    # continuous PI's and does not shrink. The claim needs the gains to scale with 1/T.
    assert 0.8 <= slope(layer, "smc") <= 1.3
    assert abs(slope(layer, "smc-paper")) <= 0.2
    assert not layer["series"]["smc"]["matches_paper"]
    assert not layer["series"]["smc-paper"]["matches_paper"]


def test_relay_chatters_above_the_discrete_smc_at_every_T(layer):
    relay = layer["series"]["relay"]["max_abs_sigma"]
    smc = layer["series"]["smc-DT"]["max_abs_sigma"]
    assert all(r > 5 * s for r, s in zip(relay, smc))


def test_boundary_layer_result_is_a_table_row(layer):
    assert layer["holds"] is True
    for key in ("claim", "where", "measured", "conditions"):
        assert isinstance(layer[key], str) and layer[key] and "\n" not in layer[key]
    assert "Sec. 2.3" in layer["where"]
    assert f"{slope(layer, 'relay'):.2f}" in layer["measured"]
    json.dumps(layer, allow_nan=False)


# --- claim 2: error dynamics ---------------------------------------------------------------

def test_error_follows_the_second_order_equation(errdyn):
    run = errdyn["runs"]["eq6-ideal"]
    # The loop realises sigma(k+1) = (1 - D T) sigma(k) with a one-sample-old F_eq: O(D T)
    # = 2.5 % effects on the D mode at T = 1e-4 s, measured 0.3 %; 2 % would catch a wrong
    # mapping of C, D or Q (the first-order prediction below misses by 20 %).
    assert run["rel_err"] < 0.02
    assert not run["saturated"] and run["u_peak"] < 0.5 * run["u_max"]
    assert run["rel_err_first_order"] > 0.1
    assert errdyn["holds"] is True
    assert errdyn["roots"] == [-100.0, -250.0]
    assert errdyn["impedance"] == {"mass": 1.0, "damping": 350.0, "spring": 25000.0}


def test_error_dynamics_are_invariant_to_the_paper_disturbances(errdyn):
    run = errdyn["runs"]["eq6-paper-plant"]
    assert not run["saturated"]
    assert run["rel_err"] < ED_TOL


@pytest.mark.parametrize("D", [150.0, 500.0])
def test_the_prediction_follows_D(D):
    r = error_dynamics(D=D)
    assert r["roots"] == [-100.0, -D]
    assert r["runs"]["eq6-ideal"]["rel_err"] < 0.02


def test_saturation_voids_the_claim():
    # e0 = 50 mm asks for m0 C D e0 / kt0 = 195 units > u_max = 100
    r = error_dynamics(e0=0.05)
    assert r["runs"]["eq6-ideal"]["saturated"]
    assert r["holds"] is False
    assert "saturated" in r["measured"]


def test_error_dynamics_result_is_a_table_row(errdyn):
    for key in ("claim", "where", "measured", "conditions"):
        assert isinstance(errdyn[key], str) and errdyn[key] and "\n" not in errdyn[key]
    assert "Sec. 2.4" in errdyn["where"]
    run = errdyn["runs"]["eq6-ideal"]
    assert len(run["t"]) == len(run["e_measured"]) == len(run["e_predicted"]) == 1001
    assert run["e_measured"][0] == run["e_predicted"][0] == 0.005
    json.dumps(errdyn, allow_nan=False)


# --- plots ---------------------------------------------------------------------------------

def test_plots_are_valid_pngs(layer, errdyn, tmp_path):
    for plot, result, name in ((plot_boundary_layer, layer, "layer.png"),
                               (plot_error_dynamics, errdyn, "errdyn.png")):
        path = tmp_path / name
        plot(result, path)
        data = path.read_bytes()
        assert data[:8] == PNG_SIGNATURE and len(data) > 10_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["errdyn.png", "layer.png"]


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
    ({"tol": -0.1}, "tol"),
])
def test_error_dynamics_bad_input(kwargs, needle):
    with pytest.raises(ValueError, match=needle) as exc:
        error_dynamics(**kwargs)
    assert "\n" not in str(exc.value)
