"""Head to head against rivals: every learned entry scored against each baseline named in
``rivals`` (a re-tuned SMC, say) on the same seeds, with the main tables' statistics, one Holm
family per task; and the one-line config errors of a bad rival."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
import yaml

from smc_gym.agents.benchmark.config import resolve
from smc_gym.agents.cli import main
from smc_gym.config import ConfigError

MODULE = "smc_gym_test_rival_policies"
POLICIES = '''
from smc_gym.baselines import make_controller


def make_pd(nominal, num_envs):
    return make_controller("contact", "pd", nominal, num_envs)
'''
SHORT = {"time_limit": 0.2}
RAW = {"name": "rivals", "episodes": 10, "timeseries": False,
       "suites": [{"task": "contact", "scenario": "randomized", "env": dict(SHORT)},
                  {"task": "contact", "scenario": "nominal", "env": dict(SHORT)}],
       "entries": [{"baseline": "pd"},
                   {"baseline": "smc", "task": "contact", "label": "smc-tuned",
                    "set": ["controller.D=100"]},
                   {"policy": f"{MODULE}:make_pd", "task": "contact", "label": "pd-copy"}],
       "rivals": ["pd", "smc-tuned"]}


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    """RAW through the CLI once: (out dir, results.json), the fixture module importable."""
    d = tmp_path_factory.mktemp("rivals")
    (d / f"{MODULE}.py").write_text(POLICIES)
    sys.path.insert(0, str(d))
    try:
        (d / "b.yaml").write_text(yaml.safe_dump(RAW, sort_keys=False))
        assert main(["benchmark", str(d / "b.yaml"), "--out-dir", str(d / "out"), "--quiet",
                     "--no-plots"]) == 0
        yield d / "out" / "rivals", json.loads((d / "out" / "rivals" / "results.json").read_text())
    finally:
        sys.path.remove(str(d))
        sys.modules.pop(MODULE, None)


def _one(rows, entry, suite, reference):
    (r,) = [r for r in rows if (r["entry"], r["suite"], r["reference"]) == (entry, suite,
                                                                              reference)]
    return r


def test_every_learned_entry_meets_every_rival_on_every_suite(bench):
    _, res = bench
    got = {(r["entry"], r["reference"], r["suite"]) for r in res["rivals"]}
    assert got == {("pd-copy", n, s) for n in ("pd", "smc-tuned")
                   for s in ("randomized", "nominal")}  # baselines are not scored against rivals


def test_a_copy_of_its_rival_scores_one_and_no_difference(bench):
    _, res = bench
    sc = _one(res["rivals"], "pd-copy", "randomized", "pd")["score"]
    assert sc["score_geomean"] == 1.0 and sc["wins"] == 0
    assert sc["verdict"] == "no difference"
    # against the reference the copy and the original score alike
    main_rows = {(r["entry"], r["suite"]): r["score"] for r in res["rows"]}
    assert main_rows[("pd-copy", "randomized")]["score_geomean"] == \
        main_rows[("pd", "randomized")]["score_geomean"]


def test_the_head_to_head_score_is_the_cost_ratio_on_the_same_seeds(bench):
    """geomean(c_rival / c_entry) = geomean(c_smc / c_entry) / geomean(c_smc / c_rival): the
    head-to-head score is the main scores' ratio, so it compares the same seeds."""
    _, res = bench
    main_rows = {(r["entry"], r["suite"]): r["score"]["score_geomean"] for r in res["rows"]}
    r = _one(res["rivals"], "pd-copy", "randomized", "smc-tuned")
    want = main_rows[("pd-copy", "randomized")] / main_rows[("smc-tuned", "randomized")]
    assert r["score"]["score_geomean"] == pytest.approx(want, rel=1e-9)
    assert r["score"]["score_geomean"] != pytest.approx(1.0, abs=1e-3)  # a real difference
    assert np.isfinite(r["score"]["p_value"])


def test_the_head_to_head_cells_are_in_the_reports_one_holm_family(bench):
    _, res = bench
    tested = [r for r in res["rivals"] if r["score"]["verdict"] != "n = 1"]
    assert len(tested) == 2  # nominal samples nothing: one episode, not tested
    assert res["rival_tables"]["contact"]["table_comparisons"] == 2
    whole = res["family"]["comparisons"]
    # `pd-copy` against `smc` repeats `pd`'s test (the same costs on the same seeds): one
    # hypothesis, counted once
    main = {(r["entry"], r["suite"]): r["score"] for r in res["rows"]}
    assert main[("pd-copy", "randomized")]["test_key"] == main[("pd", "randomized")]["test_key"]
    assert res["tables"]["contact"]["rows_tested"] == 2 + res["tables"]["contact"][
        "table_comparisons"] == 5
    assert whole == 2 + res["tables"]["contact"]["table_comparisons"] - 1 == 4
    assert {r["score"]["comparisons"] for r in tested} == {whole}


def test_results_md_has_the_head_to_head_table(bench):
    out, _ = bench
    md = (out / "results.md").read_text()
    assert "## contact: head to head against `pd`, `smc-tuned`" in md
    assert "| `pd-copy` | `smc-tuned` |" in md
    assert "against its rival in this table" in md


@pytest.mark.parametrize("rivals, needle", [
    (["smc"], "rivals[0]: 'smc' is the reference"),
    (["pd-copy"], "rivals[0]: 'pd-copy' is not the label of a baseline entry; accepted: pd, "
                  "smc-tuned"),
    (["pd", "nope"], "rivals[1]: 'nope' is not the label of a baseline entry"),
    (["pd", "pd"], "rivals"),
])
def test_a_bad_rival_is_a_one_line_config_error(tmp_path, rivals, needle):
    # a learned entry's label is no rival
    raw = {**RAW, "entries": RAW["entries"][:2] + [{"agent": "contact_ppo", "label": "pd-copy"}],
           "rivals": rivals}
    with pytest.raises(ConfigError) as exc:
        resolve(raw, tmp_path)
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_without_rivals_there_is_no_head_to_head(tmp_path):
    # the baselines only: the policy entry's module is importable only inside the fixture
    raw = {k: v for k, v in RAW.items() if k != "rivals"}
    raw["entries"] = [e for e in raw["entries"] if "policy" not in e]
    cfg = resolve(raw, tmp_path)
    assert cfg["rivals"] == []
