"""Copy a benchmark's report and plots into the documentation.

    python -m scripts.publish_results results/delay [results/piezo ...] [--to docs/results]

``results/<name>/results.md`` becomes ``<to>/<name>.md`` and its ``plots/*.png`` become
``<to>/<name>/*.png``, with the report's plot links rewritten to match, so the published report
shows the plots it names (``tests/test_docs.py`` checks that every link in the documentation
resolves). Plots of an earlier publication of the same name are replaced, not merged.
"""

from __future__ import annotations

import argparse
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
    text = re.sub(r"\]\(plots/", f"]({name}/", report.read_text())
    out = to / f"{name}.md"
    out.write_text(text)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", type=Path, help="benchmark output folders")
    ap.add_argument("--to", type=Path, default=REPO / "docs" / "results")
    args = ap.parse_args()
    for r in args.results:
        print(publish(r, args.to))


if __name__ == "__main__":
    main()
