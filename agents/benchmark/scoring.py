"""Every (entry, suite), sweep point and rival scored against the reference, all the report's
verdicts one Holm family (:func:`aggregate`; the statistics are
:mod:`smc_gym.agents.core.stats`)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from smc_gym.agents.benchmark.cells import cell_key
from smc_gym.config import ConfigError
from smc_gym.metrics import COST_BOUND
from smc_gym.tasks import TASK_SPECS

# --- scoring -------------------------------------------------------------------------------------

#: the raw metrics the tables show per task (besides the cost)


def _eval_key(task: str, ref: str, scenario: str, env: Mapping[str, Any],
              seeds: list[int], controller: Mapping[str, Any] | None = None) -> str:
    over = {"controller": dict(controller)} if controller else {}
    return cell_key({"kind": "eval", "task": task, "ref": ref, "scenario": scenario,
                     "env": dict(env), "seeds": list(seeds), **over})


#: the cost of every episode of an evaluation that raised: a failure at the first step
#: (``smc_gym.metrics.failure_cost(1, N)``, the highest cost a failure has)
CRASH_COST = 2.0 * COST_BOUND


def _stratum_name(stratum: Mapping[str, Any]) -> str:
    ref = stratum["ref"]
    return ref if isinstance(ref, str) and "/" not in ref else \
        f"training seed {stratum.get('seed')} ({Path(str(ref)).name})"


def _score_block(cfg: Mapping[str, Any], outputs: Mapping[str, Any], entry: Mapping[str, Any],
                 task: str, scenario: str, env: Mapping[str, Any], n: int,
                 against: Mapping[str, Any] | None = None,
                 n_resamples: int | None = None) -> dict[str, Any]:
    """One entry on one suite (or sweep point): pooled metrics and the score against the
    reference on the same seeds, across the entry's strata (a family of one test until
    :func:`aggregate` makes the table's family); against the baseline stratum ``against``
    (a rival) instead of the reference if given."""
    from smc_gym.agents.core.seeds import eval_seeds
    from smc_gym.agents.core.stats import DEFAULT_N_RESAMPLES, compare, describe

    seeds = list(eval_seeds(n))
    base = against or {"ref": cfg["reference"]}
    ref_out = outputs.get(_eval_key(task, base["ref"], scenario, env, seeds,
                                    base.get("controller")))
    strata, errors = [], []
    for s in entry["strata"]:
        o = outputs.get(_eval_key(task, s["ref"], scenario, env, seeds, s.get("controller")))
        if o is None:
            errors.append("not computed")
        elif not o.get("ok"):
            # an evaluation that raised is failed on every episode, at the first step (the
            # highest cost a failure has): a crash never costs less than a failure
            errors.append(f"{_stratum_name(s)}: {o['error']} (counted as failed on every "
                          f"episode)")
            strata.append([{"seed": seed, "cost": CRASH_COST, "failed": 1.0} for seed in seeds])
        else:
            strata.append(o["result"]["metrics"])
    block: dict[str, Any] = {"n_strata": len(strata), "n_episodes": sum(map(len, strata)),
                             "errors": errors}
    if not strata or ref_out is None or not ref_out.get("ok"):
        if ref_out is not None and not ref_out.get("ok"):
            block["errors"].append(f"reference: {ref_out['error']}")
        return block
    ref_rows = ref_out["result"]["metrics"]
    pooled = [m for rows in strata for m in rows]
    keys = list(dict.fromkeys(k for rows in strata for k in rows[0] if k not in ("seed",
                                                                              "failed")))
    block["metrics"] = {k: describe([m.get(k) for m in pooled]) for k in keys}
    block["failures"] = int(sum(m["failed"] for m in pooled))
    ref_cost = [m["cost"] for m in ref_rows]
    ref_failed = [float(m["failed"]) for m in ref_rows]
    is_reference = against is None and entry["kind"] == "baseline" \
        and entry["strata"][0]["ref"] == cfg["reference"] \
        and not entry["strata"][0].get("controller")
    try:
        block["score"] = compare(
            [[m["cost"] for m in rows] for rows in strata], [ref_cost] * len(strata),
            entry_failed=[[float(m["failed"]) for m in rows] for rows in strata],
            smc_failed=[ref_failed] * len(strata), reference=is_reference,
            selected_on_test=_selected_on_test(entry, task, scenario, env),
            n_resamples=n_resamples or DEFAULT_N_RESAMPLES)
    except ValueError as exc:  # the rest of the report is still written; this cell says why
        block["errors"].append(f"not compared: {exc}")
        return block
    block["episode_costs"] = [m["cost"] for m in pooled]
    block["episode_scores"] = [r / max(m["cost"], 1e-12) for rows in strata
                               for m, r in zip(rows, ref_cost, strict=True)]
    return block


#: the score keys a sweep point carries
SWEEP_SCORE_KEYS = ("score_geomean", "score_ci", "p_improve", "p_improve_ci", "wins",
                    "mean_ratio", "deterministic", "distinct_episodes", "n_strata",
                    "failures_entry_only", "p_value", "p_holm", "comparisons", "verdict",
                    "verdict_reason")


def _compute(entry: Mapping[str, Any]) -> dict[str, Any] | None:
    """Training compute of a learned entry, summed over its strata (from ``compute.json``)."""
    if entry["kind"] == "baseline":
        return None
    rows = []
    for s in entry["strata"]:
        p = Path(s["ref"]) / "compute.json"
        if p.is_file():
            rows.append(json.loads(p.read_text()))
    if not rows:
        return None
    total = {k: float(sum(r.get(k, 0.0) for r in rows))
             for k in ("env_steps", "seconds", "cpu_seconds")}
    sims = [r.get("sim_steps", r.get("env_steps", 0)) for r in rows]
    return {**total, "sim_steps": float(sum(sims)), "runs": len(rows),
            "cpu_minutes_per_run": total["cpu_seconds"] / 60 / len(rows)}


def _selected_on_test(entry: Mapping[str, Any], task: str, scenario: str,
                      env: Mapping[str, Any]) -> bool:
    """True for a learned entry every stratum of which had its checkpoint chosen on this
    suite's episodes (:func:`smc_gym.scenarios.selected_on_test`)."""
    from smc_gym.agents.learning.policy import read_run_config
    from smc_gym.scenarios import selected_on_test

    if entry["kind"] == "baseline":
        return False
    try:
        cfgs = [read_run_config(s["ref"]) for s in entry["strata"]]
    except ConfigError:
        return False
    registry = TASK_SPECS[task].scenarios
    return all(selected_on_test(registry, c["scenario"], c.get("env"), scenario, env)
               for c in cfgs)


def _in_distribution(entry: Mapping[str, Any], suite: Mapping[str, Any]) -> bool | None:
    """True iff the training distribution of every stratum of a learned entry covers the suite
    (``smc_gym.scenarios.covers``); None for a baseline or a stratum with no run config."""
    from smc_gym.agents.learning.policy import read_run_config
    from smc_gym.scenarios import covers

    if entry["kind"] == "baseline":
        return None
    try:
        cfgs = [read_run_config(s["ref"]) for s in entry["strata"]]
    except ConfigError:
        return None
    registry = TASK_SPECS[suite["task"]].scenarios
    return all(covers(registry, c["scenario"], c.get("env") or {}, suite["scenario"],
                      suite["env"]) for c in cfgs)


def aggregate(cfg: Mapping[str, Any], outputs: Mapping[str, Any]) -> dict[str, Any]:
    """Every (entry, suite) and sweep point scored against the reference, and every rival
    head to head; all the verdicts of the report are one Holm family
    (:func:`smc_gym.agents.core.stats.apply_holm_report`), summarised per table in
    ``tables[task]``, ``sweeps[i]["family"]`` and ``rival_tables[task]``, and as a whole in
    ``family``.

    The bootstrap's smallest p-value is 2 / (B + 1); a family of m tests needs it well below
    alpha / m, or no cell of a large report could pass Holm. So a report whose family is too
    large for the default B is scored again with the B its size needs
    (:func:`smc_gym.agents.core.stats.resamples_for`), recorded in ``family["n_resamples"]``."""
    from smc_gym.agents.core.stats import DEFAULT_N_RESAMPLES, resamples_for

    out = _aggregate(cfg, outputs, DEFAULT_N_RESAMPLES)
    needed = resamples_for(out["family"]["comparisons"])
    if needed > DEFAULT_N_RESAMPLES:
        out = _aggregate(cfg, outputs, needed)
    out["family"]["n_resamples"] = needed  # resamples_for gives at least the default
    return out


def _aggregate(cfg: Mapping[str, Any], outputs: Mapping[str, Any],
               n_resamples: int) -> dict[str, Any]:
    from smc_gym.agents.core.stats import apply_holm_report

    ref_entry = {"label": cfg["reference"], "kind": "baseline", "tasks": list(TASK_SPECS),
                 "strata": [{"ref": cfg["reference"], "seed": None}]}
    entries = [ref_entry] + [e for e in cfg["entries"] if e["label"] != cfg["reference"]]
    rows = []
    for e in entries:
        compute = _compute(e)
        for suite in cfg["suites"]:
            if suite["task"] not in e["tasks"]:
                continue
            block = _score_block(cfg, outputs, e, suite["task"], suite["scenario"],
                                 suite["env"], suite["episodes"], n_resamples=n_resamples)
            row = {"task": suite["task"], "suite": suite["name"], "scenario": suite["scenario"],
                   "entry": e["label"], "kind": e["kind"], "reference": cfg["reference"],
                   "training_seeds": [s["seed"] for s in e["strata"]], **block,
                   "in_distribution": _in_distribution(e, suite)}
            if compute is not None:
                row["compute"] = dict(compute)
                if "score" in block and compute["cpu_seconds"] > 0:
                    row["compute"]["score_per_cpu_minute"] = (
                        block["score"].score_geomean / (compute["cpu_minutes_per_run"]))
            rows.append(row)
    # one Holm family for every verdict the report prints: its tables, sweeps and rivals
    families: dict[str, list[dict[str, Any]]] = {}
    for task in dict.fromkeys(r["task"] for r in rows):
        families[f"table {task}"] = [r["score"] for r in rows if r["task"] == task
                                     and "score" in r]
    sweeps = []
    for i, sw in enumerate(cfg["sweeps"]):
        curves, scored = [], []
        for e in entries:
            if sw["task"] not in e["tasks"]:
                continue
            points = []
            for v in sw["values"]:
                b = _score_block(cfg, outputs, e, sw["task"], sw["scenario"],
                                 {**sw["env"], sw["field"]: v}, sw["episodes"],
                                 n_resamples=n_resamples)
                if "score" in b:
                    scored.append(b["score"])
                points.append({"value": v, "n_episodes": b["n_episodes"],
                               "cost_mean": b.get("metrics", {}).get("cost", {}).get("mean"),
                               "failures": b.get("failures"), "errors": b["errors"],
                               "_score": b.get("score")})
            curves.append({"entry": e["label"], "points": points})
        families[f"sweep {i}"] = scored
        sweeps.append({**sw, "curves": curves})
    rivals = rival_rows(cfg, outputs, n_resamples)
    for task in dict.fromkeys(r["task"] for r in rivals):
        families[f"rivals {task}"] = [r["score"] for r in rivals
                                      if r["task"] == task and "score" in r]
    summary = apply_holm_report(families)
    tables = {task: summary[f"table {task}"] for task in dict.fromkeys(r["task"] for r in rows)}
    for i, sw in enumerate(sweeps):
        sw["family"] = summary[f"sweep {i}"]
        for c in sw["curves"]:  # the family's verdicts are in place; keep the keys a point shows
            for p in c["points"]:
                sc = p.pop("_score")
                if sc is not None:
                    p.update({k: getattr(sc, k) for k in SWEEP_SCORE_KEYS})
    rival_tables = {task: summary[f"rivals {task}"]
                    for task in dict.fromkeys(r["task"] for r in rivals)}
    return {"rows": rows, "tables": tables, "sweeps": sweeps, "rivals": rivals,
            "rival_tables": rival_tables, "family": {
                k: summary[next(iter(summary))][k] for k in ("comparisons", "alpha",
                                                             "correction", "min_effect")}
            if summary else None}


def rival_rows(cfg: Mapping[str, Any], outputs: Mapping[str, Any],
               n_resamples: int | None = None) -> list[dict[str, Any]]:
    """Every learned entry against every rival (``cfg["rivals"]``: baseline entries such as an
    SMC re-tuned on the entry's training distribution) and each pair of ``cfg["pairs"]``
    (a learner and the rival tuned with its budget), head to head on the same seeds of each
    suite both are scored on: the score is cost_rival / cost_entry, with the statistics of the
    main tables (their Holm family is the report's, :func:`aggregate`)."""
    by_label = {e["label"]: e for e in cfg["entries"]}
    # every learned entry against every rival, and the budget axis's pairs: each learner
    # against the rival side tuned with the same budget (smc_gym.agents.benchmark.budgets)
    meetings = [(e, by_label[name]) for name in cfg["rivals"] for e in cfg["entries"]
                if e["kind"] != "baseline"]
    meetings += [(by_label[a], by_label[b]) for a, b in cfg.get("pairs", [])]
    out = []
    for e, rival in meetings:
        name = rival["label"]
        (stratum,) = rival["strata"]
        for suite in cfg["suites"]:
            if suite["task"] not in e["tasks"] or suite["task"] not in rival["tasks"]:
                continue
            block = _score_block(cfg, outputs, e, suite["task"], suite["scenario"],
                                 suite["env"], suite["episodes"], against=stratum,
                                 n_resamples=n_resamples)
            out.append({"task": suite["task"], "suite": suite["name"],
                        "scenario": suite["scenario"], "entry": e["label"],
                        "kind": e["kind"], "reference": name,
                        "training_seeds": [s["seed"] for s in e["strata"]],
                        **{k: block[k] for k in ("n_strata", "n_episodes", "errors")},
                        **({"score": block["score"]} if "score" in block else {})})
    return out
