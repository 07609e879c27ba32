"""Write the README's "one figure a cell" tables from a quick benchmark's results.json.

    python -m scripts.readme_tables results/quick/results.json [--readme README.md]

Each table in README.md under "## Results, one figure a cell" keeps its rows' "what it is"
text; every other cell (the score to three decimals and its verdict mark) is rewritten from
the results, so the README never carries a figure the benchmark did not print. A row whose
entry is not in the results, or a result entry missing from the tables, is an error.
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path)
    ap.add_argument("--readme", type=Path, default=REPO / "README.md")
    args = ap.parse_args()
    result = json.loads(args.results.read_text())
    args.readme.write_text(rewrite(args.readme.read_text(), result))
    print(f"rewrote the tables of {args.readme}")


if __name__ == "__main__":
    main()
