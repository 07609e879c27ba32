"""The benchmark end to end on tiny configs: one-line config errors, scores recomputed by hand
from the stored cells, resume, failed cells, the local pool and Ray giving the same numbers bit
for bit, degradation sweeps, plots and the shipped benchmark configs."""

from __future__ import annotations

import copy
import csv
import json
import shlex
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from smc_gym.agents.benchmark import cells as benchmark_cells
from smc_gym.agents.benchmark import config as benchmark_config
from smc_gym.agents.benchmark.cells import cell_key, eval_cells
from smc_gym.agents.benchmark.config import SHIPPED_DIR, load_config, resolve, shipped_runs
from smc_gym.agents.benchmark.suite import run_benchmark
from smc_gym.agents.cli import main
from smc_gym.agents.core.executors import LocalExecutor
from smc_gym.config import ConfigError

REPO = Path(__file__).resolve().parents[1]
PNG = b"\x89PNG\r\n\x1a\n"
SHORT = {"time_limit": 0.2}  # 200 steps at control_dt = 1 ms
SWEEP = {"task": "contact", "scenario": "randomized", "field": "mass_scale",
         "values": [0.8, 1.6], "env": dict(SHORT), "episodes": 10}
#: the baseline `pd` against the implicit reference `smc` on one contact suite
TINY = {"name": "tiny", "episodes": 10, "timeseries": False, "entries": [{"baseline": "pd"}],
        "suites": [{"task": "contact", "scenario": "randomized", "env": dict(SHORT)}]}
#: two suites and one sweep of two values: 2 strata x (2 + 2) = 8 evaluation cells
TWO_SUITES = {**TINY, "name": "two",
              "suites": [{"task": "contact", "scenario": "nominal", "env": dict(SHORT)},
                         {"task": "contact", "scenario": "randomized", "env": dict(SHORT)}],
              "sweeps": [SWEEP]}


def _config(tmp_path: Path, raw: dict, name: str = "bench.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(raw, sort_keys=False))
    return p


def _cli(config: Path, out: Path, *extra: str) -> int:
    return main(["benchmark", str(config), "--out-dir", str(out), "--quiet", *extra])


def _results(out: Path, name: str) -> dict:
    return json.loads((out / name / "results.json").read_text())


def _cells(out: Path, name: str) -> dict[str, dict]:
    """The stored evaluation cells by file stem: ``{"cell": ..., "ok": ..., "result":
    {"metrics": ...}}`` (the learning curves' baseline levels are stored beside them)."""
    return {p.stem: json.loads(p.read_text()) for p in (out / name / "cells").glob("*.json")
            if not p.stem.startswith("level-")}


def _row(result: dict, entry: str, suite: str) -> dict:
    (row,) = [r for r in result["rows"] if r["entry"] == entry and r["suite"] == suite]
    return row


def _costs(cells: dict[str, dict], ref: str, scenario: str, env: dict) -> list[float]:
    (cell,) = [c for c in cells.values() if c["cell"]["ref"] == ref
               and c["cell"]["scenario"] == scenario and c["cell"]["env"] == env]
    assert cell["ok"] and [m["seed"] for m in cell["result"]["metrics"]] == cell["cell"]["seeds"]
    return [m["cost"] for m in cell["result"]["metrics"]]


def _same(a: dict, b: dict) -> None:
    """Rows and sweeps identical, bit for bit (as JSON text)."""
    for key in ("rows", "sweeps"):
        assert json.dumps(a[key], sort_keys=True) == json.dumps(b[key], sort_keys=True), key


@pytest.fixture(scope="module")
def two_suites(tmp_path_factory) -> tuple[Path, Path, dict]:
    """TWO_SUITES run once through the CLI with one job: (config, out dir, results.json)."""
    d = tmp_path_factory.mktemp("two_suites")
    config = _config(d, TWO_SUITES)
    assert _cli(config, d / "out", "--no-plots") == 0
    return config, d / "out", _results(d / "out", "two")


# --- bad configs ---------------------------------------------------------------------------------

def _bad_run_folder(tmp_path: Path) -> str:
    d = tmp_path / "not_a_run"
    d.mkdir()
    (d / "model.zip").write_bytes(b"no config.yaml beside me")
    return str(d)


BAD_CONFIGS = [
    ("unknown-key", lambda r, t: r.update(bogus=1), "unknown key 'bogus'"),
    ("unknown-baseline", lambda r, t: r["entries"].append({"baseline": "nope"}),
     "entries[1]: unknown baseline 'nope'"),
    ("unknown-agent", lambda r, t: r["entries"].append({"agent": "nope"}),
     "entries[1]: unknown shipped agent 'nope'"),
    ("few-episodes", lambda r, t: r.update(episodes=9), "episodes: 9 is less than the minimum"),
    ("few-suite-episodes", lambda r, t: r["suites"][0].update(episodes=5),
     "is less than the minimum of 10"),
    ("unknown-scenario", lambda r, t: r["suites"].append({"task": "contact", "scenario": "nope"}),
     "suites[1]: unknown contact scenario 'nope'"),
    ("sweep-unknown-field", lambda r, t: r.update(sweeps=[{**SWEEP, "field": "nope"}]),
     "unknown contact env field 'nope'"),
    ("two-kinds", lambda r, t: r["entries"].append({"baseline": "pd", "run": "runs/x/1"}),
     "entries[1]: give exactly one of baseline, agent, run, train, policy; got baseline, run"),
    ("duplicate-labels", lambda r, t: r["entries"].append({"baseline": "pd"}),
     "two entries are labelled 'pd'"),
    ("not-a-run-folder", lambda r, t: r["entries"].append({"run": _bad_run_folder(t)}),
     "is not a run folder (no config.yaml)"),
]


@pytest.mark.parametrize("mutate, needle", [b[1:] for b in BAD_CONFIGS],
                         ids=[b[0] for b in BAD_CONFIGS])
def test_bad_config_is_a_one_line_config_error(tmp_path, mutate, needle):
    raw = copy.deepcopy(TINY)
    mutate(raw, tmp_path)
    with pytest.raises(ConfigError) as info:
        resolve(raw, base=tmp_path, runs_dir=tmp_path / "runs")
    assert needle in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("mutate, needle", [b[1:] for b in BAD_CONFIGS],
                         ids=[b[0] for b in BAD_CONFIGS])
def test_bad_config_through_the_cli_exits_2_and_writes_nothing(tmp_path, capsys, mutate,
                                                               needle):
    raw = copy.deepcopy(TINY)
    mutate(raw, tmp_path)
    out = tmp_path / "out"
    code = _cli(_config(tmp_path, raw), out, "--no-plots", "--runs-dir", str(tmp_path / "runs"))
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("smc-gym: error: ") and err.count("\n") == 1 and needle in err
    assert not out.exists() and not (tmp_path / "runs").exists()


def _write_bad_file(tmp_path: Path, what: str) -> Path:
    p = tmp_path / "bench.yaml"
    if what == "not-yaml":
        p.write_text("name: tiny\nentries: [{baseline: pd}\n  suites: ]]\n")
    elif what == "binary":
        p.write_bytes(b"\xff\xfe\x00\x81 not text")
    elif what == "a-list":
        p.write_text("- baseline: pd\n- baseline: smc\n")
    return p  # "missing": never written


BAD_FILES = [("not-yaml", "not valid YAML"), ("binary", "cannot read benchmark config"),
             ("a-list", "must be a YAML mapping, got list"), ("missing", "does not exist")]


@pytest.mark.parametrize("what, needle", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_config_file_is_a_one_line_error(tmp_path, capsys, what, needle):
    p = _write_bad_file(tmp_path, what)
    with pytest.raises(ConfigError) as info:
        load_config(p)
    assert needle in str(info.value) and "\n" not in str(info.value)
    out = tmp_path / "out"
    assert _cli(p, out, "--no-plots") == 2
    err = capsys.readouterr().err
    assert err.startswith("smc-gym: error: ") and err.count("\n") == 1 and needle in err
    assert not out.exists()


@pytest.mark.parametrize("argv, needle", [
    (["--jobs", "0"], "--jobs must be an integer >= 1, got '0'"),
    (["--jobs", "two"], "--jobs must be an integer >= 1, got 'two'"),
    (["--address", "auto"], "--address applies to --executor ray only"),
    (["--executor", "dask"], "invalid choice: 'dask'"),
], ids=["jobs-0", "jobs-text", "address-without-ray", "unknown-executor"])
def test_bad_options_exit_2_and_write_nothing(tmp_path, capsys, argv, needle):
    out = tmp_path / "out"
    assert _cli(_config(tmp_path, TINY), out, "--no-plots", *argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("smc-gym: error: ") and err.count("\n") == 1 and needle in err
    assert not out.exists()


def test_local_executor_rejects_a_bad_job_count():
    for jobs in (0, -1, 1.5, True):
        with pytest.raises(ConfigError, match="--jobs must be an integer >= 1"):
            LocalExecutor(jobs)


def test_an_entry_labelled_like_the_reference_is_an_error_or_evaluated():
    raw = {**copy.deepcopy(TINY), "entries": [{"agent": "contact_ppo", "label": "smc"}]}
    try:
        cfg = resolve(raw)
    except ConfigError as exc:
        assert "smc" in str(exc)
        return
    assert str(SHIPPED_DIR / "contact_ppo" / "1") in {c["ref"] for c in eval_cells(cfg)}


# --- a tiny benchmark ----------------------------------------------------------------------------

def test_tiny_benchmark_scores_match_the_stored_cells(tmp_path, capsys):
    config = _config(tmp_path, TINY)
    out = tmp_path / "out"
    argv = ["benchmark", str(config), "--out-dir", str(out), "--quiet", "--no-plots"]
    assert main(argv) == 0
    assert "wrote" in capsys.readouterr().out
    assert sorted(p.name for p in (out / "tiny").iterdir()) == [
        "cells", "results.csv", "results.json", "results.md"]
    res = _results(out, "tiny")
    assert res["schema_version"] == 1 and res["name"] == "tiny"
    assert res["command"] == shlex.join(["smc-gym", *argv])
    assert res["config"] == json.loads(json.dumps(load_config(config)))
    assert {"smc_gym", "numpy", "scipy", "gymnasium"} <= set(res["versions"])
    assert res["failed_cells"] == [] and res["claims"] == [] and res["sweeps"] == []
    assert [(r["entry"], r["suite"]) for r in res["rows"]] == [("smc", "randomized"),
                                                               ("pd", "randomized")]

    ref = _row(res, "smc", "randomized")
    assert ref["score"]["score_geomean"] == 1.0 and ref["score"]["p_improve"] == 0.5
    assert ref["score"]["score_ci"] == [1.0, 1.0] and ref["errors"] == []
    assert ref["score"]["verdict"] == "reference" and ref["score"]["p_value"] is None

    cells = _cells(out, "tiny")
    assert len(cells) == 2 and all(k == cell_key(c["cell"]) for k, c in cells.items())
    smc = np.array(_costs(cells, "smc", "randomized", SHORT))
    pd = np.array(_costs(cells, "pd", "randomized", SHORT))
    assert len(set(smc / pd)) > 1  # a randomized suite: the seeds differ
    row = _row(res, "pd", "randomized")
    assert row["n_episodes"] == 10 and row["n_strata"] == 1 and row["errors"] == []
    sc = row["score"]
    assert sc["score_geomean"] == pytest.approx(np.exp(np.mean(np.log(smc / pd))), rel=1e-12)
    assert sc["wins"] == int(np.sum(pd < smc))
    # paired: the share of the shared seeds won, ties halved
    assert sc["p_improve"] == pytest.approx(np.mean((pd < smc) + 0.5 * (pd == smc)), abs=1e-15)
    assert sc["mean_ratio"] == pytest.approx(smc.mean() / pd.mean(), rel=1e-12)
    assert sc["failures"] == row["failures"] == 0 and sc["failures_entry_only"] == 0
    assert sc["deterministic"] is False and sc["distinct_episodes"] == 10
    assert sc["interval_covers"] == "evaluation noise only"
    # one comparison in the table (the reference's own row is not one), the report's only one
    assert res["tables"]["contact"]["table_comparisons"] == sc["comparisons"] == 1
    assert res["family"]["comparisons"] == 1 and res["family"]["n_resamples"] == 9999
    assert sc["p_holm"] == sc["p_value"] and sc["verdict"] in ("better", "worse",
                                                                "no difference")
    assert row["metrics"]["cost"]["mean"] == pytest.approx(pd.mean(), rel=1e-12)
    assert row["episode_costs"] == list(pd)
    lo, hi = sc["score_ci"]
    assert lo < sc["score_geomean"] < hi  # the seeds differ, so the interval has a width

    with (out / "tiny" / "results.csv").open() as f:
        table = list(csv.DictReader(f))
    assert [(t["entry"], t["suite"]) for t in table] == [("smc", "randomized"),
                                                         ("pd", "randomized")]
    for t, r in zip(table, res["rows"], strict=True):
        assert float(t["score_geomean"]) == r["score"]["score_geomean"]
        assert float(t["p_improve"]) == r["score"]["p_improve"]
        assert t["verdict"] == r["score"]["verdict"]
        assert float(t["mean_ratio"]) == r["score"]["mean_ratio"]
        assert int(t["n_episodes"]) == r["n_episodes"] == 10
        assert int(t["distinct_episodes"]) == r["score"]["distinct_episodes"]
        assert float(t["cost_mean"]) == r["metrics"]["cost"]["mean"]
        assert t["errors"] == ""

    md = (out / "tiny" / "results.md").read_text()
    assert md.startswith("# Benchmark `tiny`")
    wrecks = f"wrecks {sc['wrecks']} · " if sc["wrecks"] else ""
    assert (f"{sc['score_geomean']:.3f} [{lo:.3f}, {hi:.3f}] · won {sc['wins']}/10 · fail 0 · "
            f"{wrecks}tail {sc['tail_ratio']:.3g} · {sc['verdict']} · baseline: evaluation noise "
            f"only") in md
    assert "| `smc` | 1.000 · reference · fail 0 |" in md
    assert "1 comparison against `smc` in this table" in md and "Holm" in md
    assert "## Failed cells" not in md


def test_results_md_is_printed_without_quiet(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["benchmark", str(_config(tmp_path, TINY)), "--out-dir", str(out),
                 "--no-plots"]) == 0
    printed = capsys.readouterr().out
    assert (out / "tiny" / "results.md").read_text() in printed


# --- resume --------------------------------------------------------------------------------------

def test_rerun_resumes_from_the_cells_and_recomputes_exactly_a_deleted_one(tmp_path,
                                                                         monkeypatch):
    cfg = load_config(_config(tmp_path, TWO_SUITES))
    calls: list[dict] = []
    real = benchmark_cells.run_group

    def counting(cells):  # cells run in groups, one rollout each (test_eval_engine.py)
        calls.extend(cells)
        return real(cells)

    monkeypatch.setattr(benchmark_cells, "run_group", counting)
    out = tmp_path / "out"

    def run() -> dict:
        calls.clear()
        run_benchmark(cfg, out, LocalExecutor(1), command="pytest", progress=False, plots=False)
        return json.loads((out / "results.json").read_text())

    first = run()
    assert len(calls) == len(eval_cells(cfg)) == 8 and first["failed_cells"] == []
    mtimes = {p: p.stat().st_mtime_ns for p in (out / "cells").iterdir()}
    assert len(mtimes) == 8

    second = run()
    assert calls == []
    _same(first, second)
    assert {p: p.stat().st_mtime_ns for p in (out / "cells").iterdir()} == mtimes

    victim = sorted(mtimes)[3]
    victim.unlink()
    third = run()
    assert [cell_key(c) for c in calls] == [victim.stem]
    _same(first, third)
    assert sorted(p.name for p in (out / "cells").iterdir()) == sorted(p.name for p in mtimes)

    victim.write_text('{"cell": {"kind": "eval"')  # a damaged cache file is recomputed
    fourth = run()
    assert [cell_key(c) for c in calls] == [victim.stem]
    _same(first, fourth)
    assert json.loads(victim.read_text())["ok"] is True


def test_a_stored_cell_of_other_code_is_recomputed_not_reused(tmp_path, monkeypatch):
    """A physics or controller change gives new episodes: the cells it touched must not be read
    back as if nothing had changed."""
    from smc_gym.agents.core import rollout

    cfg = load_config(_config(tmp_path, TINY))
    out = tmp_path / "out"
    run_benchmark(cfg, out, LocalExecutor(1), command="pytest", progress=False, plots=False)
    calls: list[dict] = []
    real = benchmark_cells.run_group
    monkeypatch.setattr(benchmark_cells, "run_group",
                        lambda cells: calls.extend(cells) or real(cells))
    run_benchmark(cfg, out, LocalExecutor(1), command="pytest", progress=False, plots=False)
    assert calls == []
    monkeypatch.setattr(rollout, "code_version", lambda *a, **k: "0123456789abcdef")
    run_benchmark(cfg, out, LocalExecutor(1), command="pytest", progress=False, plots=False)
    assert len(calls) == len(eval_cells(cfg)) == 2
    assert {c["version"] for c in calls} == {"0123456789abcdef"}


def test_a_run_folders_cells_follow_its_model_files(tmp_path):
    run = tmp_path / "contact_ppo"
    shutil.copytree(SHIPPED_DIR / "contact_ppo" / "1", run)
    key = (str(run), "contact")
    before = benchmark_cells._ref_versions([key, ("smc", "contact")])
    assert before[key] != before["smc", "contact"]
    assert benchmark_cells._ref_versions([key]) == {key: before[key]}  # stable
    (run / "best_vecnormalize.pkl").write_bytes((run / "best_vecnormalize.pkl").read_bytes()
                                                + b"\0")  # a retrained run: other files
    assert benchmark_cells._ref_versions([key])[key] != before[key]


def _finished_run(tmp_path: Path, code: str | None) -> dict:
    """A train cell and a run folder that looks finished with its config, trained by ``code``."""
    from smc_gym.agents.learning import config as train_config

    conf = str(REPO / "configs" / "train" / "contact_residual_ppo.yaml")
    sets = ["train.total_timesteps=4096", "train.seed=1"]
    run_dir = tmp_path / "runs" / "contact_residual_ppo" / "1"
    run_dir.mkdir(parents=True)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(train_config.load(conf, sets)))
    (run_dir / "model.zip").write_bytes(b"")
    (run_dir / "compute.json").write_text('{"env_steps": 4096}')
    (run_dir / "versions.json").write_text(json.dumps({} if code is None else {"code": code}))
    return {"kind": "train", "run_dir": str(run_dir), "config": conf, "set": sets}


@pytest.mark.parametrize("code", ["0000000000000000", None])
def test_a_finished_run_trained_by_other_code_is_refused_unless_kept(tmp_path, code):
    cell = _finished_run(tmp_path, code)
    with pytest.raises(ConfigError, match="trained by other code .*--keep-runs") as err:
        benchmark_cells._train_cell(cell)
    assert "\n" not in str(err.value)
    kept = benchmark_cells._train_cell({**cell, "keep_runs": True})
    assert kept["reused"] and ("code 0000000000000000" if code else "no code version") in \
        kept["stale"]


def test_a_finished_run_of_todays_code_is_reused_silently(tmp_path):
    from smc_gym.agents.learning.policy import learning_code_version

    kept = benchmark_cells._train_cell(_finished_run(tmp_path, learning_code_version("contact")))
    assert kept["reused"] and kept["stale"] == ""


def test_fresh_recomputes_every_cell(tmp_path):
    config, out = _config(tmp_path, TINY), tmp_path / "out"
    assert _cli(config, out, "--no-plots") == 0
    first = _results(out, "tiny")
    stray = out / "tiny" / "cells" / "eval-0000000000000000.json"
    stray.write_text("{}")
    assert _cli(config, out, "--no-plots", "--fresh") == 0
    assert not stray.exists() and len(_cells(out, "tiny")) == 2
    _same(first, _results(out, "tiny"))


@pytest.mark.parametrize("text", ["null", "[]", '"cell"'])
def test_a_cell_file_that_is_not_an_object_is_recomputed(tmp_path, text):
    store = benchmark_cells.CellStore(tmp_path)
    cell = {"kind": "eval", "task": "contact", "ref": "pd", "scenario": "nominal", "env": {},
            "seeds": [1]}
    store.put(cell, {"ok": True, "result": {"metrics": []}})
    assert store.get(cell)["ok"] is True
    (tmp_path / "cells" / f"{cell_key(cell)}.json").write_text(text)
    assert store.get(cell) is None


# --- one process at a time ----------------------------------------------------------------------

def _files(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def test_a_run_folder_another_process_trains_is_left_alone(tmp_path, capsys):
    """A second process would take the first one's half-trained run for one a stop cut short
    (or, with --force, remove it): while one holds a run folder, a benchmark's train cell and
    ``smc-gym train`` are refused in one line naming the holder, the folder untouched; once it
    lets go, the run is reused. The lock sits beside the folder, which --force removes whole."""
    import os

    from smc_gym.agents.core import locks
    from smc_gym.agents.learning.policy import learning_code_version

    cell = _finished_run(tmp_path, learning_code_version("contact"))
    run_dir = Path(cell["run_dir"])
    before = _files(run_dir)
    with locks.exclusive(locks.beside(run_dir), "a run", "trained"):
        with pytest.raises(ConfigError, match=f"is being trained by process {os.getpid()}"
                           ) as err:
            benchmark_cells._train_cell(cell)
        assert "\n" not in str(err.value)
        assert main(["train", cell["config"], *sum((["--set", x] for x in cell["set"]), []),
                     "--runs-dir", str(tmp_path / "runs"), "--force", "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"{str(run_dir)!r} is being trained by" in err
        assert main(["train", "--resume", str(run_dir), "--quiet"]) == 2
        assert "is being trained by" in capsys.readouterr().err
        assert locks.holder(locks.beside(run_dir)) == os.getpid()
    assert _files(run_dir) == before and locks.holder(locks.beside(run_dir)) is None
    assert benchmark_cells._train_cell(cell)["reused"]


def test_a_run_a_stop_cut_short_is_trained_again_into_the_uninterrupted_run(tmp_path):
    """SB3 saves neither its envs' state nor its random streams, so a run resumed from its
    checkpoint is not the uninterrupted one (its envs start new episodes): a benchmark trains a
    run that a stop cut short again from its start, and gets the uninterrupted run bit for
    bit, as a fresh clone would."""
    import csv
    import os
    import signal

    import torch
    from stable_baselines3 import PPO

    from smc_gym.agents.learning import config as train_config
    from smc_gym.agents.learning.train import finished_run, train

    conf = tmp_path / "r.yaml"
    conf.write_text(yaml.safe_dump({
        "name": "r", "task": "contact", "env": {"time_limit": 0.2},
        "algo": {"name": "ppo", "n_steps": 64, "batch_size": 256, "n_epochs": 1},
        "train": {"total_timesteps": 64 * 8 * 8, "num_envs": 8, "seed": 3,
                  "checkpoint_freq": 64 * 8},
        "eval": {"validation_episodes": 2, "validation_freq": 64 * 8, "final_episodes": 2,
                 "final_scenarios": []}}))
    cells = {k: {"kind": "train", "run_dir": str(tmp_path / k / "r" / "3"),
                 "config": str(conf), "set": []} for k in ("whole", "cut")}
    benchmark_cells._train_cell(cells["whole"])
    seen = []

    def stop_at_the_third(steps, costs):  # as a session's end stops it, after a checkpoint
        seen.append(steps)
        if len(seen) == 3:
            os.kill(os.getpid(), signal.SIGINT)
        return False

    cut = Path(cells["cut"]["run_dir"])
    with pytest.raises(KeyboardInterrupt):
        train(train_config.load(conf), cut, progress=False, on_validation=stop_at_the_third)
    assert (cut / "checkpoint" / "state.json").is_file() and not finished_run(cut)
    assert not benchmark_cells._train_cell(cells["cut"])["reused"]

    def params(d: Path) -> torch.Tensor:
        m = PPO.load(d / "best_model.zip", device="cpu")
        return torch.cat([p.detach().flatten() for p in m.policy.parameters()])

    def learned(d: Path) -> list[dict]:
        clocks = {"seconds", "cpu_seconds", "env_seconds"}
        return [{k: v for k, v in r.items() if k not in clocks}
                for r in csv.DictReader(open(d / "progress.csv"))]

    whole = Path(cells["whole"]["run_dir"])
    assert torch.equal(params(whole), params(cut))
    assert learned(whole) == learned(cut) and len(learned(cut)) == 9


def test_a_benchmark_another_process_writes_is_refused_and_its_report_kept(tmp_path, capsys):
    """Two benchmarks writing one output folder would clear each other's plots and results: a
    second is refused in one line before any work, the report as it was; ``--status`` names
    the running process; once it ends, the benchmark runs."""
    import os

    from smc_gym.agents.core import locks

    config, out = _config(tmp_path, TINY), tmp_path / "out"
    assert _cli(config, out) == 0
    capsys.readouterr()
    before = _files(out / "tiny")
    with locks.exclusive(locks.beside(out / "tiny"), "a benchmark"):
        assert _cli(config, out, "--fresh") == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"is being run by process {os.getpid()}" in err
        assert _files(out / "tiny") == before
        assert _cli(config, out, "--status") == 0
        assert f"running: process {os.getpid()} writes" in capsys.readouterr().out
    assert _cli(config, out, "--status") == 0
    assert "running: process" not in capsys.readouterr().out
    assert _cli(config, out, "--no-plots") == 0


def test_a_benchmark_that_must_train_a_held_run_folder_trains_and_scores_nothing(tmp_path,
                                                                                capsys):
    """A benchmark whose entry's run folder another process trains (another benchmark sharing
    the runs folder, ``smc-gym train``) is refused before it trains or evaluates anything."""
    from smc_gym.agents.core import locks

    conf = str(REPO / "configs" / "train" / "contact_residual_ppo.yaml")
    raw = {**TINY, "entries": [*TINY["entries"], {"train": conf, "seeds": [1],
                                                  "set": ["train.total_timesteps=4096"]}]}
    config, out, runs = _config(tmp_path, raw), tmp_path / "out", tmp_path / "runs"
    run_dir = runs / "contact_residual_ppo" / "1"
    with locks.exclusive(locks.beside(run_dir), "a run", "trained"):
        assert _cli(config, out, "--runs-dir", str(runs)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"run folder {str(run_dir)!r} is being trained" in err
    assert not run_dir.exists() and not (out / "tiny" / "cells").exists()


# --- failures ------------------------------------------------------------------------------------

def test_a_failing_cell_is_reported_and_the_others_finish(tmp_path, capsys):
    run_dir = tmp_path / "broken_run"
    shutil.copytree(SHIPPED_DIR / "contact_ppo" / "1", run_dir)
    (run_dir / "best_model.zip").write_bytes(b"this is not a zip file")
    raw = {**copy.deepcopy(TINY), "entries": [{"baseline": "pd"},
                                              {"run": str(run_dir), "label": "broken"}]}
    config, out = _config(tmp_path, raw), tmp_path / "out"

    assert _cli(config, out, "--no-plots") == 1
    assert "1 cells failed" in capsys.readouterr().out
    res = _results(out, "tiny")
    broken = _row(res, "broken", "randomized")
    # an evaluation that raised is failed on every episode, named, and worse than the SMC
    assert broken["n_episodes"] == 10 and broken["failures"] == 10
    assert broken["score"]["verdict"] == "worse"
    assert broken["score"]["failures_entry_only"] == 10
    assert len(broken["errors"]) == 1 and "best_model.zip" in broken["errors"][0]
    assert "counted as failed on every episode" in broken["errors"][0]
    assert _row(res, "pd", "randomized")["score"]["score_geomean"] > 0
    assert _row(res, "smc", "randomized")["score"]["score_geomean"] == 1.0
    (failed,) = res["failed_cells"]
    assert failed["cell"]["ref"] == str(run_dir) and failed["error"] in broken["errors"][0]
    md = (out / "tiny" / "results.md").read_text()
    assert "## Failed cells" in md and f"- `{failed['key']}`: " in md
    assert "fail 10 (1 evaluation raised)" in md
    with (out / "tiny" / "results.csv").open() as f:
        errors = {t["entry"]: t["errors"] for t in csv.DictReader(f)}
    assert errors["pd"] == "" and "best_model.zip" in errors["broken"]
    cells = _cells(out, "tiny")
    assert len(cells) == 2 and failed["key"] not in cells  # the failure is not cached

    shutil.copy(SHIPPED_DIR / "contact_ppo" / "1" / "best_model.zip", run_dir / "best_model.zip")
    assert _cli(config, out, "--no-plots") == 0
    res2 = _results(out, "tiny")
    assert res2["failed_cells"] == [] and _row(res2, "broken", "randomized")["n_episodes"] == 10
    assert _row(res2, "broken", "randomized")["score"]["score_geomean"] > 0
    # pd's own numbers are unchanged; the crashed run's cell was already in its Holm family
    family_keys = ("p_holm", "comparisons", "verdict", "verdict_reason")
    before, after = _row(res, "pd", "randomized"), _row(res2, "pd", "randomized")
    assert {k: v for k, v in after.items() if k != "score"} == {
        k: v for k, v in before.items() if k != "score"}
    assert {k: v for k, v in after["score"].items() if k not in family_keys} == {
        k: v for k, v in before["score"].items() if k not in family_keys}
    assert (before["score"]["comparisons"], after["score"]["comparisons"]) == (2, 2)
    assert failed["key"] in _cells(out, "tiny")


# --- executors -----------------------------------------------------------------------------------

def test_two_local_jobs_give_the_rows_of_one_bit_for_bit(two_suites, tmp_path):
    config, _, one = two_suites
    assert len(one["rows"]) == 4 and one["failed_cells"] == []
    assert _cli(config, tmp_path, "--no-plots", "--jobs", "2") == 0
    two = _results(tmp_path, "two")
    _same(one, two)
    assert two["command"].endswith("--jobs 2")


@pytest.mark.slow
def test_ray_gives_the_rows_of_the_local_executor_bit_for_bit(two_suites, tmp_path):
    ray = pytest.importorskip("ray")
    config, _, local = two_suites
    try:
        assert _cli(config, tmp_path, "--no-plots", "--executor", "ray", "--jobs", "2") == 0
    finally:
        ray.shutdown()
    remote = _results(tmp_path, "two")
    assert remote["failed_cells"] == [] and "ray" in remote["versions"]
    _same(local, remote)


# --- sweeps and plots ----------------------------------------------------------------------------

def test_degradation_sweep_has_one_curve_per_entry_and_one_point_per_value(two_suites):
    _, out, res = two_suites
    (sw,) = res["sweeps"]
    assert (sw["field"], sw["values"], sw["episodes"]) == ("mass_scale", [0.8, 1.6], 10)
    assert [c["entry"] for c in sw["curves"]] == ["smc", "pd"]
    cells = _cells(out, "two")
    for curve in sw["curves"]:
        assert [p["value"] for p in curve["points"]] == [0.8, 1.6]
        for p in curve["points"]:
            assert p["n_episodes"] == 10 and p["errors"] == [] and p["failures"] == 0
            env = {**SHORT, "mass_scale": p["value"]}
            costs = _costs(cells, curve["entry"], "randomized", env)
            assert p["cost_mean"] == pytest.approx(np.mean(costs), rel=1e-12)
        # the pinned value reaches the plant: a heavier mass costs something else
        assert curve["points"][0]["cost_mean"] != curve["points"][1]["cost_mean"]
    ref = sw["curves"][0]
    assert all(p["score_geomean"] == 1.0 and p["p_improve"] == 0.5
               and p["verdict"] == "reference" for p in ref["points"])
    smc = {v: np.array(_costs(cells, "smc", "randomized", {**SHORT, "mass_scale": v}))
           for v in sw["values"]}
    for p in sw["curves"][1]["points"]:
        pd = np.array(_costs(cells, "pd", "randomized", {**SHORT, "mass_scale": p["value"]}))
        assert p["score_geomean"] == pytest.approx(np.exp(np.mean(np.log(smc[p["value"]] / pd))),
                                                   rel=1e-12)
        lo, hi = p["score_ci"]  # every point has its interval
        assert lo < p["score_geomean"] < hi
        # the sweep's two pd points are in the report's one Holm family, with its suites' cell
        assert p["comparisons"] == res["family"]["comparisons"] == 3
    assert sw["family"]["table_comparisons"] == 2 and sw["family"]["correction"] == "holm"
    md = (out / "two" / "results.md").read_text()
    assert "## Degradation: contact `randomized`, `mass_scale`" in md
    assert "| entry | 0.8 | 1.6 |" in md and "| `smc` | 1.000 | 1.000 |" in md
    assert "2 comparisons against `smc` in this table, 3 distinct tests in the whole report" in md


def test_a_suite_that_samples_nothing_is_one_episode(two_suites):
    _, out, res = two_suites
    cells = _cells(out, "two")
    smc = _costs(cells, "smc", "nominal", SHORT)
    pd = _costs(cells, "pd", "nominal", SHORT)
    assert len(set(smc)) == len(set(pd)) == 1  # contact `nominal` samples nothing
    sc = _row(res, "pd", "nominal")["score"]
    assert sc["deterministic"] is True and sc["distinct_episodes"] == 1
    assert sc["score_ci"] is None and sc["p_value"] is None and sc["verdict"] == "n = 1"
    assert sc["wins"] in (0, 1)
    # the table tests the randomized suite only
    assert res["tables"]["contact"]["table_comparisons"] == 1
    md = (out / "two" / "results.md").read_text()
    assert f"{sc['score_geomean']:.3f} · n = 1, no interval · won {sc['wins']}/1 · " in md
    assert "One distinct episode (n = 1, not tested) against `smc`: `pd` on `nominal`." in md
    assert "1 distinct ep. (10 identical)" in md


def test_in_distribution_rows_are_marked(two_suites):
    from smc_gym.agents.benchmark import report

    _, _, res = two_suites
    marked = copy.deepcopy(res)
    _row(marked, "pd", "randomized")["in_distribution"] = True
    md = report.markdown(marked)
    assert "| `pd` | " in md and "† " in md
    assert "† in distribution: the entry's training distribution covers this suite." in md
    assert "† in distribution" not in report.markdown(res)
    rows = {(r["entry"], r["suite"]): r for r in report.csv_rows(marked["rows"])}
    assert rows[("pd", "randomized")]["in_distribution"] is True


def test_a_sweep_takes_the_configs_episodes_by_default():
    sweep = {k: v for k, v in SWEEP.items() if k != "episodes"}
    for episodes in (10, 40):
        cfg = resolve({**copy.deepcopy(TINY), "episodes": episodes, "sweeps": [sweep]})
        assert cfg["sweeps"][0]["episodes"] == episodes
    assert {sw["episodes"] for sw in load_config(REPO / "configs/benchmark/sweeps.yaml")[
        "sweeps"]} == {100}


def test_plots_are_png_files(two_suites, tmp_path):
    config, cached, res = two_suites
    shutil.copytree(cached / "two" / "cells", tmp_path / "two" / "cells")  # plots only
    assert _cli(config, tmp_path) == 0
    plotted = _results(tmp_path, "two")
    names = ["scores_contact.png", "profiles_contact.png",
             "degradation_contact_randomized_mass_scale_1.png"]
    assert plotted["plots"] == names
    assert sorted(p.name for p in (tmp_path / "two" / "plots").iterdir()) == sorted(names)
    for name in names:
        data = (tmp_path / "two" / "plots" / name).read_bytes()
        assert data.startswith(PNG) and len(data) > 1000, name
    md = (tmp_path / "two" / "results.md").read_text()
    assert all(f"- [{n}](plots/{n})" in md for n in names)
    _same(res, plotted)


def test_a_sweep_over_a_categorical_field_is_refused_or_plotted(tmp_path):
    raw = {**copy.deepcopy(TINY), "suites": [],
           "sweeps": [{**SWEEP, "field": "ref_shape", "values": ["sine", "square"]}]}
    try:
        resolve(raw)
    except ConfigError as exc:  # refusing it up front is a fix too
        assert "ref_shape" in str(exc) and "\n" not in str(exc)
        return
    assert _cli(_config(tmp_path, raw), tmp_path) == 0
    png = tmp_path / "tiny" / "plots" / "degradation_contact_randomized_ref_shape.png"
    assert png.read_bytes().startswith(PNG)


def test_two_sweeps_of_one_field_get_two_plots(tmp_path):
    raw = {**copy.deepcopy(TINY), "suites": [],
           "sweeps": [SWEEP, {**SWEEP, "env": {**SHORT, "delay_steps": 2}}]}
    assert _cli(_config(tmp_path, raw), tmp_path) == 0
    plots = _results(tmp_path, "tiny")["plots"]
    assert len(plots) == len(set(plots)) == 2
    assert len(list((tmp_path / "tiny" / "plots").glob("degradation_*.png"))) == 2


# --- the shipped configs -------------------------------------------------------------------------

def _shipped_names(path: Path) -> list[str]:
    return [e["agent"] for e in yaml.safe_load(path.read_text())["entries"] if "agent" in e]


def test_paper_config_loads():
    cfg = load_config(REPO / "configs/benchmark/paper.yaml")
    assert cfg["name"] == "paper" and cfg["reference"] == "smc" and cfg["episodes"] == 10
    assert set(cfg["claims"]) == set(benchmark_config.CLAIMS)
    # the schema's names (kept literal so the config loads without importing the claims) are
    # the claim module's registry
    from smc_gym.agents.claims.paper import CLAIM_FUNCTIONS

    assert benchmark_config.CLAIMS == tuple(CLAIM_FUNCTIONS)
    assert {s["task"] for s in cfg["suites"]} == {"contact", "bilateral", "piezo"}


def test_quick_config_loads_and_its_shipped_agents_exist():
    quick = REPO / "configs/benchmark/quick.yaml"
    names = _shipped_names(quick)
    assert names and [n for n in names if not shipped_runs(n)] == []
    cfg = load_config(quick)
    assert cfg["name"] == "quick" and cfg["episodes"] == 100
    agents = [e for e in cfg["entries"] if e["kind"] == "agent"]
    assert [e["label"] for e in agents] == names
    for e in agents:  # every shipped training seed, one stratum each
        runs = shipped_runs(e["label"])
        assert [s["ref"] for s in e["strata"]] == [str(r) for r in runs]
        assert [s["seed"] for s in e["strata"]] == [int(r.name) for r in runs]
        assert {Path(s["ref"]).parent.parent for s in e["strata"]} == {SHIPPED_DIR}
    assert {s["task"] for s in cfg["suites"]} == {"contact", "bilateral", "piezo"}


def test_shipped_benchmark_configs_load_by_name_from_anywhere(tmp_path, monkeypatch):
    from smc_gym.agents.benchmark.config import (
        BENCHMARKS_DIR,
        config_path,
        load_config,
        shipped_benchmarks,
    )

    assert {"quick", "paper", "two_agent", "full"} <= set(shipped_benchmarks())
    monkeypatch.chdir(tmp_path)  # no configs/ here: the names resolve inside the package
    assert config_path("quick") == BENCHMARKS_DIR / "quick.yaml"
    assert load_config("quick")["name"] == "quick"
    full = load_config("full")  # its train configs are found next to the real file
    assert all(Path(s["train"]["config"]).is_file()
               for e in full["entries"] for s in e["strata"] if "train" in s)
    with pytest.raises(ConfigError, match="shipped config: .*quick"):
        config_path("quik")


def test_a_tuned_baseline_entry_is_scored_with_its_controller_overrides(tmp_path):
    from smc_gym.agents.core.rollout import evaluate_batched
    from smc_gym.agents.core.seeds import eval_seeds

    raw = {**TINY, "name": "tuned",
           "entries": [{"baseline": "smc", "task": "contact", "label": "smc-tuned",
                        "set": ["controller.D=100"]}]}
    res = run_benchmark(resolve(raw, tmp_path), tmp_path / "out", LocalExecutor(1),
                        progress=False, plots=False)
    row = _row(res, "smc-tuned", "randomized")
    want = evaluate_batched("contact", "smc", "randomized", list(eval_seeds(10)), SHORT,
                            controller_overrides={"D": 100})
    assert row["metrics"]["cost"]["mean"] == pytest.approx(np.mean([m["cost"] for m in want]),
                                                           rel=1e-12)
    assert row["score"].score_geomean != 1.0  # not the reference's own cells
    for entry, needle in (({"set": ["controller.nope=1"], "task": "contact"}, "nope"),
                          ({"set": ["D=100"], "task": "contact"}, "controller.<field>"),
                          ({"set": ["controller.D=100"]}, "name it with task")):
        with pytest.raises(ConfigError) as exc:
            resolve({**raw, "entries": [{"baseline": "smc", "label": "x", **entry}]}, tmp_path)
        assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_results_json_holds_each_comparison_as_its_record_and_renders_the_same(two_suites):
    """The in-memory rows hold typed Comparisons; results.json their records, every field
    (never a repr), and the report rendered from the file is the report written."""
    import dataclasses

    from smc_gym.agents.benchmark import report
    from smc_gym.agents.core.stats import Comparison

    _, out, res = two_suites
    fields = {f.name for f in dataclasses.fields(Comparison)}
    scored = [r for r in res["rows"] if "score" in r]
    assert scored and all(set(r["score"]) == fields for r in scored)
    typed = report.typed(res)
    assert all(isinstance(r["score"], Comparison) for r in typed["rows"] if "score" in r)
    assert report.records(typed) == res
    assert report.markdown(res) == (out / "two" / "results.md").read_text()


BENCHMARK_CONFIGS = sorted(Path(__file__).resolve().parents[1].glob("configs/benchmark/*.yaml"))


@pytest.mark.parametrize("path", BENCHMARK_CONFIGS, ids=[p.stem for p in BENCHMARK_CONFIGS])
def test_every_benchmark_config_in_the_repository_resolves(path, tmp_path):
    """A config that would fail only hours into a run fails here: it loads, and every budget
    side's study config loads with its search space's midpoint resolving to a run config or to
    controller gains."""
    from smc_gym.agents.learning import config as train_config
    from smc_gym.agents.learning import tune

    cfg = load_config(path, runs_dir=tmp_path)
    assert cfg["name"] == path.stem
    for side in (cfg.get("budgets") or {}).get("sides", []):
        study = tune.load(side["tune"])
        assert study["task"] == side["task"] and "heldout" not in study["scenario"]
        point = tune._midpoint(study["space"])
        if side["kind"] == "learner":
            assert train_config.resolve(tune._train_config(study, point))["task"] == side["task"]
        else:
            assert set(tune._controller_overrides(study, point)) == set(study["space"])


def test_status_counts_the_stored_cells_and_writes_nothing(two_suites, capsys):
    config, out, res = two_suites
    before = sorted(p.name for p in (out / "two" / "cells").iterdir())
    assert _cli(config, out, "--status") == 0
    text = capsys.readouterr().out
    n = len([c for c in before if c.startswith("eval-")])
    assert f"evaluation cells: {n} of {n} stored" in text and "computed again" not in text
    assert sorted(p.name for p in (out / "two" / "cells").iterdir()) == before
