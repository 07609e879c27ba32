"""``smc-gym simulate/list`` for the bilateral task."""

from __future__ import annotations

import json

from smc_gym.agents.cli import main
from smc_gym.agents.core.rollout import load_npz


def test_simulate_bilateral_writes_npz_and_plot(tmp_path, capsys):
    out, png = tmp_path / "run.npz", tmp_path / "run.png"
    rc = main(["simulate", "--task", "bilateral", "--controller", "smc", "--scenario", "steel",
               "--seed", "0", "--out", str(out), "--plot", str(png), "--json"])
    assert rc == 0
    res = json.loads(capsys.readouterr().out)
    assert res["metrics"]["pos_nrmse"] < 0.05 and res["metrics"]["force_nrmse"] < 0.05
    traj = load_npz(out)
    assert {"t", "x_m", "v_m", "x_s", "v_s", "x_d", "f_h", "f_e", "u_m", "u_s"} <= set(
        traj.signals)
    assert traj.meta["task"] == "bilateral" and traj.metrics() == res["metrics"]
    assert png.stat().st_size > 10_000


def test_list_shows_bilateral(capsys):
    assert main(["list", "--task", "bilateral"]) == 0
    text = capsys.readouterr().out
    assert "smc_gym/Bilateral1D-v0" in text and "steel" in text and "smc-deadbeat" in text


def test_bad_bilateral_override_is_one_line_error(capsys):
    rc = main(["simulate", "--task", "bilateral", "--scenario", "steel", "--set", "env.k_ee=1"])
    assert rc == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "k_ee" in err
