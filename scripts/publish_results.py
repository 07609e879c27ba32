"""Copy a benchmark's report and plots into the documentation.

    python -m scripts.publish_results results/delay [results/piezo ...] [--to docs/results]

``results/<name>/results.md`` becomes ``<to>/<name>.md`` and its ``plots/*.png`` become
``<to>/<name>/*.png``, with the report's plot links rewritten to match, so the published report
shows the plots it names (``tests/test_docs.py`` checks that every link in the documentation
resolves). Plots of an earlier publication of the same name are replaced, not merged. A
benchmark with a budget axis also gets each side's study, small (``result.json``: every
trial's point, value and CPU-seconds; ``sessions.json``; the chosen configs; never the journal
or the trials' run folders), in ``<to>/<name>/studies/<side>/``: the search behind every
budget's choice.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def publish(result_dir: Path, to: Path) -> Path:
    report = result_dir / "results.md"
    if not report.is_file():
        raise SystemExit(f"publish_results: {report} does not exist; give a folder that "
                         f"smc-gym benchmark wrote (results/<name>/)")
    name = result_dir.resolve().name
    plots = sorted((result_dir / "plots").glob("*.png"))
    dest = to / name
    if dest.exists():
        shutil.rmtree(dest)
    if plots:
        dest.mkdir(parents=True)
        for p in plots:
            shutil.copy2(p, dest / p.name)
    _copy_studies(result_dir, dest)
    text = re.sub(r"\]\(plots/", f"]({name}/", report.read_text())
    out = to / f"{name}.md"
    out.write_text(text)
    return out


#: what of a study folder is published: every trial's point, value and CPU-seconds
#: (``result.json``), the sessions' loads, the code digest and the chosen configs; the journal
#: and the trials' run folders stay in the runs folder (copy that to resume elsewhere)
STUDY_FILES = ("result.json", "sessions.json", "code.json", "config.yaml")


def _copy_studies(result_dir: Path, dest: Path) -> None:
    results = result_dir / "results.json"
    if not results.is_file():
        return
    budgets = json.loads(results.read_text()).get("config", {}).get("budgets")
    for side in (budgets or {}).get("sides", []):
        src, out = Path(side["study"]), dest / "studies" / side["label"]
        if not src.is_dir():
            continue
        out.mkdir(parents=True, exist_ok=True)
        for f in STUDY_FILES:
            if (src / f).is_file():
                shutil.copy2(src / f, out / f)
        if (src / "chosen").is_dir():
            shutil.copytree(src / "chosen", out / "chosen", dirs_exist_ok=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", type=Path, help="benchmark output folders")
    ap.add_argument("--to", type=Path, default=REPO / "docs" / "results")
    args = ap.parse_args()
    for r in args.results:
        print(publish(r, args.to))


if __name__ == "__main__":
    main()
