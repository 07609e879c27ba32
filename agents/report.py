"""The benchmark's outputs: ``results.json``, ``results.csv``, ``results.md`` and the plots.

``results.md`` has one table per task: rows are entries, columns suites, each cell the score
IQM (``cost_SMC / cost_entry``, above 1 is better than the SMC) with its 95 % stratified
bootstrap interval and the probability of improvement over the SMC; the best entry per column
is in bold, and a line names the differences that are not significant (the interval contains 1).
Then the key raw metrics, the compute of the learned entries, the degradation sweeps and the
paper's claims, each claim one row: claim, where in the paper, measured, holds or not.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from agents.rollout import atomic_write_bytes, strict_json

CSV_FIELDS = ("task", "suite", "scenario", "entry", "kind", "n_strata", "n_episodes",
              "failures", "score_iqm", "score_ci_lo", "score_ci_hi", "p_improve",
              "p_improve_ci_lo", "p_improve_ci_hi", "wins", "significant", "cost_mean",
              "cost_iqm", "metric_1", "metric_1_mean", "metric_2", "metric_2_mean",
              "env_steps", "cpu_seconds", "seconds", "score_per_cpu_minute", "errors")


def _write(path: Path, text: str) -> None:
    atomic_write_bytes(path, lambda tmp: Path(tmp).write_text(text))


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
    from agents.benchmark import KEY_METRICS

    out = []
    for r in rows:
        sc, comp = r.get("score", {}), r.get("compute") or {}
        m1, m2 = KEY_METRICS[r["task"]]
        ci, pci = sc.get("score_ci") or [None, None], sc.get("p_improve_ci") or [None, None]
        out.append({
            "task": r["task"], "suite": r["suite"], "scenario": r["scenario"],
            "entry": r["entry"], "kind": r["kind"], "n_strata": r["n_strata"],
            "n_episodes": r["n_episodes"], "failures": r.get("failures"),
            "score_iqm": sc.get("score_iqm"), "score_ci_lo": ci[0], "score_ci_hi": ci[1],
            "p_improve": sc.get("p_improve"), "p_improve_ci_lo": pci[0],
            "p_improve_ci_hi": pci[1], "wins": sc.get("wins"),
            "significant": sc.get("significant"), "cost_mean": _metric_mean(r, "cost"),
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
    return f"{per} ep." if n <= 1 else f"{n} seeds x {per} ep."


def markdown(result: Mapping[str, Any]) -> str:
    from agents.benchmark import KEY_METRICS

    cfg = result["config"]
    ref = cfg["reference"]
    lines = [f"# Benchmark `{cfg['name']}`", ""]
    if cfg.get("description"):
        lines += [cfg["description"].strip(), ""]
    lines += [f"`{result['command']}`, {result['created']}, {result['machine']}; "
              f"{result['seconds']:.0f} s.", "",
              f"Score = cost_{ref} / cost_entry per evaluation seed (above 1: better than "
              f"`{ref}`); IQM with its 95 % stratified bootstrap interval; P = probability of "
              f"improvement over `{ref}` (Mann-Whitney, on costs). Every entry is scored on the "
              f"same evaluation seeds (1 000 000 on); learned entries pool their training seeds "
              f"(strata).", ""]
    for task, rows in _by_task(result["rows"]).items():
        suites = _order([r["suite"] for r in rows])
        entries = _order([r["entry"] for r in rows])
        cell = {(r["entry"], r["suite"]): r for r in rows}
        best = {}
        for s in suites:
            scored = [(r["score"]["score_iqm"], r["entry"]) for r in rows
                      if r["suite"] == s and "score" in r]
            if scored:
                best[s] = max(scored)[1]
        lines += [f"## {task}", "", "| entry | " + " | ".join(f"`{s}`" for s in suites)
                  + " |", "|---" * (len(suites) + 1) + "|"]
        not_sig = []
        for e in entries:
            out = [f"`{e}`"]
            for s in suites:
                r = cell.get((e, s))
                if r is None:
                    out.append("")
                    continue
                if "score" not in r:
                    out.append("failed: " + "; ".join(r.get("errors", []))[:80])
                    continue
                sc = r["score"]
                txt = (f"{sc['score_iqm']:.3f} [{sc['score_ci'][0]:.3f}, {sc['score_ci'][1]:.3f}]"
                       f" · P {sc['p_improve']:.2f}")
                out.append(f"**{txt}**" if best.get(s) == e else txt)
                if e != ref and not sc["significant"]:
                    not_sig.append(f"`{e}` on `{s}`")
            lines.append("| " + " | ".join(out) + " |")
        lines.append("")
        lines.append("Not significantly different from the reference (interval contains 1): "
                     + (", ".join(not_sig) if not_sig else "none") + ".")
        m1, m2 = KEY_METRICS[task]
        lines += ["", f"| entry | suite | episodes | cost mean | cost IQM | {m1} | {m2} | "
                  f"failures | better than `{ref}` |", "|---" * 9 + "|"]
        for r in rows:
            if "metrics" not in r:
                continue
            c = r["metrics"]["cost"]
            lines.append(f"| `{r['entry']}` | `{r['suite']}` | {_strata_text(r)} | "
                         f"{_fmt(c['mean'])} | {_fmt(c['iqm'])} | {_fmt(_metric_mean(r, m1))} | "
                         f"{_fmt(_metric_mean(r, m2))} | {r['failures']} | "
                         f"{r['score']['wins']}/{r['n_episodes']} |")
        comp = [r for r in rows if r.get("compute")]
        if comp:
            lines += ["", "| learned entry | training runs | env steps per run | wall-clock s "
                      "per run | CPU s per run | score IQM per CPU-minute, per suite |",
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
    for sw in result["sweeps"]:
        extra = ", ".join(f"{k} = {v}" for k, v in sw.get("env", {}).items())
        lines += [f"## Degradation: {sw['task']} `{sw['scenario']}`, `{sw['field']}`"
                  + (f" ({extra})" if extra else ""), "",
                  "| entry | " + " | ".join(f"{v}" for v in sw["values"]) + " |",
                  "|---" * (len(sw["values"]) + 1) + "|"]
        for c in sw["curves"]:
            cells = [_fmt(p.get("score_iqm")) for p in c["points"]]
            lines.append(f"| `{c['entry']}` | " + " | ".join(cells) + " |")
        tr = sw.get("train_range")
        lines += ["", f"Score IQM per value ({sw['episodes']} episodes each)"
                  + (f"; training range {tr[0]} to {tr[1]}." if tr else "."), ""]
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
    if result.get("plots"):
        lines += ["## Plots", ""] + [f"- [{p}](plots/{p})" for p in result["plots"]] + [""]
    return "\n".join(lines)


def write_all(out_dir: Path, result: Mapping[str, Any]) -> None:
    """``results.json``, ``results.csv`` and ``results.md`` in ``out_dir`` (each atomically)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    _write(out_dir / "results.json", strict_json(result, indent=1) + "\n")
    _write(out_dir / "results.csv", to_csv(result["rows"]))
    _write(out_dir / "results.md", markdown(result))
