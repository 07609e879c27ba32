"""The budget axis (smc_gym.agents.benchmark.budgets): both sides tuned at several CPU budgets
from one study each, the choice at a budget read off the study's first trials, and each
learner scored against the rival tuned with the same budget."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from smc_gym.agents.benchmark.config import resolve
from smc_gym.agents.cli import main
from smc_gym.agents.learning import tune
from smc_gym.config import ConfigError

REPO = Path(__file__).resolve().parents[1]
SHORT = {"time_limit": 0.2}
SMC_STUDY = {"name": "b_smc", "task": "contact", "scenario": "randomized", "env": SHORT,
             "controller": "smc",
             "space": {"C": {"low": 30, "high": 600, "log": True},
                       "lam": {"low": 0.05, "high": 1.0, "log": True}},
             "budget": {"cpu_seconds": 1}, "validation": {"episodes": 8, "rungs": 2}}
LEARNER_STUDY = {"name": "b_sched", "task": "contact", "scenario": "randomized", "env": SHORT,
                 "train": str(REPO / "configs" / "train" / "contact_scheduled_ppo_delay.yaml"),
                 "set": ["eval.validation_freq=1024", "train.num_envs=4"],
                 "space": {"algo.learning_rate": {"low": 3e-5, "high": 1e-3, "log": True},
                           "train.total_timesteps": {"choices": [2048, 4096]}},
                 "budget": {"cpu_seconds": 1}, "validation": {"episodes": 8}}


def _trial(number, state, value, cpu):
    return {"number": number, "state": state, "value": value, "cpu_seconds": cpu,
            "params": {"x": number}}


TRIALS = [_trial(0, "COMPLETE", 3.0, 4.0), _trial(1, "PRUNED", 2.0, 2.0),
          _trial(2, "COMPLETE", 1.0, 5.0), _trial(3, "FAIL", None, 0.0),
          _trial(4, "COMPLETE", 0.5, 3.0)]


def test_within_budget_takes_the_trials_that_fit_in_order():
    w = tune.within_budget(TRIALS, 6.0, finish_last=False)
    # trial 2 starts with 6 CPU-s spent of 6: nothing left; a pruned trial is no candidate
    assert (w["trials"], w["cpu_seconds"], w["best"]["number"]) == (2, 6.0, 0)
    # a learner's trial during which the budget runs out is cut and pruned, counted to it
    w = tune.within_budget(TRIALS, 8.0, finish_last=False)
    assert (w["trials"], w["cpu_seconds"], w["best"]["number"]) == (3, 8.0, 0)
    # a controller's finishes and counts: the study stops after it
    w = tune.within_budget(TRIALS, 8.0, finish_last=True)
    assert (w["trials"], w["cpu_seconds"], w["best"]["number"]) == (3, 11.0, 2)
    # a learner's trial whose last validation came before the budget ran out finishes (a
    # study of that budget runs it to its end, its saves included) and counts whole
    timed = [*TRIALS[:2], {**TRIALS[2], "last_validation_cpu": 1.5}]
    w = tune.within_budget(timed, 8.0, finish_last=False)
    assert (w["trials"], w["cpu_seconds"], w["best"]["number"]) == (3, 11.0, 2)
    # and one whose last validation came after it is cut there
    timed[2]["last_validation_cpu"] = 2.5
    w = tune.within_budget(timed, 8.0, finish_last=False)
    assert (w["trials"], w["cpu_seconds"], w["best"]["number"]) == (3, 8.0, 0)
    whole = tune.within_budget(TRIALS, 1e9, finish_last=False)
    # a trial that failed by itself is paid for, never chosen; one a stop cut is not paid
    assert (whole["trials"], whole["cpu_seconds"], whole["best"]["number"]) == (5, 14.0, 4)
    cut = [{**t, "interrupted": True} if t["state"] == "FAIL" else t for t in TRIALS]
    assert tune.within_budget(cut, 1e9, finish_last=False)["trials"] == 4
    assert tune.within_budget(TRIALS[1:2], 10.0, finish_last=True)["best"] is None
    with pytest.raises(ValueError, match="positive number of CPU-seconds"):
        tune.within_budget(TRIALS, 0.0, finish_last=True)


def test_a_longer_study_begins_with_the_shorter_one(tmp_path):
    """Each trial is drawn from the trials before it only: the first trials of a study of
    more trials are the whole of a study of fewer, so one study serves every budget."""
    short, long = (tune.run(tune.resolve({**SMC_STUDY, "budget": {"cpu_seconds": 1e6,
                                                                    "trials": n}}),
                            tmp_path / str(n), progress=False) for n in (12, 24))
    pick = ("number", "state", "value", "params")
    assert [{k: t[k] for k in pick} for t in long["trials"][:12]] == \
        [{k: t[k] for k in pick} for t in short["trials"]]


# a second controller side: the SMC searching its C alone, the learners' second rival
SMC_C_STUDY = {**SMC_STUDY, "name": "b_smc_c", "space": {"C": SMC_STUDY["space"]["C"]}}


def _bench(tmp_path: Path, **budgets) -> Path:
    (tmp_path / "smc.yaml").write_text(yaml.safe_dump(SMC_STUDY))
    (tmp_path / "smc_c.yaml").write_text(yaml.safe_dump(SMC_C_STUDY))
    (tmp_path / "sched.yaml").write_text(yaml.safe_dump(LEARNER_STUDY))
    raw = {"name": "budget", "episodes": 10, "timeseries": False, "entries": [],
           # 6 and 12 CPU-s: room for a few learner trials of about 2 CPU-s on a loaded machine
           "budgets": {"cpu_minutes": [0.1, 0.2], "seeds": [1, 2], "rival": ["smc", "smc-c"],
                       "sides": [{"label": "smc", "tune": "smc.yaml"},
                                 {"label": "smc-c", "tune": "smc_c.yaml"},
                                 {"label": "sched", "tune": "sched.yaml"}], **budgets},
           "suites": [{"task": "contact", "scenario": "randomized", "env": SHORT}]}
    path = tmp_path / "bench.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def _run(config: Path, tmp_path: Path, *extra: str) -> dict:
    assert main(["benchmark", str(config), "--out-dir", str(tmp_path / "out"), "--runs-dir",
                 str(tmp_path / "runs"), "--quiet", "--no-plots", *extra]) == 0
    return json.loads((tmp_path / "out" / "budget" / "results.json").read_text())


@pytest.fixture(scope="module")
def budget_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("budget")
    return d, _run(_bench(d), d)


def test_each_side_at_each_budget_is_an_entry_and_learners_meet_each_rival_at_theirs(budget_run):
    _, res = budget_run
    cfg = res["config"]
    by_label = {e["label"]: e for e in cfg["entries"]}
    for m in ("0.1", "0.2"):
        smc, sched = by_label[f"smc@{m}min"], by_label[f"sched@{m}min"]
        assert smc["kind"] == "baseline" and smc["strata"][0]["controller"]
        assert sched["kind"] == "train" and [s["seed"] for s in sched["strata"]] == [1, 2]
    assert cfg["pairs"] == [["sched@0.1min", "smc@0.1min"], ["sched@0.1min", "smc-c@0.1min"],
                            ["sched@0.2min", "smc@0.2min"], ["sched@0.2min", "smc-c@0.2min"]]
    met = {(r["entry"], r["reference"]) for r in res["rivals"]}
    assert met == {tuple(p) for p in cfg["pairs"]}
    studies = {s["label"]: s["study"] for s in cfg["budgets"]["sides"]}
    for lv in cfg["budget_levels"]:
        assert lv["entry"] is not None
        budget = 60 * lv["cpu_minutes"]
        if lv["kind"] == "learner":
            # a learner's last trial is cut at the budget, unless only what it did after its
            # last validation (its saves) ran past it: then it finishes, as in that study
            after = max(t["cpu_seconds"] - t.get("last_validation_cpu", t["cpu_seconds"])
                        for t in tune.read_trials(studies[lv["side"]]) if "cpu_seconds" in t)
            assert lv["spent_cpu_seconds"] <= budget + after + 1e-9
        assert lv["max_load"] > 0
    md = (budget_run[0] / "out" / "budget" / "results.md").read_text()
    assert "## Score against budget (contact)" in md
    assert "| `sched` | " in md and "CPU-min |" in md
    for rival in ("smc", "smc-c"):  # one smallest-budget table per rival
        assert f"is `better` than `{rival}` tuned with the same budget" in md


def test_a_rerun_resumes_the_studies_and_gives_the_same_results(budget_run):
    d, res = budget_run
    again = _run(_bench(d), d)
    assert again["config"]["budget_levels"] == res["config"]["budget_levels"]
    assert again["rows"] == res["rows"] and again["rivals"] == res["rivals"]


def test_a_study_that_other_code_started_is_refused_unless_kept(tmp_path):
    from smc_gym.agents.benchmark.budgets import run_study, study_cells

    cfg = resolve(yaml.safe_load(_bench(tmp_path).read_text()), tmp_path, tmp_path / "runs")
    cell = next(c for c in study_cells(cfg) if c["side_kind"] == "controller")
    stamp = Path(cell["out_dir"]) / "code.json"
    stamp.parent.mkdir(parents=True)
    stamp.write_text(json.dumps({"code": "0000000000000000"}))
    with pytest.raises(ConfigError, match="started by other code .*--keep-runs") as err:
        run_study({**cell, "cpu_seconds": 0.5})
    assert "\n" not in str(err.value)
    assert run_study({**cell, "cpu_seconds": 0.5, "keep_runs": True})["trials"]


def test_a_benchmark_whose_study_another_process_runs_is_refused_before_any_work(tmp_path,
                                                                                capsys):
    config = _bench(tmp_path)
    study = tmp_path / "runs" / "studies" / "budget" / "sched"
    with tune.exclusive(study):
        code = main(["benchmark", str(config), "--out-dir", str(tmp_path / "out"),
                     "--runs-dir", str(tmp_path / "runs"), "--quiet", "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "is being run by process" in err
    assert not (tmp_path / "out").exists()
    assert not (tmp_path / "runs" / "studies" / "budget" / "smc").exists()  # nothing began


@pytest.mark.parametrize(("change", "needle"), [
    ({"rival": "nope"}, "budgets.rival: 'nope' is not a side; accepted: smc, smc-c, sched"),
    ({"rival": "sched"}, "budgets.rival: 'sched' tunes a train config"),
    ({"rival": ["smc", "nope"]}, "budgets.rival: 'nope' is not a side"),
    ({"rival": []}, "budgets.rival: give one side's label or a list of 1 to 4 controller "
                    "sides' labels, got 0"),
    ({"rival": ["smc", "smc"]}, "budgets.rival: 'smc' is listed twice"),
    ({"rival": 3}, "budgets.rival"),
    ({"sides": [{"label": "smc", "tune": "smc.yaml"}, {"label": "smc", "tune": "smc.yaml"}]},
     "two sides have the same label"),
    ({"rival": "smc",
      "sides": [{"label": "smc", "tune": "smc.yaml"}, {"label": "b", "tune": "smc.yaml"}]},
     "no side tunes a train config"),
    ({"cpu_minutes": []}, "budgets.cpu_minutes"),
    ({"seeds": [900]}, "budgets.seeds"),
    ({"rival": "smc", "sides": [{"label": "smc", "tune": "missing.yaml"},
                                {"label": "sched", "tune": "sched.yaml"}]}, "budgets.sides[0]"),
])
def test_a_bad_budgets_block_is_one_line(tmp_path, change, needle):
    raw = yaml.safe_load(_bench(tmp_path, **change).read_text())
    with pytest.raises(ConfigError) as err:
        resolve(raw, tmp_path, tmp_path / "runs")
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_a_budget_axis_without_optuna_names_the_tune_extra(tmp_path, monkeypatch, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "optuna", None)  # as if not installed
    code = main(["benchmark", str(_bench(tmp_path)), "--out-dir", str(tmp_path / "out"),
                 "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err
    assert "needs optuna" in err and 'pip install "smc-gym[tune]"' in err
    assert not (tmp_path / "out").exists()  # nothing written


def test_the_budget_plot_draws_every_side_against_budget(budget_run, tmp_path):
    from smc_gym.agents.benchmark.plots import plot_budgets

    _, res = budget_run
    path = tmp_path / "budgets_contact.png"
    plot_budgets(res["rows"], res["rivals"], res["config"]["budget_levels"], "contact", path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000


def test_the_search_plot_counts_trials_as_the_budget_does(budget_run, tmp_path):
    """Each trial a budget pays for sits at the CPU-minutes its study had spent when it ended
    (one a stop cut is not counted), and the plotted choice at any budget, on a trial's end or
    inside one, is :func:`tune.within_budget`'s, for a controller's study and a learner's, with
    and without the clock of the learner's last validation."""
    from smc_gym.agents.benchmark.plots import search_points

    timed = [{**t, "last_validation_cpu": 0.6 * t["cpu_seconds"]} for t in TRIALS]
    cut = [{**TRIALS[0], "number": 9, "state": "FAIL", "interrupted": True, "cpu_seconds": 7.0}]
    for trials, finish_last in ((TRIALS, True), (TRIALS, False), (timed + cut, False)):
        # a controller's trial counts at budgets past its start; a learner's at budgets that
        # reach its end, or with its validation clock, past its last validation (the cut is
        # clock >= left, as in _train_trial)
        strict = finish_last or trials[0].get("last_validation_cpu") is not None
        pts = search_points(trials, finish_last)
        # the failed trial 3 (0 CPU-s) is paid for: a point without a cost at 11
        assert pts["cpu_minutes"].tolist() == [4 / 60, 6 / 60, 11 / 60, 11 / 60, 14 / 60]
        assert np.isnan(pts["cost"][[1, 3]]).all()
        assert pts["pruned"].tolist() == [False, True, False, False, False]
        assert pts["best"] == pytest.approx(np.exp([3.0, 3.0, 1.0, 1.0, 0.5]))
        for cpu in (3.0, 4.0, 5.0, 6.5, 7.5, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 20.0):
            w = tune.within_budget(trials, cpu, finish_last=finish_last)
            at = pts["best_at"] < cpu / 60 - 1e-12 if strict else \
                pts["best_at"] <= cpu / 60 + 1e-12
            plotted = pts["best"][at][-1] if at.any() else None
            chosen = None if w["best"] is None else float(np.exp(w["best"]["value"]))
            assert plotted == (None if chosen is None else pytest.approx(chosen)), (finish_last,
                                                                                    cpu)
    empty = search_points([], finish_last=True)
    assert empty["cpu_minutes"].size == 0 and empty["best"].size == 0
    # the report's job: each side's trials read from its study folder
    from smc_gym.agents.benchmark.suite import draw

    b = budget_run[1]["config"]["budgets"]
    path = tmp_path / "search_contact.png"
    assert draw({"plot": "search", "sides": b["sides"], "budgets": b["cpu_minutes"],
                 "task": "contact", "path": str(path)}) == path.name
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000
    # a study with no trial, one whose trials were all pruned, none at all: still a figure
    from smc_gym.agents.benchmark.plots import plot_search

    pruned = [{**t, "state": "PRUNED", "value": None} for t in TRIALS]
    for studies in ([{"label": "a", "kind": "learner", "trials": []},
                     {"label": "b", "kind": "learner", "trials": pruned}], []):
        plot_search(studies, [0.1, 0.2], "contact", path)
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_readme_gets_each_rivals_smallest_budget_table_from_the_results(budget_run):
    """scripts.readme_tables fills a budget benchmark's README block from its results.json:
    one table per rival, each cell the first budget the learner wins at (with its score) or
    "not within" the largest (with the score there), as the report's own table says."""
    import re

    from scripts.readme_tables import rewrite_budgets

    _, res = budget_run
    readme = "# x\n\nbefore\n<!-- budgets:budget -->\nstale\n<!-- /budgets:budget -->\nafter\n"
    out = rewrite_budgets(readme, res)
    assert out.startswith("# x\n\nbefore\n<!-- budgets:budget -->\n") and \
        out.endswith("<!-- /budgets:budget -->\nafter\n") and "stale" not in out
    assert "Against `smc` tuned" in out and "Against `smc-c` tuned" in out
    rows = [line for line in out.splitlines() if line.startswith("| `sched` |")]
    assert len(rows) == 2
    md = (budget_run[0] / "out" / "budget" / "results.md").read_text()
    for rival, row in zip(("smc", "smc-c"), rows):
        cell = row.split(" | ")[1]
        assert re.fullmatch(r"(\*\*0\.[12] CPU-min\*\* \(.+\)( \(not at 0\.2\))?|not within "
                            r"0\.2 CPU-min \(.+ at 0\.2\))", cell.rstrip(" |")), cell
        # the report's own table says the same budget
        table = md.split(f"is `better` than `{rival}` tuned with the same budget:")[1]
        said = next(x for x in table.splitlines() if x.startswith("| `sched` |"))
        budget = said.split(" | ")[1].rstrip(" |")
        if "not within" in budget:
            assert cell.startswith(budget)
        else:  # "0.1 CPU-min" or "0.1 CPU-min (not at 0.2)"
            won, _, lost = budget.partition(" (")
            assert cell.startswith(f"**{won}**") and cell.endswith(f"({lost}" if lost else ")")
    with pytest.raises(SystemExit, match="no block <!-- budgets:budget -->"):
        rewrite_budgets("# x\n", res)


def _tree(root: Path) -> dict:
    return {str(p): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*")
            if p.is_file()}


def test_status_reads_each_studys_choices_and_runs_without_writing(budget_run, capsys):
    """``smc-gym benchmark CONFIG --status`` reads the journals: per side what it spent, and
    per budget the same choice the benchmark made, with its re-training runs finished; it
    writes nothing (not even a lock)."""
    d, res = budget_run
    before = _tree(d)
    assert main(["benchmark", str(d / "bench.yaml"), "--out-dir", str(d / "out"),
                 "--runs-dir", str(d / "runs"), "--status"]) == 0
    out = capsys.readouterr().out
    assert _tree(d) == before
    lines = out.splitlines()
    assert lines[0].startswith("budget: 3 sides at 0.1, 0.2 CPU-min each")
    for lv in res["config"]["budget_levels"]:
        row = next(x for x in lines if x.startswith(f"{lv['side']} "))
        cell = f"{np.exp(lv['value']):.4g} (#{lv['trial']})"
        assert cell in row and " done " in row, (cell, row)
        if lv["kind"] == "learner":
            assert f"{cell} 2/2 runs" in row
    # everything is spent and trained: nothing is left but what a budget's cut trial left
    assert "left: about 0.0 CPU-hours" in out and "choices still to make" not in out


def test_status_tells_a_running_an_open_and_an_unstarted_study_apart(tmp_path):
    from smc_gym.agents.benchmark import budgets

    cfg = resolve(yaml.safe_load(_bench(tmp_path).read_text()), tmp_path, tmp_path / "runs")
    sides = {s["label"]: s for s in cfg["budgets"]["sides"]}
    # smc: 4 trials run (well under its 12 CPU-s); smc-c: a trial asked and never told
    tune.run(tune.resolve({**SMC_STUDY, "budget": {"cpu_seconds": 1e6, "trials": 4}}),
             sides["smc"]["study"], progress=False)
    tcfg = tune.resolve({**SMC_C_STUDY, "budget": {"cpu_seconds": 1e6, "trials": 4}})
    tune.open_study(tcfg, Path(sides["smc-c"]["study"])).ask()
    with tune.exclusive(Path(sides["smc"]["study"])):
        st = budgets.status(cfg)
    by = {s["label"]: s for s in st["sides"]}
    assert by["smc"]["process"] == __import__("os").getpid() and by["smc"]["trials"] == 4
    assert by["smc-c"]["process"] is None and by["smc-c"]["open_trial"]["number"] == 0
    assert by["sched"]["trials"] == 0 and by["sched"]["spent_cpu_seconds"] == 0
    # budgets the studies have not spent yet have no choice
    assert all(lv["trial"] is None for s in st["sides"] for lv in s["levels"]
               if s["spent_cpu_seconds"] < 60 * lv["cpu_minutes"])
    assert st["undecided"] == 2  # the learner's two budgets
    spent = sum(s["spent_cpu_seconds"] for s in st["sides"])
    assert st["left_cpu_seconds"] == pytest.approx(3 * 12.0 - spent)
    text = budgets.format_status(st)
    assert f"running (process {by['smc']['process']})" in text
    assert "trial 0 open, journal " in text and "not started" in text
    assert "plus the re-training of 2 choices still to make" in text


def test_status_takes_no_flag_that_would_run_something(tmp_path, capsys):
    code = main(["benchmark", str(_bench(tmp_path)), "--status", "--fresh"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--status runs nothing" in err


def test_a_budget_without_a_scored_comparison_names_no_smallest_budget(budget_run):
    """A failed study, re-training or evaluation leaves a budget without a head-to-head row:
    the tables then say "not measured at" that budget, never "not within" or a later win."""
    from scripts.readme_tables import budget_tables
    from smc_gym.agents.benchmark.budgets import budget_outcome

    _, res = budget_run
    levels = res["config"]["budgets"]["cpu_minutes"]
    suite = res["config"]["suites"][0]["name"]
    full = budget_outcome(res["rivals"], "sched", suite, levels, "smc")
    assert full.kind in ("better", "not within") and full.row is not None
    for gone in ("0.1", "0.2"):
        rows = [r for r in res["rivals"] if r["entry"] != f"sched@{gone}min"]
        o = budget_outcome(rows, "sched", suite, levels, "smc")
        if gone == "0.1" or full.kind == "not within" or full.minutes == 0.2:
            assert (o.kind, o.minutes, o.row) == ("unmeasured", float(gone), None)
            assert o.words() == f"not measured at {gone} CPU-min"
        else:  # a win at 0.1 stands without the 0.2 row
            assert o == full
    cut = {**res, "rivals": [r for r in res["rivals"] if r["entry"] != "sched@0.1min"]}
    table = "\n".join(budget_tables(cut))
    assert "not measured at 0.1 CPU-min" in table and "not within" not in table


def test_the_session_log_keeps_a_killed_sessions_load_and_counts_paid_trials(tmp_path):
    from types import SimpleNamespace

    import optuna

    from smc_gym.agents.benchmark.budgets import SessionLog, max_load

    path = tmp_path / "sessions.json"
    log = SessionLog(path)
    log.after_trial(None, None)  # not started (another process held the study): nothing
    log.start([_trial(0, "COMPLETE", 1.0, 1.0),
               {**_trial(1, "FAIL", None, 0.0), "interrupted": True}])
    assert json.loads(path.read_text())[0]["trials_before"] == 1  # written as it starts
    paid = SimpleNamespace(state=optuna.trial.TrialState.PRUNED, user_attrs={})
    cut = SimpleNamespace(state=optuna.trial.TrialState.FAIL, user_attrs={"interrupted": True})
    log.after_trial(None, paid)
    log.after_trial(None, cut)
    log._write()  # what a kill now leaves on disk
    (rec,) = json.loads(path.read_text())
    assert (rec["trials_before"], rec["trials_after"]) == (1, 2)
    assert max_load(rec) >= rec["load_before"][0] and max_load(rec) == rec["max_load"]
    # the next session appends its own; one that adds nothing leaves no record
    again = SessionLog(path)
    again.start([_trial(0, "COMPLETE", 1.0, 1.0), _trial(2, "PRUNED", None, 1.0)])
    assert len(json.loads(path.read_text())) == 2
    assert len(again.close()) == 1 and len(json.loads(path.read_text())) == 1


def test_a_win_that_a_larger_budget_loses_again_says_so(budget_run):
    """The smallest winning budget is no win "from" that budget when a larger one is not
    better: the cell names the budgets that lose it again."""
    import copy

    from smc_gym.agents.benchmark.budgets import budget_outcome

    _, res = budget_run
    levels = res["config"]["budgets"]["cpu_minutes"]
    suite = res["config"]["suites"][0]["name"]
    rows = copy.deepcopy([r for r in res["rivals"] if r["reference"].startswith("smc@")])
    for r in rows:  # better at the small budget, no difference at the large one
        r["score"]["verdict"] = "better" if r["entry"] == "sched@0.1min" else "no difference"
    o = budget_outcome(rows, "sched", suite, levels, "smc")
    assert (o.kind, o.minutes, o.not_after) == ("better", 0.1, (0.2,))
    assert o.words() == "0.1 CPU-min (not at 0.2)"
    for r in rows:
        r["score"]["verdict"] = "better"
    o = budget_outcome(rows, "sched", suite, levels, "smc")
    assert (o.kind, o.minutes, o.not_after, o.words()) == ("better", 0.1, (), "0.1 CPU-min")


def test_a_session_a_stop_killed_ends_where_the_next_began():
    from smc_gym.agents.benchmark.budgets import session_trials

    # the first session was killed 40 s after its last write: it wrote 10, ran 12
    sessions = [{"trials_before": 0, "trials_after": 10}, {"trials_before": 12,
                                                            "trials_after": 20}]
    assert session_trials(sessions) == [(0, 12), (12, 20)]
    assert session_trials([]) == []


def test_a_refused_study_adds_no_session_record(tmp_path):
    from smc_gym.agents.benchmark.budgets import run_study, study_cells

    cfg = resolve(yaml.safe_load(_bench(tmp_path).read_text()), tmp_path, tmp_path / "runs")
    cell = next(c for c in study_cells(cfg) if c["side_kind"] == "controller")
    run_study({**cell, "cpu_seconds": 0.5})
    path = Path(cell["out_dir"]) / "sessions.json"
    before = path.read_text()
    with tune.exclusive(Path(cell["out_dir"])), pytest.raises(ConfigError, match="being run"):
        run_study({**cell, "cpu_seconds": 1.0})
    assert path.read_text() == before


def test_the_report_reads_a_study_as_its_journal_says(budget_run):
    """What the report's choices are read from (run_study's trials) holds every field that
    within_budget reads: the same choice as the journal's own records at every budget."""
    from smc_gym.agents.benchmark.budgets import run_study, study_cells

    d, res = budget_run
    cfg = res["config"]
    for cell in study_cells(cfg):
        mine = run_study(cell)["trials"]  # resumes a spent study: no new trial
        full = tune.read_trials(cell["out_dir"])
        for cpu in (1.0, 3.0, 6.0, 9.0, 12.0):
            a, b = (tune.within_budget(x, cpu, finish_last=cell["side_kind"] == "controller")
                    for x in (mine, full))
            assert (a["trials"], a["cpu_seconds"]) == (b["trials"], b["cpu_seconds"])
            assert (a["best"] or {}).get("number") == (b["best"] or {}).get("number")


def test_a_choice_still_to_make_is_guessed_from_the_sides_whole_trials():
    from smc_gym.agents.benchmark.budgets import retrain_guess

    trials = [{"state": "COMPLETE", "cpu_seconds": 100.0},
              {"state": "COMPLETE", "cpu_seconds": 300.0},
              {"state": "COMPLETE", "cpu_seconds": 200.0},
              # stopped early: they would make a re-training run look cheap
              {"state": "PRUNED", "cpu_seconds": 5.0},
              {"state": "COMPLETE", "cpu_seconds": 7.0, "stopped_by_budget": True},
              {"state": "RUNNING"}]
    assert retrain_guess(trials) == 200.0
    assert retrain_guess(trials[3:]) is None and retrain_guess([]) is None


def test_publishing_draws_the_budget_figure_again_from_the_results(budget_run, tmp_path):
    """A report from a frozen checkout (here one run with --no-plots) is published with this
    checkout's figure, drawn from its results.json, and links it."""
    from scripts.publish_results import publish

    d, _ = budget_run
    assert not (d / "out" / "budget" / "plots" / "budgets_contact.png").exists()
    publish(d / "out" / "budget", tmp_path / "docs")
    assert (tmp_path / "docs" / "budget" / "budgets_contact.png").read_bytes()[:4] == b"\x89PNG"
    # the studies' files name paths inside the checkout the benchmark ran in relative to it
    texts = [p.read_text() for p in (tmp_path / "docs" / "budget" / "studies").rglob("*")
             if p.suffix in (".json", ".yaml")]
    assert texts and not any(f"{d}/" in t for t in texts)
    assert any("(study sched.yaml)" in t for t in texts)


def test_a_narrow_log_axis_still_reads():
    """Scores within a factor of 4 get several labelled ticks, not the one at 1."""
    import matplotlib.pyplot as plt

    from smc_gym.agents.core.plots import label_log_axis

    for lo, hi, least in ((0.95, 1.7, 3), (0.6, 1.05, 3), (0.05, 20.0, 4)):
        fig, ax = plt.subplots()
        ax.set_yscale("log")
        ax.set_ylim(lo, hi)
        label_log_axis(ax.yaxis, lo, hi)
        fig.canvas.draw()
        labels = [t.get_text() for t in ax.get_yticklabels()
                  if t.get_text() and lo <= t.get_position()[1] <= hi]
        plt.close(fig)
        assert len(labels) >= least, (lo, hi, labels)


def test_publishing_from_another_directory_finds_the_studies_or_says_where_it_looked(
        budget_run, tmp_path, monkeypatch):
    """The studies' paths are recorded relative to where the benchmark ran: publishing from
    elsewhere finds them beside the results folder's checkout, and a study found nowhere is one
    line naming where it looked, before the earlier publication is touched."""
    import shutil

    from scripts.publish_results import publish

    d, _ = budget_run
    checkout = tmp_path / "clone"
    shutil.copytree(d / "runs", checkout / "runs")
    shutil.copytree(d / "out" / "budget", checkout / "results" / "budget")
    res = json.loads((checkout / "results" / "budget" / "results.json").read_text())
    for side in res["config"]["budgets"]["sides"]:  # as a benchmark run in the checkout wrote
        side["study"] = str(Path(side["study"]).relative_to(d))
    (checkout / "results" / "budget" / "results.json").write_text(json.dumps(res))
    monkeypatch.chdir(tmp_path)
    publish(checkout / "results" / "budget", tmp_path / "docs")
    assert (tmp_path / "docs" / "budget" / "studies" / "sched" / "trials.csv.gz").is_file()
    assert (tmp_path / "docs" / "budget" / "search_contact.png").is_file()
    before = sorted(p.relative_to(tmp_path) for p in (tmp_path / "docs").rglob("*"))
    # a study that breaks half-way through: the last publication stays as it was
    (checkout / "runs" / "studies" / "budget" / "sched" / "result.json").write_text("{")
    with pytest.raises(json.JSONDecodeError):
        publish(checkout / "results" / "budget", tmp_path / "docs")
    assert sorted(p.relative_to(tmp_path) for p in (tmp_path / "docs").rglob("*")) == before
    shutil.rmtree(checkout / "runs" / "studies")
    with pytest.raises(SystemExit, match=r"side 'smc': no study \(result.json\) at ") as e:
        publish(checkout / "results" / "budget", tmp_path / "docs")
    assert "\n" not in str(e.value)
    assert sorted(p.relative_to(tmp_path) for p in (tmp_path / "docs").rglob("*")) == before


def test_the_search_figure_keeps_every_finished_trial_in_the_picture(tmp_path, monkeypatch):
    """A trial far above the typical one (a failed corner of the search, here 1000x the best)
    is drawn at the panel's top edge, not cut off the axis, and the ticks label more than one
    value on a narrow cost range."""
    import math

    from smc_gym.agents.benchmark import plots

    figs = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: figs.append(fig))
    trials = [_trial(i, "COMPLETE", math.log(2.0 + 0.01 * i), 1.0) for i in range(20)]
    trials.append(_trial(20, "COMPLETE", math.log(2000.0), 1.0))
    plots.plot_search([{"label": "a", "kind": "controller", "trials": trials}], [0.1, 0.3],
                      "contact", tmp_path / "s.png")
    ax = figs[0].axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    over = lines["finished, above the axis"]
    lo, hi = ax.get_ylim()
    assert len(over.get_ydata()) == 1 and over.get_ydata()[0] <= hi
    assert len(lines["finished trial"].get_ydata()) == 20
    labelled = [t for t in ax.yaxis.get_major_locator().tick_values(lo, hi) if lo <= t <= hi]
    assert len(labelled) >= 3
    plots.plt.close(figs[0])


# --- a study's state kept in the checkout (scripts/study_state.py) ------------------------------

def _files(root: Path) -> dict[str, int]:
    return {str(p.relative_to(root)): p.stat().st_mtime_ns for p in root.rglob("*")
            if p.is_file()}


def test_the_saved_state_resumes_the_benchmark_in_another_checkout(budget_run, tmp_path):
    """What a fresh clone elsewhere does: the studies and finished re-training runs saved from
    one checkout's runs folder, restored into an empty one of a checkout at another path,
    resume the benchmark without a new trial or run, to the same results; the saved state
    names neither checkout's path."""
    from scripts import study_state
    from smc_gym.agents.benchmark.config import load_config

    d, res = budget_run
    said = study_state.save(load_config(d / "bench.yaml", runs_dir=d / "runs"), tmp_path / "st",
                            root=d)
    assert any("finished runs" in s and not s.endswith(" 0 finished runs") for s in said)
    saved = [p for p in (tmp_path / "st").rglob("*") if p.is_file()]
    texts = [study_state.load_journal(p.parent) if p.name == "journal.json" else p.read_bytes()
             for p in saved if p.suffix != ".xz" and p.suffix != ".zip"]
    assert not any(f"{d}/".encode() in t for t in texts)
    assert any(study_state.CHECKOUT in t for t in texts)  # a trial's run folder, at least
    co = tmp_path / "elsewhere"
    co.mkdir()
    _bench(co)  # the same configs in another checkout
    fresh = load_config(co / "bench.yaml", runs_dir=co / "runs")
    study_state.restore(fresh, tmp_path / "st", root=co)
    for side, old in zip(fresh["budgets"]["sides"], res["config"]["budgets"]["sides"],
                         strict=True):
        assert (Path(side["study"]) / "study.log").read_bytes() == \
            (Path(old["study"]) / "study.log").read_bytes().replace(f"{d}/".encode(),
                                                                    f"{co}/".encode())

    def trials():
        return {s["label"]: [(t["number"], t["state"], t.get("value"))
                             for t in tune.read_trials(s["study"])]
                for s in fresh["budgets"]["sides"]}

    before = trials()
    runs = {k: v for k, v in _files(co / "runs").items() if not k.startswith("studies")}
    assert runs  # the re-training runs were restored
    assert main(["benchmark", str(co / "bench.yaml"), "--out-dir", str(co / "out"),
                 "--runs-dir", str(co / "runs"), "--quiet", "--no-plots"]) == 0
    again = json.loads((co / "out" / "budget" / "results.json").read_text())
    assert again["rows"] == res["rows"] and again["rivals"] == res["rivals"]
    # nothing tuned or trained again: the studies hold the same trials (opening a study adds
    # only Optuna's own record of it), and every restored run file is the one restored
    assert trials() == before
    assert {k: v for k, v in _files(co / "runs").items() if k in runs} == runs


def test_a_saved_journal_changes_only_the_chunks_that_grew_and_reads_back_checked(tmp_path):
    from scripts.study_state import StateError, load_journal, save_journal

    journal, dest = tmp_path / "study.log", tmp_path / "saved"
    records = [json.dumps({"op": i}).encode() + b"\n" for i in range(25)]
    # a record still being written (no newline yet) is not saved
    journal.write_bytes(b"".join(records[:12]) + b'{"op": 1')
    assert save_journal(journal, dest, tmp_path, chunk_lines=5) == 12
    assert load_journal(dest) == b"".join(records[:12])
    first = {p.name: p.stat().st_mtime_ns for p in dest.glob("*.xz")}
    journal.write_bytes(b"".join(records))
    assert save_journal(journal, dest, tmp_path, chunk_lines=5) == 25
    assert load_journal(dest) == b"".join(records)
    grown = {p.name: p.stat().st_mtime_ns for p in dest.glob("*.xz")}
    assert sorted(grown) == [f"{i:05d}.xz" for i in range(5)]
    # the two full chunks are the same files; the third, partial before, was written again
    assert all(grown[n] == first[n] for n in ("00000.xz", "00001.xz"))
    # a chunk that does not hold what the manifest says is refused, not read
    import lzma

    (dest / "00001.xz").write_bytes(lzma.compress(b"".join(records[:5])))
    with pytest.raises(StateError, match="00001.xz: its records do not match"):
        load_journal(dest)


def test_restore_keeps_a_study_that_went_further_and_refuses_one_that_parted(budget_run,
                                                                          tmp_path):
    from scripts import study_state
    from smc_gym.agents.benchmark.config import load_config

    d, _ = budget_run
    study_state.save(load_config(d / "bench.yaml", runs_dir=d / "runs"), tmp_path / "st", d)
    fresh = load_config(d / "bench.yaml", runs_dir=tmp_path / "runs")
    study_state.restore(fresh, tmp_path / "st", d)
    smc = Path(fresh["budgets"]["sides"][0]["study"]) / "study.log"
    data = smc.read_bytes()
    # the local study went on after the save: restoring again keeps it
    smc.write_bytes(data + b'{"op_code": 0, "worker_id": "x", "study_name": "b_smc"}\n')
    assert "smc: kept: the local study has as much or more" in \
        study_state.restore(fresh, tmp_path / "st", d)
    assert smc.read_bytes().endswith(b'"b_smc"}\n')
    # a local journal that is no prefix of the saved one: refused, nothing written
    parted = data[:len(data) // 2].rsplit(b"\n", 2)[0] + b'\n{"op_code": 9}\n'
    smc.write_bytes(parted)
    before = _files(tmp_path / "runs")
    with pytest.raises(study_state.StateError, match="have parted; move the one not to keep"):
        study_state.restore(fresh, tmp_path / "st", d)
    assert _files(tmp_path / "runs") == before and smc.read_bytes() == parted


def test_study_state_refuses_a_benchmark_without_budgets_in_one_line(capsys):
    from scripts import study_state

    assert study_state.main(["save", "quick"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "has no budgets block" in err


def test_run_restores_runs_saves_and_commits_the_state_alone(budget_run, tmp_path, monkeypatch):
    """``study_state run --commit`` in a fresh checkout: it restores the saved studies and runs,
    the benchmark resumes to the same results, and the state is saved and committed alone (a
    change staged in that checkout stays staged, out of the commit)."""
    import subprocess

    from scripts import study_state
    from smc_gym.agents.benchmark.config import load_config

    d, res = budget_run
    co = tmp_path / "co"
    co.mkdir()
    _bench(co)

    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(co), *args], check=True, capture_output=True,
                              text=True).stdout

    git("init", "-q")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "--allow-empty", "-m", "0")
    (co / "notes.txt").write_text("staged, not the study's\n")
    git("add", "notes.txt")
    study_state.save(load_config(d / "bench.yaml", runs_dir=d / "runs"), co / "studies", d)
    monkeypatch.chdir(co)
    monkeypatch.setenv("GIT_AUTHOR_NAME", "t")
    monkeypatch.setenv("GIT_AUTHOR_EMAIL", "t@t")
    monkeypatch.setenv("GIT_COMMITTER_NAME", "t")
    monkeypatch.setenv("GIT_COMMITTER_EMAIL", "t@t")
    assert study_state.main(["run", "bench.yaml", "--every", "30", "--commit",
                             "--out-dir", "out"]) == 0
    again = json.loads((co / "out" / "budget" / "results.json").read_text())
    assert again["rows"] == res["rows"] and again["rivals"] == res["rivals"]
    committed = git("show", "--name-only", "--format=%s", "HEAD").split("\n")
    assert committed[0].startswith("studies: the state of budget under way")
    assert all(f.startswith("studies/budget/") for f in committed[1:] if f)
    assert "studies/budget/smc/journal/journal.json" in committed
    assert git("diff", "--cached", "--name-only").split() == ["notes.txt"]


def test_run_without_a_git_checkout_refuses_commit_in_one_line(budget_run, tmp_path, capsys,
                                                               monkeypatch):
    from scripts import study_state

    d, _ = budget_run
    monkeypatch.chdir(tmp_path)
    assert study_state.main(["run", str(d / "bench.yaml"), "--commit"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "is in no git checkout" in err


def _git_checkout_with_state(root: Path) -> Path:
    import subprocess

    env = {"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@t"}
    subprocess.run(["git", "init", "-q", str(root)], check=True)
    subprocess.run(["git", "-C", str(root), "commit", "-q", "--allow-empty", "-m", "0"],
                   check=True, env={**os.environ, **env})
    state = root / "studies" / "budget"
    state.mkdir(parents=True)
    (state / "sessions.json").write_text("[]\n")
    return state


def test_commit_waits_out_a_lock_another_study_holds(tmp_path, monkeypatch):
    """Two studies saving into one checkout at once: the second one's ``git add`` meets the
    first one's ``index.lock``; it waits, and commits once the lock is gone."""
    import subprocess
    import threading

    from scripts import study_state

    for k in ("GIT_AUTHOR_NAME", "GIT_COMMITTER_NAME"):
        monkeypatch.setenv(k, "t")
    for k in ("GIT_AUTHOR_EMAIL", "GIT_COMMITTER_EMAIL"):
        monkeypatch.setenv(k, "t@t")
    state = _git_checkout_with_state(tmp_path / "co")
    lock = tmp_path / "co" / ".git" / "index.lock"
    lock.write_text("")
    threading.Timer(0.5, lock.unlink).start()
    assert study_state.commit(state, "now", tries=40, wait_s=0.05) == "committed"
    shown = subprocess.run(["git", "-C", str(tmp_path / "co"), "show", "--name-only",
                            "--format=%s", "HEAD"], check=True, capture_output=True, text=True)
    lines = [line for line in shown.stdout.split("\n") if line]
    assert lines == ["studies: the state of budget under way, now", "studies/budget/sessions.json"]
    assert study_state.commit(state, "later", tries=2, wait_s=0.0) == "nothing new to commit"


def test_commit_under_a_lock_held_too_long_fails_naming_git(tmp_path):
    import subprocess

    from scripts import study_state

    state = _git_checkout_with_state(tmp_path / "co")
    (tmp_path / "co" / ".git" / "index.lock").write_text("")
    with pytest.raises(subprocess.CalledProcessError) as err:
        study_state.commit(state, "now", tries=3, wait_s=0.01)
    assert err.value.returncode == 128 and "index.lock" in err.value.stderr
