"""The smc-gym CLI: each verb, and each kind of bad input (one line, exit code 2)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli
from in_process import run

from smc_gym.agents.core.rollout import load_npz


def test_list_shows_tasks_scenarios_and_controllers(capsys):
    code, out, _ = run(capsys, "list")
    assert code == 0
    for word in ("contact", "paper-limit12", "randomized", "heldout", "smc-paper", "relay"):
        assert word in out


def test_simulate_writes_npz_and_plot(capsys, tmp_path):
    npz, png = tmp_path / "run.npz", tmp_path / "run.png"
    code, out, err = run(capsys, "simulate", "--task", "contact", "--controller", "smc",
                         "--scenario", "nominal-limit12", "--seed", "0", "--out", str(npz),
                         "--plot", str(png))
    assert code == 0, err
    assert "track_rmse" in out and "force_exceed_rms" in out
    traj = load_npz(npz)
    assert traj.meta["scenario"] == "nominal-limit12" and traj.meta["controller"] == "smc"
    assert {"t", "x", "v", "x_ref", "v_ref", "x_env", "f_env", "f_ref", "u", "sigma"} <= set(
        traj.signals)
    assert len(traj.signals["t"]) == 2000
    assert traj.meta["versions"]["smc_gym"] and "simulate" in traj.meta["command"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_simulate_json_and_overrides(capsys):
    code, out, _ = run(capsys, "simulate", "--scenario", "nominal", "--json",
                       "--set", "env.obstacle=false", "--set", "controller.C=200",
                       "--set", "env.sim_dt=5e-5")
    assert code == 0
    data = json.loads(out)
    assert data["metrics"]["contact_frac"] == 0.0  # the obstacle really was switched off
    assert data["metrics"]["force_exceed_rms"] is None


@pytest.mark.parametrize("argv,needle", [
    (["simulate", "--scenario", "nope"], "unknown contact scenario 'nope'; accepted: paper"),
    (["simulate", "--controller", "nope"], "unknown contact controller 'nope'; accepted: smc"),
    (["simulate", "--set", "env.mass_scal=1"], "did you mean 'mass_scale'"),
    (["simulate", "--set", "controller.CC=1"], "unknown smc controller field 'CC'"),
    (["simulate", "--set", "env.m0=heavy"], "'m0': expected float, got str"),
    (["simulate", "--set", "env.friction=3"], "'friction': expected bool"),
    (["simulate", "--set", "oops"], "--set expects key=value"),
    (["simulate", "--set", "agent.lr=1"], "section one of env, controller"),
    (["simulate", "--set", "env.sim_dt=3e-4"], "integer multiple"),
    (["simulate", "--out", "/nonexistent-dir/x.npz"], "does not exist"),
    (["simulate", "--out", "run.txt"], "must end with one of .npz"),
    (["simulate", "--plot", "."], "must end with one of"),
    (["simulate", "--set", "env.track_scale=0"], "track_scale must be in [1e-6, 1000] m, got 0"),
    (["simulate", "--set", "env.delay_steps=10000000000"], "delay_steps must be in [0, 1000]"),
    (["simulate", "--set", "env.delay_steps=600", "--set", "env.time_limit=0.5"],
     "delay_steps must be in 0..500 (the episode's steps)"),
    (["simulate", "--set", "env.time_limit=0.0035"], "integer multiple of control_dt"),
    (["simulate", "--set", "env.m_var_amp=1"], "m_var_amp must be in [0, 1)"),
    (["simulate", "--set", "controller.C=0"], "C must be > 0"),
    (["simulate", "--task", "bilateral", "--set", "controller.Q_x=0"], "Q_x must be > 0"),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert needle in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_default_scenario_follows_the_task(capsys):
    code, out, err = run(capsys, "simulate", "--task", "bilateral")
    assert code == 0, err
    assert out.startswith("bilateral / sponge / smc / seed 0")


def test_unwritable_path(capsys, tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if (locked / "probe").exists() or __import__("os").access(locked, 2):
            pytest.skip("running as a user that can write anywhere")
        code, _, err = run(capsys, "simulate", "--out", str(locked / "x.npz"))
        assert code == 2 and "not writable" in err
    finally:
        locked.chmod(0o700)


def test_existing_output_survives_a_failed_run(capsys, tmp_path):
    npz = tmp_path / "keep.npz"
    npz.write_bytes(b"precious")
    code, _, _ = run(capsys, "simulate", "--out", str(npz), "--set", "env.m0=-1")
    assert code == 2 and npz.read_bytes() == b"precious"


def test_console_script_argparse_errors_are_one_line():
    for argv in (["simulate", "--seed", "x"], ["simulate", "--seed", "-1"],
                 ["simulate", "--task", "nope"], ["fly"]):
        p = run_cli(*argv)
        assert p.returncode == 2
        assert len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert "invalid" in p.stderr or "choose from" in p.stderr


@pytest.mark.slow  # the whole demo (14 s); the targets themselves are tested per task elsewhere
def test_demo_meets_targets(capsys, tmp_path):
    code, out, err = run(capsys, "demo", "--out-dir", str(tmp_path))
    assert code == 0, out + err
    from smc_gym.tasks import TASK_SPECS

    scored = sum(run[3] for spec in TASK_SPECS.values() for run in spec.demo_runs)
    assert "MISSED" not in out and out.count(" met ") == scored
    for task, spec in TASK_SPECS.items():
        assert len(list(tmp_path.glob(f"{task}_*.png"))) == len(spec.demo_runs), task
    assert np.isfinite(float(out.split("paper-limit12")[1].split()[1]))


# --- optional dependencies ---------------------------------------------------------------------

_BLOCK = (
    "import importlib.abc, sys\n"
    "class Block(importlib.abc.MetaPathFinder):\n"
    "    def find_spec(self, name, path=None, target=None):\n"
    "        if name.partition('.')[0] in {blocked!r}:\n"
    "            raise ModuleNotFoundError(f'No module named {{name!r}}', name=name)\n"
    "sys.meta_path.insert(0, Block())\n"
    "from smc_gym.agents.cli import main\n"
    "sys.exit(main({argv!r}))\n")


def test_a_verb_without_its_optional_dependency_names_the_extra(tmp_path):
    # what a user without torch sees: the extra to install, exit 2, nothing written
    code = _BLOCK.format(blocked={"torch", "stable_baselines3"},
                         argv=["train", "configs/train/contact_ppo.yaml", "--runs-dir",
                               str(tmp_path / "runs"), "--set", "train.total_timesteps=64"])
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120, cwd=Path(__file__).resolve().parents[1])
    assert p.returncode == 2, p.stderr
    assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr, p.stderr
    assert 'pip install "smc-gym[rl]"' in p.stderr and "internal error" not in p.stderr
    assert not any((tmp_path / "runs").rglob("model.zip"))


def test_every_extra_named_in_messages_exists_and_all_installs_every_extra():
    import tomllib

    from smc_gym.agents.cli._common import EXTRAS

    extras = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml")
                           .read_text())["project"]["optional-dependencies"]
    assert set(EXTRAS.values()) <= set(extras)
    (all_req,) = extras["all"]
    named = set(all_req.partition("[")[2].rstrip("]").split(","))
    assert named == set(extras) - {"all", "dev"}
