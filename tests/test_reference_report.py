"""The committed reference replication (reports/paper/) and README's claims table: every
link and image resolves on a code host (relative paths to files in the repository), and the
report stays small."""

import re
from pathlib import Path
from urllib.parse import unquote

import pytest

from reachbench.reports.replication import README_END, README_START

ROOT = Path(__file__).resolve().parent.parent
REPORT = ROOT / "reports" / "paper"
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def relative_targets(markdown: str) -> list[str]:
    """The targets of the page's links and images that point into the repository."""
    return [t for t in LINK.findall(markdown) if not re.match(r"^[a-z]+:|^#", t)]


def unresolved(page: Path) -> list[str]:
    targets = relative_targets(page.read_text(encoding="utf-8"))
    return [t for t in targets if not (page.parent / unquote(t.split("#")[0])).exists()]


def test_relative_targets_skip_urls_and_anchors():
    text = "[a](figures/x.png) ![b](data/y.csv) [c](https://example.org) [d](#top) [e](../README.md#x)"
    assert relative_targets(text) == ["figures/x.png", "data/y.csv", "../README.md#x"]


needs_report = pytest.mark.skipif(not (REPORT / "index.md").exists(), reason="no committed reference report yet")


@needs_report
def test_every_link_and_image_of_the_reference_report_resolves():
    assert unresolved(REPORT / "index.md") == []
    assert not re.search(r"\]\([^)]*\.mcap\)", (REPORT / "index.md").read_text()), "logs are not committed: no links to them"


@needs_report
def test_the_reference_report_is_small_and_complete():
    files = [p for p in REPORT.rglob("*") if p.is_file()]
    assert sum(p.stat().st_size for p in files) < 20 * 2**20
    assert {"index.md", "index.html"} <= {p.name for p in files}
    assert (REPORT / "data" / "logs.csv").is_file() and list((REPORT / "figures").glob("*.png"))


def test_the_readme_claims_table_links_resolve():
    readme = ROOT / "README.md"
    text = readme.read_text(encoding="utf-8")
    assert README_START in text and README_END in text
    table = text[text.index(README_START) : text.index(README_END)]
    missing = [t for t in relative_targets(table) if not (ROOT / unquote(t.split("#")[0])).exists()]
    assert missing == []
