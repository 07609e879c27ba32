"""Write the README's tables from benchmarks' results.json files.

    python -m scripts.readme_tables results/quick/results.json [results/budget_delay/results.json
                                    ...] [--readme README.md]

Each table in README.md under "## Results, one figure a cell" keeps its rows' "what it is"
text; every other cell (the score to three decimals and its verdict mark) is rewritten from
the quick benchmark's results, so the README never carries a figure the benchmark did not
print. A row whose entry is not in the results, or a result entry missing from the tables, is
an error.

A benchmark with a budget axis fills the block between ``<!-- budgets:NAME -->`` and
``<!-- /budgets:NAME -->`` (NAME its config's name) with one table per rival side: per
learner and suite, the smallest budget at which it is better than that rival tuned with the
same budget, with its score there (and the larger budgets at which it is not better, if any),
"not within" the largest budget with the score at it, or
"not measured at" the smallest budget with no scored comparison
(:func:`smc_gym.agents.benchmark.budgets.budget_outcome`, the report's own rule). A results
file whose block is missing is an error.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SECTION = "## Results, one figure a cell"
#: the verdict marks the README's legend explains
MARKS = {"better": "▲", "better typical, worse tail": "△", "better typical, tail not shown": "△?",
         "worse": "▼", "no difference": "·", "n = 1": "n=1",
         "selected on the test episode": "sel", "reference": "ref"}


def mark(score: dict) -> str:
    if score["verdict"] == "worse" and score.get("failures_entry_only"):
        return "▼✗"  # worse because it fails where the reference does not
    return MARKS[score["verdict"]]


def cell(row: dict) -> str:
    sc = row.get("score")
    if sc is None:
        return "failed"
    return f"{sc['score_geomean']:.3f} {mark(sc)}"


def rewrite(readme: str, result: dict) -> str:
    start = readme.index(SECTION)
    end = readme.index("\n## ", start + len(SECTION))
    rows = {(r["entry"], r["suite"]): r for r in result["rows"]}
    seen: set[str] = set()
    out = []
    header: list[str] | None = None
    for line in readme[start:end].split("\n"):
        cells = [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("|") \
            else None
        if cells and cells[0] == "entry":
            header = cells
        elif cells and header and not set(line) <= set("|-") and len(cells) == len(header):
            entry = cells[0].strip("`")
            suites = [h.strip("`") for h in header[2:]]
            missing = [s for s in suites if (entry, s) not in rows]
            if missing:
                raise SystemExit(f"readme_tables: {entry!r} has no result on {missing}")
            seen.add(entry)
            line = "| " + " | ".join(cells[:2] + [cell(rows[entry, s]) for s in suites]) + " |"
        elif not line.startswith("|"):
            header = None
        out.append(line)
    extra = sorted({r["entry"] for r in result["rows"]} - seen)
    if extra:
        raise SystemExit(f"readme_tables: entries without a README row: {extra}")
    return readme[:start] + "\n".join(out) + readme[end:]


def budget_tables(result: dict) -> list[str]:
    """The smallest-budget tables of a budget benchmark's results, one per rival side."""
    from smc_gym.agents.benchmark.budgets import budget_outcome, rivals_of

    cfg = result["config"]
    b = cfg["budgets"]
    task = b["sides"][0]["task"]
    suites = [s["name"] for s in cfg["suites"] if s["task"] == task]
    learners = [s["label"] for s in b["sides"] if s["kind"] == "learner"]
    lines: list[str] = []
    for rival in rivals_of(b):
        lines += [f"Against `{rival}` tuned with the same budget "
                  f"({', '.join(f'{m:g}' for m in b['cpu_minutes'])} CPU-min a side):", "",
                  "| learner | " + " | ".join(f"`{s}`" for s in suites) + " |",
                  "|---" * (len(suites) + 1) + "|"]
        for side in learners:
            out = []
            for suite in suites:
                o = budget_outcome(result["rivals"], side, suite, b["cpu_minutes"], rival)
                if o.kind == "better":
                    out.append(f"**{o.minutes:g} CPU-min** ({cell(o.row)}){o.lost()}")
                elif o.kind == "not within":
                    out.append(f"{o.words()} ({cell(o.row)} at {o.minutes:g})")
                else:  # a failed cell: no budget is named as smallest
                    out.append(o.words())
            lines.append(f"| `{side}` | " + " | ".join(out) + " |")
        lines.append("")
    return lines[:-1]


def rewrite_budgets(readme: str, result: dict) -> str:
    """``readme`` with its ``budgets:NAME`` block filled from ``result``."""
    name = result["config"]["name"]
    start, end = f"<!-- budgets:{name} -->", f"<!-- /budgets:{name} -->"
    if start not in readme or end not in readme:
        raise SystemExit(f"readme_tables: the README has no block {start} ... {end} for the "
                         f"budget benchmark {name!r}")
    head, rest = readme.split(start, 1)
    _, tail = rest.split(end, 1)
    return head + start + "\n" + "\n".join(budget_tables(result)) + "\n" + end + tail


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, nargs="+")
    ap.add_argument("--readme", type=Path, default=REPO / "README.md")
    args = ap.parse_args()
    readme = args.readme.read_text()
    for path in args.results:
        result = json.loads(path.read_text())
        readme = (rewrite_budgets(readme, result) if result["config"].get("budgets")
                  else rewrite(readme, result))
    args.readme.write_text(readme)
    print(f"rewrote the tables of {args.readme}")


if __name__ == "__main__":
    main()
