"""The benchmark's outputs: ``results.json``, ``results.csv``, ``results.md`` and the plots.

``results.md`` has one table per task: rows are entries, columns suites, each cell (the
definitions are :mod:`smc_gym.agents.core.stats`'s)::

    1.069 [1.004, 1.135] · seeds [0.98, 1.16] · won 59/100 · fail 0 · wrecks 1 · tail 1.19 ·
    better · 5 training seeds

(one line in the table): the geometric-mean score ``cost_SMC / cost_entry`` with its 95 % paired
bootstrap interval, the t-interval over the training seeds' scores (several seeds only), the
seeds won out of those shared with the SMC (ties count neither way here, a half in
``p_improve``), the entry's failed episodes, its wrecks (episodes costing more than 10x the
SMC's; shown when there are some), the tail ratio (the SMC's worst-tenth mean cost over the
entry's), the verdict (``better``, ``better typical, worse tail``, ``better typical, tail not
shown``, ``worse``, ``no difference``; ``not tested`` for n = 1) and what the interval covers
(the training seeds behind the cell; one stratum: evaluation noise only; fewer than
``MIN_TRAINING_SEEDS`` marked). A suite with one distinct episode shows n = 1 with no interval.
A ``†`` marks a suite the entry's training distribution covers (row key ``in_distribution``).
The best ``better`` cell per column is in bold. Under each table: how many comparisons it makes
and how many the report makes (all of them one Holm family), the rules, and the cells per
verdict. Then the key raw metrics, the compute of the learned entries, the head-to-head tables
against the config's ``rivals`` (the same cell, scored as cost_rival / cost_entry), the
degradation sweeps (geometric-mean score with its interval and verdict per value) and the
paper's claims, each claim one row: claim, where in the paper, measured, holds or not.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from smc_gym.agents.core.io import atomic_write_text, strict_json
from smc_gym.agents.core.stats import TAIL_MARGIN, Comparison

CSV_FIELDS = ("task", "suite", "scenario", "entry", "kind", "in_distribution", "n_strata",
              "n_episodes", "distinct_episodes", "deterministic", "failures",
              "failures_reference", "failures_entry_only", "score_geomean", "score_ci_lo",
              "score_ci_hi", "p_improve", "p_improve_ci_lo", "p_improve_ci_hi", "wins", "ties",
              "mean_ratio", "cost_worst_decile", "cost_worst_decile_reference", "tail_ratio",
              "tail_ratio_ci_lo", "tail_ratio_ci_hi", "wrecks", "seed_ci_lo", "seed_ci_hi",
              "seed_p", "p_value", "p_holm", "comparisons", "verdict", "method_claim",
              "cost_mean", "cost_iqm",
              "metric_1", "metric_1_mean", "metric_2", "metric_2_mean", "env_steps",
              "cpu_seconds", "seconds", "score_per_cpu_minute", "errors")
#: marks of the verdicts in the sweep tables
SWEEP_MARKS = {"better": " ▲", "better typical, worse tail": " △ worse tail",
               "better typical, tail not shown": " △ tail not shown", "worse": " ▼",
               "no difference": "", "n = 1": " (n = 1)",
               "selected on the test episode": " (selected on the test episode)",
               "reference": ""}
IN_DISTRIBUTION = "†"


def _fmt(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "–"
    if x == 0 or 1e-3 <= abs(x) < 1e4:
        return f"{x:.{digits}g}"
    return f"{x:.{max(digits - 1, 1)}e}"


def _cell(text: str) -> str:
    """Text for a Markdown table cell: a literal ``|`` would end the cell."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def _metric_mean(row: Mapping[str, Any], name: str) -> float | None:
    return row.get("metrics", {}).get(name, {}).get("mean")


def csv_rows(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    from smc_gym.tasks import TASK_SPECS

    out = []
    for r in rows:
        # a cell that could not be compared has no score: its figures are empty
        score = Comparison.of(r.get("score"))
        sc = score.as_dict() if score is not None else {}
        comp = r.get("compute") or {}
        m1, m2 = TASK_SPECS[r["task"]].key_metrics
        ci, pci = sc.get("score_ci") or [None, None], sc.get("p_improve_ci") or [None, None]
        tci, sci = sc.get("tail_ratio_ci") or [None, None], sc.get("seed_ci") or [None, None]
        out.append({
            "task": r["task"], "suite": r["suite"], "scenario": r["scenario"],
            "entry": r["entry"], "kind": r["kind"], "in_distribution": r.get("in_distribution"),
            "n_strata": r["n_strata"], "n_episodes": r["n_episodes"],
            "distinct_episodes": sc.get("distinct_episodes"),
            "deterministic": sc.get("deterministic"), "failures": r.get("failures"),
            "failures_reference": sc.get("failures_reference"),
            "failures_entry_only": sc.get("failures_entry_only"),
            "score_geomean": sc.get("score_geomean"), "score_ci_lo": ci[0], "score_ci_hi": ci[1],
            "p_improve": sc.get("p_improve"), "p_improve_ci_lo": pci[0],
            "p_improve_ci_hi": pci[1], "wins": sc.get("wins"), "ties": sc.get("ties"),
            "mean_ratio": sc.get("mean_ratio"), "cost_worst_decile": sc.get("cost_worst_decile"),
            "cost_worst_decile_reference": sc.get("cost_worst_decile_reference"),
            "tail_ratio": sc.get("tail_ratio"), "tail_ratio_ci_lo": tci[0],
            "tail_ratio_ci_hi": tci[1], "wrecks": sc.get("wrecks"), "seed_ci_lo": sci[0],
            "seed_ci_hi": sci[1], "seed_p": sc.get("seed_p"),
            "p_value": sc.get("p_value"), "p_holm": sc.get("p_holm"),
            "comparisons": sc.get("comparisons"), "verdict": sc.get("verdict"),
            "method_claim": sc.get("method_claim"), "cost_mean": _metric_mean(r, "cost"),
            "cost_iqm": r.get("metrics", {}).get("cost", {}).get("iqm"),
            "metric_1": m1, "metric_1_mean": _metric_mean(r, m1), "metric_2": m2,
            "metric_2_mean": _metric_mean(r, m2), "env_steps": comp.get("env_steps"),
            "cpu_seconds": comp.get("cpu_seconds"), "seconds": comp.get("seconds"),
            "score_per_cpu_minute": comp.get("score_per_cpu_minute"),
            "errors": "; ".join(r.get("errors", []))})
    return out


def to_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, lineterminator="\n")
    w.writeheader()
    for r in csv_rows(rows):
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    return buf.getvalue()


def _by_task(rows: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    out: dict[str, list[Mapping[str, Any]]] = {}
    for r in rows:
        out.setdefault(r["task"], []).append(r)
    return out


def _order(seq: Sequence[str]) -> list[str]:
    return list(dict.fromkeys(seq))


def _strata_text(r: Mapping[str, Any]) -> str:
    n = r["n_strata"]
    per = r["n_episodes"] // max(n, 1)
    if getattr(r.get("score"), "deterministic", None):
        one = f"1 distinct ep. ({per} identical)"
        return one if n <= 1 else f"{n} seeds x {one}"
    return f"{per} ep." if n <= 1 else f"{n} seeds x {per} ep."


def _won(sc: Comparison) -> str:
    return f"{sc.wins}/{sc.distinct_episodes}"


def seeds_text(r: Mapping[str, Any]) -> str:
    """What stands behind a cell's interval: its training seeds, or evaluation noise only."""
    from smc_gym.agents.core.stats import EVALUATION_NOISE_ONLY, MIN_TRAINING_SEEDS

    n = r["n_strata"]
    who = "baseline" if r["kind"] == "baseline" else "1 training seed"
    if getattr(r.get("score"), "deterministic", None):  # no interval: nothing for noise to cover
        return who if n <= 1 else f"{n} training seeds"
    if n <= 1:
        return f"{who}: {EVALUATION_NOISE_ONLY}"
    return f"{n} training seeds" + (f" (< {MIN_TRAINING_SEEDS}: not a method claim)"
                                    if n < MIN_TRAINING_SEEDS else "")


def headline(r: Mapping[str, Any]) -> str:
    """One headline cell (the format in the module docstring); no bold, no marker."""
    sc = r["score"]
    fail = "–" if sc.failures is None else sc.failures
    if sc.verdict == "reference":
        return f"{sc.score_geomean:.3f} · reference · fail {fail}"
    if sc.deterministic:
        per = "" if r["n_strata"] <= 1 else f" per training seed ({r['n_strata']})"
        head = f"{sc.score_geomean:.3f} · n = 1{per}, no interval"
    elif sc.score_ci is None:  # selected on the test episode: shown, not tested
        head = f"{sc.score_geomean:.3f} · no interval"
    else:
        lo, hi = sc.score_ci
        head = f"{sc.score_geomean:.3f} [{lo:.3f}, {hi:.3f}]"
    verdict = sc.verdict
    if verdict == "n = 1":
        verdict = "not tested"
    elif verdict == "worse" and sc.failures_entry_only:
        verdict = f"worse: fails where `{r['reference']}` does not"
    tail = f"tail {sc.tail_ratio:.3g}" if sc.tail_ratio is not None else \
        f"mean-ratio {sc.mean_ratio:.3g}"
    wrecks = f" · wrecks {sc.wrecks}" if sc.wrecks else ""
    seed_ci = ""
    if sc.seed_ci:
        seed_ci = f" · seeds [{sc.seed_ci[0]:.3f}, {sc.seed_ci[1]:.3f}]"
    raised = sum("counted as failed" in e for e in r.get("errors", ()))
    crash = f" ({raised} evaluation{'s' if raised > 1 else ''} raised)" if raised else ""
    return (f"{head}{seed_ci} · won {_won(sc)} · fail {fail}{crash}{wrecks} · {tail} · "
            f"{verdict} · {seeds_text(r)}")


def _family_lines(family: Mapping[str, Any], ref: str, heads: bool = False) -> list[str]:
    """The Holm statement under a table; ``heads``: a head-to-head table, where each cell is
    tested against its own rival (``ref`` is then the words for it)."""
    m = family["comparisons"]
    alpha, effect = family["alpha"], family["min_effect"]
    against = ref if heads else f"`{ref}`"
    untested = "the n = 1 cells" if heads else "the reference's own row and the n = 1 cells"
    here = family.get("table_comparisons", m)
    rows = family.get("rows_tested", m)
    # rows that repeat one test (two budgets with one choice, against one rival choice)
    repeats = (f"; of the {rows} tested rows, one that repeats another's test (the same costs "
               f"on the same seeds against the same reference costs) counts once"
               if rows > m else "")
    scope = (f"{here} comparison{'s' if here != 1 else ''} against {against} in this table, "
             f"{m} distinct test{'s' if m != 1 else ''} in the whole report"
             if family.get("family") == "report" else
             f"{m} comparison{'s' if m != 1 else ''} against {against} in this table")
    text = (f"{scope} ({untested} are not tested{repeats}). Holm's step-down correction holds the "
            f"family-wise error of all {m} at {alpha * 100:g} %. `better` and `worse` need a "
            f"Holm-adjusted p < {alpha:g} against the minimum effect (H0: the geometric-mean "
            f"ratio within {1 + effect:g} and 1/{1 + effect:g}), and for a learned entry with "
            f"several training seeds a t-test over the seeds' scores at the same level; "
            f"`better` also needs the tail (the mean cost of each side's worst tenth of "
            f"episodes) shown not worse by more than {TAIL_MARGIN:.0%} (else `better typical, "
            f"worse tail` or `tail not shown`); an entry that fails on a seed where {against} "
            f"does not, or fails earlier, is `worse` whatever its score.")
    if m and family.get("p_floor") is not None and m * family["p_floor"] >= alpha:
        text += (f" With {m} comparisons no cell can pass: the bootstrap's smallest p-value is "
                 f"{family['p_floor']:.2g}; raise n_resamples.")
    return [text]


def _verdict_lines(rows: Sequence[Mapping[str, Any]], ref: str, where) -> list[str]:
    out = []
    for verdict, title in (("better", "Better than"),
                           ("better typical, worse tail", "Better typically, worse in the tail, "
                                                          "than"),
                           ("better typical, tail not shown", "Better typically, tail not "
                                                              "shown, than"),
                           ("worse", "Worse than"),
                           ("selected on the test episode", "Selected on the test episode (not "
                                                            "tested) against"),
                           ("no difference", "No difference of at least 1 % shown from"),
                           ("n = 1", "One distinct episode (n = 1, not tested) against")):
        cells = [where(r) for r in rows if getattr(r.get("score"), "verdict", None) == verdict]
        out.append(f"{title} `{ref}`: " + (", ".join(cells) if cells else "none") + ".")
    return out


def typed(result: Mapping[str, Any]) -> dict[str, Any]:
    """``result`` with each row's and rival's ``score`` a :class:`Comparison` (a result read
    back from ``results.json`` holds their JSON records)."""
    def rows(rs):
        return [{**r, "score": Comparison.of(r["score"])} if "score" in r else r for r in rs]
    return {**result, "rows": rows(result.get("rows", [])),
            "rivals": rows(result.get("rivals", []))}


def records(result: Mapping[str, Any]) -> dict[str, Any]:
    """``result`` as JSON records: each row's and rival's :class:`Comparison` as its
    :meth:`~Comparison.as_dict` (the inverse of :func:`typed`)."""
    def rows(rs):
        return [{**r, "score": r["score"].as_dict()} if isinstance(r.get("score"), Comparison)
                else r for r in rs]
    return {**result, "rows": rows(result.get("rows", [])),
            "rivals": rows(result.get("rivals", []))}


def markdown(result: Mapping[str, Any]) -> str:
    from smc_gym.agents.core.stats import MIN_TRAINING_SEEDS
    from smc_gym.tasks import TASK_SPECS

    result = typed(result)
    cfg = result["config"]
    ref = cfg["reference"]
    lines = [f"# Benchmark `{cfg['name']}`", ""]
    if cfg.get("description"):
        lines += [cfg["description"].strip(), ""]
    lines += [f"`{result['command']}`, {result['created']}, {result['machine']}; "
              f"{result['seconds']:.0f} s.", "",
              f"Score = geometric mean over the evaluation seeds of cost_{ref} / cost_entry "
              f"(above 1: better than `{ref}`) with its 95 % paired bootstrap interval "
              f"(training seeds, then the evaluation seeds they share, when there are "
              f"several); won = seeds where the entry cost less than `{ref}` on the same "
              f"seed; fail = failed episodes; "
              f"wrecks = episodes costing more than 10x `{ref}`'s on the same seed; tail = "
              f"the tail ratio, the mean cost of `{ref}`'s worst tenth of episodes over the "
              f"entry's (above 1: a lighter tail); seeds = the t-interval over the training "
              f"seeds' scores. Every entry is "
              f"scored on the same evaluation seeds (1 000 000 on). A cell's interval covers "
              f"evaluation noise only when it has one training seed (or is a baseline); a claim "
              f"about a learning method needs at least {MIN_TRAINING_SEEDS} training seeds. A "
              f"suite that samples nothing is one episode (n = 1): no interval, no test.", ""]
    tables = result.get("tables", {})
    for task, rows in _by_task(result["rows"]).items():
        suites = _order([r["suite"] for r in rows])
        entries = _order([r["entry"] for r in rows])
        cell = {(r["entry"], r["suite"]): r for r in rows}
        best = {}
        for s in suites:
            scored = [(r["score"].score_geomean, r["entry"]) for r in rows
                      if r["suite"] == s and getattr(r.get("score"), "verdict", None) == "better"]
            if scored:
                best[s] = max(scored)[1]
        lines += [f"## {task}", "", "| entry | " + " | ".join(f"`{s}`" for s in suites)
                  + " |", "|---" * (len(suites) + 1) + "|"]
        marked = False
        for e in entries:
            out = [f"`{e}`"]
            for s in suites:
                r = cell.get((e, s))
                if r is None:
                    out.append("")
                    continue
                if "score" not in r:
                    out.append(_cell("failed: " + "; ".join(r.get("errors", []))[:80]))
                    continue
                txt = headline(r)
                txt = f"**{txt}**" if best.get(s) == e else txt
                if r.get("in_distribution"):
                    txt = f"{IN_DISTRIBUTION} {txt}"
                    marked = True
                out.append(_cell(txt))
            lines.append("| " + " | ".join(out) + " |")
        lines.append("")
        if marked:
            lines += [f"{IN_DISTRIBUTION} in distribution: the entry's training distribution "
                      f"covers this suite.", ""]
        family = tables.get(task)
        if family is not None:
            lines += _family_lines(family, ref) + [""]
        lines += _verdict_lines(rows, ref, lambda r: f"`{r['entry']}` on `{r['suite']}`")
        m1, m2 = TASK_SPECS[task].key_metrics
        lines += ["", f"| entry | suite | episodes | cost mean | cost IQM | worst-decile cost | "
                  f"{m1} | {m2} | failures | won against `{ref}` | p (Holm) | verdict |",
                  "|---" * 12 + "|"]
        for r in rows:
            if "metrics" not in r:
                continue
            c, sc = r["metrics"]["cost"], r["score"]
            lines.append(f"| `{r['entry']}` | `{r['suite']}` | {_strata_text(r)} | "
                         f"{_fmt(c['mean'])} | {_fmt(c['iqm'])} | "
                         f"{_fmt(sc.cost_worst_decile)} | {_fmt(_metric_mean(r, m1))} | "
                         f"{_fmt(_metric_mean(r, m2))} | {r['failures']} | {_won(sc)} | "
                         f"{_fmt(sc.p_holm, 2)} | {sc.verdict} |")
        comp = [r for r in rows if r.get("compute")]
        if comp:
            lines += ["", "| learned entry | training runs | env steps per run | wall-clock s "
                      "per run | CPU s per run | score per CPU-minute, per suite |",
                      "|---|---|---|---|---|---|"]
            for e in _order([r["entry"] for r in comp]):
                rs = [r for r in comp if r["entry"] == e]
                c = rs[0]["compute"]
                per = ", ".join(f"`{r['suite']}` {_fmt(r['compute'].get('score_per_cpu_minute'))}"
                                for r in rs)
                lines.append(f"| `{e}` | {c['runs']} | {_fmt(c['env_steps'] / c['runs'])} | "
                             f"{_fmt(c['seconds'] / c['runs'])} | "
                             f"{_fmt(c['cpu_seconds'] / c['runs'])} | {per} |")
        lines.append("")
    if cfg.get("budgets"):
        lines += budget_lines(cfg, result)
    lines += _rival_lines(result.get("rivals", []), result.get("rival_tables", {}))
    for sw in result["sweeps"]:
        extra = ", ".join(f"{k} = {v}" for k, v in sw.get("env", {}).items())
        lines += [f"## Degradation: {sw['task']} `{sw['scenario']}`, `{sw['field']}`"
                  + (f" ({extra})" if extra else ""), "",
                  "| entry | " + " | ".join(f"{v}" for v in sw["values"]) + " |",
                  "|---" * (len(sw["values"]) + 1) + "|"]
        for c in sw["curves"]:
            cells = [_cell(sweep_cell(p)) for p in c["points"]]
            lines.append(f"| `{c['entry']}` | " + " | ".join(cells) + " |")
        tr = sw.get("train_range")
        lines += ["", f"Geometric-mean score per value with its 95 % interval ({sw['episodes']} "
                  f"episodes each, the same seeds for every entry)"
                  + (f"; training range {tr[0]} to {tr[1]}." if tr else ".")
                  + " ▲ better, △ better typically but not in the tail, ▼ worse, no mark: no "
                  "difference of at least 1 % shown."]
        if sw.get("family") is not None:
            lines += [""] + _family_lines(sw["family"], ref)
        lines.append("")
    if result.get("learning"):
        lines += _learning_lines(result["learning"])
    if result.get("claims"):
        lines += ["## The paper's claims", "", "| claim | where | measured | holds | under |",
                  "|---|---|---|---|---|"]
        for c in result["claims"]:
            if not c.get("ok", True):
                lines.append(f"| {c.get('name')} | | failed: {c.get('error')} | – | |")
                continue
            lines.append(f"| {_cell(c['claim'])} | {_cell(c['where'])} | "
                         f"{_cell(c['measured'])} | {'yes' if c['holds'] else 'no'} | "
                         f"{_cell(c.get('conditions', ''))} |")
        lines.append("")
    if result.get("failed_cells"):
        lines += ["## Failed cells", ""]
        lines += [f"- `{f['key']}`: {f['error']}" for f in result["failed_cells"]]
        lines.append("")
    if result.get("stale_runs"):
        lines += ["## Runs trained by other code", "",
                  "Scored as they are (`--keep-runs`); today's code might train them otherwise:",
                  ""]
        lines += [f"- `{r['run_dir']}`: {r['why']}" for r in result["stale_runs"]]
        lines.append("")
    if result.get("plots"):
        lines += ["## Plots", ""] + [f"- [{p}](plots/{p})" for p in result["plots"]] + [""]
    return "\n".join(lines)


def budget_lines(cfg: Mapping[str, Any], result: Mapping[str, Any]) -> list[str]:
    """The budget axis (:mod:`smc_gym.agents.benchmark.budgets`): what each side spent and
    chose at each budget, and per suite the smallest budget at which a learner beats the
    rival tuned with the same budget."""
    import math

    from smc_gym.agents.benchmark.budgets import budget_outcome, level_label, rivals_of

    b = cfg["budgets"]
    task = b["sides"][0]["task"]
    comp = {r["entry"]: r.get("compute") for r in result["rows"] if r.get("compute")}
    budgets = ", ".join(f"{m:g}" for m in b["cpu_minutes"])
    lines = [f"## Score against budget ({task})", "",
             f"Each side tuned by `smc-gym tune` at each budget ({budgets} CPU-min), one "
             f"trial at a time: the choice at a budget is the best complete trial among the "
             f"trials that fit in it. A budget counts the CPU-s of the tuning trials, "
             f"validation included, each measured in the process that ran it. A learner's "
             f"chosen config (its trial length included) is trained again on training seeds "
             f"{', '.join(map(str, b['seeds']))} to score it (`<side>@<budget>min` rows above); "
             f"that measurement is not charged to the budget, and its CPU-s per run are shown. "
             f"Each learner meets {_names(rivals_of(b))} tuned with the same budget head to head "
             f"(below). "
             f"Plots: `budgets_{task}.png` (score against budget), `search_{task}.png` (each "
             f"side's search).", "",
             "| side | budget | CPU-s spent | trials | chosen trial | its validation cost | "
             "its env steps | re-training CPU-s per run | highest 1-min load |",
             "|---|---|---|---|---|---|---|---|---|"]
    for lv in cfg.get("budget_levels", []):
        c = comp.get(lv.get("entry") or "")
        load_text = _fmt(lv.get("max_load"), 2)
        if lv.get("entry") is None:
            lines.append(f"| `{lv['side']}` | {lv['cpu_minutes']:g} CPU-min | "
                         f"{_fmt(lv.get('spent_cpu_seconds'))} | {lv.get('trials', '–')} | "
                         f"{lv['why']} | – | – | – | {load_text} |")
            continue
        lines.append(f"| `{lv['side']}` | {lv['cpu_minutes']:g} CPU-min | "
                     f"{_fmt(lv['spent_cpu_seconds'])} | {lv['trials']} | {lv['trial']} | "
                     f"{_fmt(math.exp(lv['value']))} | {_fmt(lv.get('trial_env_steps'))} | "
                     f"{_fmt(c['cpu_seconds'] / c['runs']) if c else '–'} | {load_text} |")
    suites = _order([s["name"] for s in cfg["suites"] if s["task"] == task])
    learners = [s["label"] for s in b["sides"] if s["kind"] == "learner"]
    pairs = [r for r in result.get("rivals", []) if r["reference"] in
             {level_label(x, m) for x in rivals_of(b) for m in b["cpu_minutes"]}]
    for rival in rivals_of(b):
        lines += ["", f"The smallest budget at which each learner is `better` than `{rival}` "
                  f"tuned with the same budget:", "",
                  "| learner | " + " | ".join(f"`{s}`" for s in suites) + " |",
                  "|---" * (len(suites) + 1) + "|"]
        for side in learners:
            lines.append(f"| `{side}` | " + " | ".join(
                budget_outcome(pairs, side, s, b["cpu_minutes"], rival).words()
                for s in suites) + " |")
    return lines + [""]


def _names(labels: Sequence[str]) -> str:
    quoted = [f"`{x}`" for x in labels]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " and " + quoted[-1]


def _rival_lines(rivals: Sequence[Mapping[str, Any]],
                 tables: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Per task: every learned entry against every rival, head to head on the same seeds."""
    lines: list[str] = []
    for task, rows in _by_task(rivals).items():
        suites = _order([r["suite"] for r in rows])
        names = _order([r["reference"] for r in rows])
        cell = {(r["entry"], r["reference"], r["suite"]): r for r in rows}
        lines += [f"## {task}: head to head against {', '.join(f'`{n}`' for n in names)}", "",
                  "Score = geometric mean of cost_rival / cost_entry on the same evaluation "
                  "seeds (above 1: the learned entry is cheaper than that rival).", "",
                  "| entry | against | " + " | ".join(f"`{s}`" for s in suites) + " |",
                  "|---" * (len(suites) + 2) + "|"]
        for e in _order([r["entry"] for r in rows]):
            for n in names:
                if not any((e, n, s) in cell for s in suites):
                    continue  # a pair that never met (the budget axis pairs equal budgets)
                out = [f"`{e}`", f"`{n}`"]
                for s in suites:
                    r = cell.get((e, n, s))
                    if r is None:
                        out.append("")
                    elif "score" not in r:
                        out.append(_cell("failed: " + "; ".join(r.get("errors", []))[:80]))
                    else:
                        out.append(_cell(headline(r)))
                lines.append("| " + " | ".join(out) + " |")
        lines.append("")
        family = tables.get(task)
        if family is not None:
            lines += _family_lines(family, "its rival", heads=True) + [""]
        for n in names:
            lines += _verdict_lines([r for r in rows if r["reference"] == n], n,
                                    lambda r: f"`{r['entry']}` on `{r['suite']}`")
        lines.append("")
    return lines


def _when(t: Mapping[str, Any] | None) -> str:
    if t is None:
        return "never"
    return f"{t['steps']:.3g} steps, {t['cpu_seconds']:.3g} CPU-s"


def _learning_lines(learning: Sequence[Mapping[str, Any]]) -> list[str]:
    """When each learned entry reached each baseline on validation (its learning curve)."""
    lines = ["## Learning curves and cost", "",
             "Validation cost while training (the geometric mean over the validation "
             "episodes, the statistic of the score and of model selection), from each run's "
             "own validations, against each baseline on the same validation seeds, scenario "
             "and overrides (plots "
             "`learning_*.png`). Parity: the median over training seeds at or below the "
             "baseline's validation cost; better on every seed: all seeds below it (a sign test "
             "at p = 1/32 with 5 seeds; not reported with fewer). CPU-s are the slowest seed's. "
             "A hybrid starts as its base controller, so its parity with that base is at 0 "
             "steps.",
             "", "| task | learned entry | scenario | seeds | baseline | its validation cost | "
             "parity | better on every seed |", "|---" * 8 + "|"]
    for c in learning:
        for b, t in c["times"].items():
            better = "–" if t["seeds"] < 5 else _when(t["better_all_seeds"])
            lines.append(f"| {c['task']} | `{c['label']}` | `{c['scenario']}` | {t['seeds']} | "
                         f"`{b}` | {_fmt(t['level'])} | {_when(t['parity'])} | {better} |")
    return lines + [""] + _trend_lines(learning)


def _trend_lines(learning: Sequence[Mapping[str, Any]]) -> list[str]:
    """Whether each learned entry's training settled: the last half of each seed's curve."""
    from smc_gym.agents.benchmark.curves import MIN_TREND_POINTS

    rows = [c for c in learning if any(t is not None for t in c.get("trend", []))]
    if not rows:
        return []
    lines = ["Did training settle? Over the last half of each training seed's validations: "
             "Kendall's tau of cost against steps (below 0: still falling), the seeds whose "
             "cost still rises (one-sided p < 0.05), and the largest cost there above the best "
             f"validation so far. Seeds with fewer than {MIN_TREND_POINTS} validations in their "
             "last half are left out.", "",
             "| task | learned entry | seeds | Kendall's tau per seed | still rising | "
             "largest rise above the best so far |", "|---" * 6 + "|"]
    for c in rows:
        ts = [t for t in c["trend"] if t is not None]
        taus = ", ".join(f"{t['tau']:+.2f}" for t in ts)
        rising = sum(t["p_rise"] < 0.05 for t in ts)
        rise = max(t["max_rise"] for t in ts)
        lines.append(f"| {c['task']} | `{c['label']}` | {len(ts)} | {taus} | {rising} of "
                     f"{len(ts)} | {rise:.0%} |")
    return lines + [""]


def sweep_cell(p: Mapping[str, Any]) -> str:
    """One sweep point: ``score [low, high]`` and the verdict's mark (and failures, if any)."""
    if p.get("score_geomean") is None:
        return "–"
    if p["verdict"] == "reference":
        txt = f"{p['score_geomean']:.3f}"
    elif p.get("score_ci") is None:
        txt = f"{p['score_geomean']:.3f}"
    else:
        txt = f"{p['score_geomean']:.3f} [{p['score_ci'][0]:.3f}, {p['score_ci'][1]:.3f}]"
    txt += SWEEP_MARKS.get(p["verdict"], "")
    if p.get("failures"):
        txt += f" · fail {p['failures']}"
    return txt


def write_all(out_dir: Path, result: Mapping[str, Any]) -> None:
    """``results.json``, ``results.csv`` and ``results.md`` in ``out_dir`` (each atomically)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / "results.json", strict_json(records(result), indent=1) + "\n")
    atomic_write_text(out_dir / "results.csv", to_csv(result["rows"]))
    atomic_write_text(out_dir / "results.md", markdown(result))
