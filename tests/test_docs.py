"""The documentation's links resolve: a report that names a plot ships the plot."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
_FENCE = re.compile(r"^```.*?^```", re.S | re.M)
_CODE = re.compile(r"`[^`\n]*`")
_LINK = re.compile(r"\]\(([^)\s]+)\)")


def _tracked_markdown() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files", "*.md"], cwd=REPO, capture_output=True,
                             text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [REPO / f for f in out.split()]


def relative_links(text: str) -> list[str]:
    """The relative link targets of markdown ``text``, outside code, without their anchors."""
    text = _CODE.sub("", _FENCE.sub("", text))
    targets = (m.group(1).split("#", 1)[0] for m in _LINK.finditer(text))
    return [t for t in targets if t and not re.match(r"[a-z][a-z0-9+.-]*:", t)]


def test_relative_links_skip_code_urls_and_anchors() -> None:
    text = ("[a](docs/x.md#part) [b](https://example.org/y.png) [c](#local)\n"
            "`f(obs[a](z))`\n```\n[d](in/fence.png)\n```\n[e](plots/p.png)")
    assert relative_links(text) == ["docs/x.md", "plots/p.png"]


def test_every_relative_link_in_the_docs_resolves() -> None:
    broken = [f"{md.relative_to(REPO)} -> {t}" for md in _tracked_markdown()
              for t in relative_links(md.read_text()) if not (md.parent / t).exists()]
    assert not broken, "links to files that are not in the repository: " + "; ".join(broken)


def heading_anchors(text: str) -> set[str]:
    """The anchors GitHub gives a markdown file's headings (lower case, punctuation dropped,
    spaces to hyphens, ``-1``, ``-2`` for repeats), and its explicit ``<a id>`` anchors."""
    out: set[str] = set()
    seen: dict[str, int] = {}
    for line in _FENCE.sub("", text).splitlines():
        m = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        slug = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out | set(re.findall(r'<a\s+(?:id|name)="([^"]+)"', text))


def test_heading_anchors_follow_github() -> None:
    text = "# Piezo (Sec. 3.2, Figs. 4-5)\n## The run\n## The run\n```\n# not a heading\n```"
    assert heading_anchors(text) == {"piezo-sec-32-figs-4-5", "the-run", "the-run-1"}


def test_every_anchor_in_the_docs_names_a_heading() -> None:
    broken = []
    for md in _tracked_markdown():
        text = _CODE.sub("", _FENCE.sub("", md.read_text()))
        for m in _LINK.finditer(text):
            target, sep, anchor = m.group(1).partition("#")
            if not sep or re.match(r"[a-z][a-z0-9+.-]*:", target):
                continue
            page = md.parent / target if target else md
            if page.suffix == ".md" and page.exists() and \
                    anchor not in heading_anchors(page.read_text()):
                broken.append(f"{md.relative_to(REPO)} -> {m.group(1)}")
    assert not broken, "links to headings that do not exist: " + "; ".join(broken)


def test_a_published_report_links_its_own_copied_plots(tmp_path):
    from scripts.publish_results import publish

    res = tmp_path / "results" / "demo"
    (res / "plots").mkdir(parents=True)
    (res / "plots" / "scores_contact.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    (res / "results.md").write_text("# Benchmark `demo`\n\n## Plots\n\n"
                                    "- [scores_contact.png](plots/scores_contact.png)\n")
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "demo").mkdir()
    (docs / "demo" / "stale.png").write_bytes(b"old")  # an earlier publication's plot
    out = publish(res, docs)
    assert out == docs / "demo.md"
    assert relative_links(out.read_text()) == ["demo/scores_contact.png"]
    assert sorted(p.name for p in (docs / "demo").iterdir()) == ["scores_contact.png"]
    with pytest.raises(SystemExit, match="results.md does not exist"):
        publish(tmp_path / "nothing", docs)


def test_a_published_budget_study_is_small_and_reads_back(tmp_path):
    """A budget axis's study is published as a gzipped trials table and a summary, not as its
    journal or its JSON; the table reads back to the trials, to its 7 digits."""
    import json

    from scripts.publish_results import publish, read_trials_csv

    study = tmp_path / "runs" / "studies" / "demo" / "smc"
    (study / "chosen").mkdir(parents=True)
    trials = [{"number": i, "state": "PRUNED" if i % 3 == 0 else "COMPLETE",
               "value": None if i % 3 == 0 else 1.0 + 1.0 / (i + 1),
               "params": {"C": 100.0 + i / 7, "lam": 0.5, "num_envs": 64.0,
                          "ent_coef": "auto_0.01", "flag": i % 2 == 0, "n": i},
               "cpu_seconds": 0.25 + i / 1e3}
              for i in range(300)]
    (study / "result.json").write_text(json.dumps({"name": "s", "best": trials[1],
                                                   "trials": trials}))
    (study / "study.log").write_text("journal\n")
    (study / "sessions.json").write_text("[]\n")
    (study / "chosen" / "a.yaml").write_text("name: a\n")
    res = tmp_path / "results" / "demo"
    res.mkdir(parents=True)
    (res / "results.md").write_text("# Benchmark `demo`\n")
    (res / "results.json").write_text(json.dumps({"config": {"budgets": {
        "cpu_minutes": [0.5, 1.0], "sides": [
            {"label": "smc", "study": str(study), "kind": "controller", "task": "contact"}]}}}))
    md = publish(res, tmp_path / "docs")
    # a report written before the benchmark drew the search gets it drawn, and linked
    assert "demo/search_contact.png" in relative_links(md.read_text())
    assert (tmp_path / "docs" / "demo" / "search_contact.png").read_bytes()[:4] == b"\x89PNG"
    out = tmp_path / "docs" / "demo" / "studies" / "smc"
    assert sorted(p.name for p in out.iterdir()) == ["chosen", "sessions.json", "summary.json",
                                                     "trials.csv.gz"]
    assert "trials" not in json.loads((out / "summary.json").read_text())
    back = read_trials_csv(out / "trials.csv.gz")
    assert [t["number"] for t in back] == list(range(300))
    for a, b in zip(back, trials):
        assert a["state"] == b["state"] and a["params"]["lam"] == 0.5
        # a categorical point reads back as it was, a float as a float, an int as an int
        assert a["params"]["ent_coef"] == "auto_0.01" and a["params"]["flag"] is b["params"]["flag"]
        assert type(a["params"]["num_envs"]) is float and type(a["params"]["n"]) is int
        assert a["value"] == (None if b["value"] is None else pytest.approx(b["value"], 1e-6))
        assert a["params"]["C"] == pytest.approx(b["params"]["C"], rel=1e-6)
    again = tmp_path / "again"
    publish(res, again)  # the same trials, the same bytes
    assert (again / "demo" / "studies" / "smc" / "trials.csv.gz").read_bytes() == \
        (out / "trials.csv.gz").read_bytes()
