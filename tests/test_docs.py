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
