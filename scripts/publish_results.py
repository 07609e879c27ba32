"""Copy a benchmark's report and plots into the documentation.

    python -m scripts.publish_results results/delay [results/piezo ...] [--to docs/results]

``results/<name>/results.md`` becomes ``<to>/<name>.md`` and its ``plots/*.png`` become
``<to>/<name>/*.png``, with the report's plot links rewritten to match, so the published report
shows the plots it names (``tests/test_docs.py`` checks that every link in the documentation
resolves). Plots of an earlier publication of the same name are replaced, not merged. A
benchmark with a budget axis also gets each side's study, small, in
``<to>/<name>/studies/<side>/``: the search behind every budget's choice. ``trials.csv.gz`` has
a row per trial (the columns of :data:`TRIAL_COLUMNS` and its point; a study of the SMC's gains
has tens of thousands), ``summary.json`` the study's ``result.json`` without its trials (best
trial, spent, command, versions), beside ``sessions.json``, ``code.json``, its config and the
chosen configs; never the journal or the trials' run folders. The budget figures
(``budgets_<task>.png`` from ``results.json``, ``search_<task>.png`` from the studies) are drawn
again with this checkout's plotting, so a benchmark that ran for days in a frozen checkout is
published with today's figures; a report without a search figure gets it linked at its end. A
study's folder is found where the benchmark recorded it, relative to this directory or to the
checkout the benchmark ran in (``<checkout>/results/<name>/``); a study found in neither is a
one-line error before anything is replaced.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import io
import json
import re
import shutil
import tempfile
from pathlib import Path

from smc_gym.agents.core.io import atomic_write_text

REPO = Path(__file__).resolve().parents[1]


def publish(result_dir: Path, to: Path) -> Path:
    report = result_dir / "results.md"
    if not report.is_file():
        raise SystemExit(f"publish_results: {report} does not exist; give a folder that "
                         f"smc-gym benchmark wrote (results/<name>/)")
    name = result_dir.resolve().name
    budgets = _budgets(result_dir)
    # every study found before anything is replaced
    sides = [{**s, "study": str(study_dir(result_dir, s))} for s in budgets["sides"]] \
        if budgets else []
    plots = sorted((result_dir / "plots").glob("*.png"))
    text = re.sub(r"\]\(plots/", f"]({name}/", report.read_text())
    to.mkdir(parents=True, exist_ok=True)
    # built beside the publication and swapped in whole: a failure leaves the last one as it was
    staging = Path(tempfile.mkdtemp(prefix=f".{name}.", dir=to))
    staging.chmod(0o755)  # mkdtemp's is 0o700
    try:
        for p in plots:
            shutil.copy2(p, staging / p.name)
        _copy_studies(sides, staging, result_dir.resolve().parents[1])
        _budgets_plot(result_dir, staging)
        drawn = _search_plot(budgets, sides, staging)
    except BaseException:
        shutil.rmtree(staging)
        raise
    if drawn and f"]({name}/{drawn})" not in text:
        text = text.rstrip("\n") + (f"\n\nThe search behind each budget's choice (drawn when "
                                    f"published): [{drawn}]({name}/{drawn})\n")
    dest, old = to / name, to / f".{name}.old"
    if old.exists():
        shutil.rmtree(old)
    if dest.exists():
        dest.rename(old)
    if any(staging.iterdir()):
        staging.rename(dest)
    else:
        staging.rmdir()
    if old.exists():
        shutil.rmtree(old)
    out = to / f"{name}.md"
    atomic_write_text(out, text)
    return out


def _budgets_plot(result_dir: Path, dest: Path) -> None:
    """A budget axis's ``budgets_<task>.png`` drawn again from its ``results.json`` with this
    checkout's plotting, over the copy: a benchmark that ran for days in a frozen checkout
    is published with today's figure (the numbers are the report's)."""
    results = result_dir / "results.json"
    if not results.is_file():
        return
    res = json.loads(results.read_text())
    cfg = res.get("config", {})
    if not cfg.get("budgets") or "rows" not in res:
        return
    from smc_gym.agents.benchmark.suite import draw

    task = cfg["budgets"]["sides"][0]["task"]
    dest.mkdir(parents=True, exist_ok=True)
    draw({"plot": "budgets", "rows": res["rows"], "rivals": res.get("rivals", []),
          "levels": cfg.get("budget_levels", []), "task": task,
          "reference": cfg.get("reference", "the reference"),
          "path": str(dest / f"budgets_{task}.png")})


def _search_plot(budgets: dict | None, sides: list[dict], dest: Path) -> str | None:
    """A budget axis's ``search_<task>.png``, drawn again from its studies (``sides``, their
    folders found) with this checkout's plotting, over the report's copy or where a report
    written before the benchmark drew it has none; its name, or None without a budget axis."""
    if not budgets:
        return None
    name = f"search_{budgets['sides'][0]['task']}.png"
    from smc_gym.agents.benchmark.suite import draw

    dest.mkdir(parents=True, exist_ok=True)
    draw({"plot": "search", "sides": sides, "budgets": budgets["cpu_minutes"],
          "task": budgets["sides"][0]["task"], "path": str(dest / name)})
    return name


def _budgets(result_dir: Path) -> dict | None:
    results = result_dir / "results.json"
    if not results.is_file():
        return None
    return json.loads(results.read_text()).get("config", {}).get("budgets")


def study_dir(result_dir: Path, side: dict) -> Path:
    """Where a side's study folder is: its recorded path if absolute; else relative to the
    checkout the benchmark ran in (``<checkout>/results/<name>/``, the default ``--out-dir``),
    then to this directory. A one-line error if none holds it: a report published without its
    search would hide how each budget's choice was made."""
    recorded = Path(side["study"])
    parents = result_dir.resolve().parents
    tried = [recorded] if recorded.is_absolute() else list(dict.fromkeys(
        ([parents[1] / recorded] if len(parents) > 1 else []) + [recorded.resolve()]))
    for p in tried:
        if (p / "result.json").is_file():
            return p
    raise SystemExit(f"publish_results: side {side['label']!r}: no study (result.json) at "
                     f"{' or '.join(map(str, tried))}; publish from the checkout the benchmark "
                     f"ran in, or give its results folder there")


#: what of a study folder is copied as it is: the sessions' loads, the code digest and its
#: config (its ``result.json`` becomes ``trials.csv.gz`` and ``summary.json``); the journal and
#: the trials' run folders stay in the runs folder (copy that to resume elsewhere)
STUDY_FILES = ("sessions.json", "code.json", "config.yaml")
#: a trial's columns before its point's (``param.<name>``)
TRIAL_COLUMNS = ("number", "state", "value", "cpu_seconds", "env_steps", "failures",
                 "cost_mean")


def trials_csv(trials: list[dict]) -> bytes:
    """A study's trials as gzipped CSV, one row each, numbers to 7 significant digits: enough
    to show the search (each budget's choice is published in full in ``chosen/`` and the
    report), and a tenth of the JSON's size. A float keeps a decimal point (``64.0``), so it
    reads back as a float; a categorical point (``auto_0.01``, ``True``) is written as it is.
    The gzip header carries no time stamp, so the same trials give the same bytes."""
    params = sorted({k for t in trials for k in t.get("params", {})})
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*TRIAL_COLUMNS, *(f"param.{k}" for k in params)])
    for t in sorted(trials, key=lambda t: t["number"]):
        w.writerow([_cell(t.get(c)) for c in TRIAL_COLUMNS] +
                   [_cell(t.get("params", {}).get(k)) for k in params])
    return gzip.compress(buf.getvalue().encode(), mtime=0)


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        text = f"{v:.7g}"
        return text if any(c in text for c in ".einf") else text + ".0"
    return str(v)


def _value(text: str):
    """A cell of :func:`trials_csv` read back: empty is None, ``True``/``False`` a bool, an
    integer an int, a number with a point or exponent a float, anything else the string."""
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def read_trials_csv(path: Path) -> list[dict]:
    """:func:`trials_csv` read back: the trial records a plot or a reader needs."""
    rows = csv.DictReader(io.StringIO(gzip.decompress(path.read_bytes()).decode()))
    out = []
    for r in rows:
        t = {c: (r[c] if c == "state" else _value(r[c])) for c in TRIAL_COLUMNS}
        t["params"] = {k[len("param."):]: _value(v) for k, v in r.items()
                       if k.startswith("param.") and v != ""}
        out.append(t)
    return out


def _copy_studies(sides: list[dict], dest: Path, checkout: Path) -> None:
    """Each side's study, small (:data:`STUDY_FILES`, ``trials.csv.gz``, ``summary.json``,
    ``chosen/``); paths inside ``checkout``, the one the benchmark ran in, written relative to
    it (a published file names no machine's paths)."""
    def relative(text: str) -> str:
        return text.replace(f"{checkout}/", "")

    for side in sides:
        src, out = Path(side["study"]), dest / "studies" / side["label"]
        out.mkdir(parents=True, exist_ok=True)
        for f in STUDY_FILES:
            if (src / f).is_file():
                (out / f).write_text(relative((src / f).read_text()))
        result = json.loads((src / "result.json").read_text())
        (out / "trials.csv.gz").write_bytes(trials_csv(result.pop("trials", [])))
        (out / "summary.json").write_text(relative(json.dumps(result, indent=1)) + "\n")
        if (src / "chosen").is_dir():
            shutil.copytree(src / "chosen", out / "chosen", dirs_exist_ok=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", type=Path, help="benchmark output folders")
    ap.add_argument("--to", type=Path, default=REPO / "docs" / "results")
    args = ap.parse_args()
    for r in args.results:
        try:
            print(publish(r, args.to))
        except (ValueError, OSError) as exc:  # a broken results or study file: one line
            raise SystemExit(f"publish_results: {r}: {type(exc).__name__}: {exc}") from None


if __name__ == "__main__":
    main()
