""""Does it replicate?": one row per claim (what the paper says, the verdict, its intervals
and seeds, why it does not hold where it does not, and its figure), for the top of the
report and for a README (`reachbench report --readme`).

Claims whose id is `C<number>...` are the paper's (CLAIMS.md); every other id is one of
the project's own claims (baselines, the PyBullet port, variants beyond the paper).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from harness.errors import ReachbenchError
from harness.reports.claims import CheckResult, ClaimResult
from harness.reports.diagnosis import Diagnosis, diagnose
from harness.reports.runs import relative_href
from harness.reports.sections import SuiteSection
from harness.reports.spec import PAPER_CLAIM_ID

README_START = "<!-- replication-table:start -->"
README_END = "<!-- replication-table:end -->"
HEADER = ("claim", "what it says", "verdict", "interval (95%, per check)", "seeds (per check)", "figure")


@dataclass(frozen=True)
class ClaimRow:
    result: ClaimResult
    diagnosis: Diagnosis | None
    figure: Path | None  # the image the claim is about

    @property
    def is_paper(self) -> bool:
        return self.result.claim.is_paper


def _order(row: ClaimRow) -> tuple[int, int, str]:
    match = PAPER_CLAIM_ID.match(row.result.claim.id)
    return (0, int(match.group(1)), match.group(2)) if match else (1, 0, row.result.claim.id)


def claim_rows(sections: list[SuiteSection]) -> list[ClaimRow]:
    """Every claim of the sections, the paper's first (by number), then the project's."""
    rows = []
    for section in sections:
        images = {f.figure.id: f.images[0] for f in section.figures if f.images}
        results = [c for f in section.figures for c in f.claims] + section.other_claims
        for result in results:
            image = images.get(result.claim.figure or "") or section.improvement_plots.get(result.claim.id)
            rows.append(ClaimRow(result, diagnose(result), image))
    return sorted(rows, key=_order)


def check_interval(check: CheckResult) -> str:
    """The interval a check's verdict rests on, as `name estimate [low, high]`."""
    if check.ratio is not None:
        return f"ratio {check.ratio.fmt(2)}"
    if check.probability_of_improvement is not None:
        return f"P(improvement) {check.probability_of_improvement.fmt(2)}"
    if check.mean is not None:
        return f"mean {check.mean.fmt(2)}"
    return "n/a"


def check_seeds(check: CheckResult) -> str:
    """The seeds with a value on each side of a check, in the order of its interval: `5` for
    one side, `5 vs 3` for a comparison (better side first)."""
    return " vs ".join(str(n) for n in check.seeds.values()) or "0"


def diagnosis_text(row: ClaimRow) -> str:
    """`(label)`, `(label: about N seeds per side would settle it)` or `(runs missing: N)` beside a
    verdict; empty for a claim that holds (on all its runs: one with runs missing never holds)."""
    if row.diagnosis is None:
        return ""
    detail = ""
    if row.diagnosis.seeds_to_settle:
        detail = f": about {row.diagnosis.seeds_to_settle} seeds per side would settle it"
    elif row.diagnosis.category == "incomplete":
        detail = f": {len(row.result.missing_runs)}"
    return f"({row.diagnosis.label}{detail})"


def _cell(text: str) -> str:
    return " ".join(text.replace("|", "/").split())


def replication_table(sections: list[SuiteSection], link_from: Path) -> str:
    """The claims as two markdown tables (the paper's, the project's own), with figure links
    relative to the directory `link_from` (the report's, or the README's)."""

    def link(path: Path | None) -> str:
        return f"[{path.stem}]({relative_href(path, link_from)})" if path is not None else ""

    def table(rows: list[ClaimRow]) -> list[str]:
        lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
        for row in rows:
            claim = row.result.claim
            cells = (
                f"**{claim.id}** ({claim.section})", claim.text, f"**{row.result.verdict}** {diagnosis_text(row)}",
                "; ".join(check_interval(c) for c in row.result.checks), "; ".join(check_seeds(c) for c in row.result.checks),
                link(row.figure),
            )
            lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
        return lines

    rows = claim_rows(sections)
    paper, own = [r for r in rows if r.is_paper], [r for r in rows if not r.is_paper]
    counts = {v: sum(r.result.verdict == v for r in paper) for v in ("holds", "fails", "inconclusive")}
    runs = {r.run.run_id: r.data is not None for section in sections for r in section.data.runs}
    lines = [
        f"The paper's claims: {', '.join(f'{n} {v}' for v, n in counts.items())} (of {len(paper)}), "
        f"from {sum(runs.values())} of the {len(runs)} runs of the suites.", "",
    ]
    lines += table(paper) if paper else ["(none of the rendered suites has a paper claim)"]
    if own:
        lines += ["", "The project's own claims (beyond the paper):", ""] + table(own)
    return "\n".join(lines)


def update_readme(readme: Path, table: str) -> None:
    """Replace what lies between the README's two markers with `table`."""
    try:
        text = readme.read_text(encoding="utf-8")
    except OSError as error:
        raise ReachbenchError(f"--readme {readme}: cannot read it ({error.strerror})") from None
    start, end = text.find(README_START), text.find(README_END)
    if start < 0 or end < start:
        raise ReachbenchError(
            f"--readme {readme}: needs the lines {README_START} and {README_END} (in that order) around the table's place"
        )
    readme.write_text(text[: start + len(README_START)] + "\n" + table + "\n" + text[end:], encoding="utf-8")

