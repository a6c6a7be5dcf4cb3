""" "Does it replicate?": one row per claim (what the paper says, its primary endpoint, the
verdict with its direction, the estimate, the adjusted p-value, the seeds, why it does not
hold where it does not, and its figure), a table per family, for the top of the report and
for a README (`reachbench report --readme`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from reachbench.core.errors import ReachbenchError
from reachbench.reports.claims import CheckResult, ClaimResult
from reachbench.reports.diagnosis import Diagnosis, diagnose, lean_text
from reachbench.reports.document import Block, ByPage, Inline, Label, Link, Paragraph, Small, Strong, Table, Verdict, text
from reachbench.reports.page_markdown import markdown
from reachbench.reports.report_spec import FAMILIES, PAPER_CLAIM_ID
from reachbench.reports.sections import PILOT_LOG_MANIFEST, SuiteSection, family_counts
from reachbench.reports.verdicts import PilotEvidence

README_START = "<!-- replication-table:start -->"
README_END = "<!-- replication-table:end -->"
HEADER = (
    "claim",
    "what it says",
    "primary endpoint",
    "verdict",
    "estimate (95% t interval)",
    "p (Holm-adjusted)",
    "seeds",
    "figure",
)
PILOT_HEADER = "pilot (exploratory)"
#: The profile whose runs are the pre-registered confirmation; every other is exploratory.
CONFIRM_PROFILE = "confirm"


@dataclass(frozen=True)
class ClaimRow:
    result: ClaimResult
    diagnosis: Diagnosis | None
    figure: Path | None  # the image the claim is about

    @property
    def is_paper(self) -> bool:
        return self.result.claim.is_paper

    @property
    def family(self) -> str:
        return self.result.claim.family_name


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
            image = images.get(result.claim.figure or "") or section.difference_plots.get(result.claim.id)
            rows.append(ClaimRow(result, diagnose(result), image))
    return sorted(rows, key=_order)


def endpoint_text(result: ClaimResult) -> str:
    """The primary endpoint: its checks' descriptions (all must hold when several)."""
    return " AND ".join(c.description for c in result.primary)


def check_interval(check: CheckResult) -> str:
    """A check's estimate with its interval: the mean (threshold) or mean difference (comparison)."""
    if check.estimate is None:
        return "n/a"
    name = "difference" if check.comparison else "mean"
    return f"{name} {check.estimate.fmt(_digits(check.estimate.estimate))}"


def _digits(value: float) -> int:
    return 0 if abs(value) >= 100 else 2 if abs(value) >= 0.1 or value == 0 else 3


def check_seeds(check: CheckResult) -> str:
    """The seeds with a value on each side of a check: `5` for one side, `5 vs 3` for a
    comparison (better side first), `5 pairs` for a paired one."""
    if check.paired:
        return f"{check.seeds['better']} pairs"
    return " vs ".join(str(n) for n in check.seeds.values()) or "0"


def diagnosis_text(row: ClaimRow) -> str:
    """The parenthesis beside a verdict, `(leans fails: 5 of 5 seeds; not powered at these seeds:
    about 9 seeds per side would decide it)`; empty for a claim that holds."""
    if row.diagnosis is None:
        return ""
    detail = ""
    if row.diagnosis.category == "not_powered":
        detail = f": about {row.diagnosis.seeds_needed} seeds per side would decide it"
    elif row.diagnosis.category == "incomplete":
        detail = f": {len(row.result.missing_runs)}"
    lean = f"{lean_text(row.result)}; " if row.result.verdict == "inconclusive" else ""
    return f"({lean}{row.diagnosis.label}{detail})"


def p_text(result: ClaimResult) -> str:
    direction = "fails" if result.lean == "fails" else "holds"
    return f"{result.p_value:.3g} ({direction}; family of {result.family_size})"


def evidence_label(sections: list[SuiteSection]) -> str:
    """`confirmatory` when every rendered suite ran its confirm profile, else `exploratory: pilot`."""
    profiles = {section.suite.profile for section in sections}
    if profiles == {CONFIRM_PROFILE}:
        return "confirmatory: the pre-registered confirm profile, on fresh seeds"
    seeds = sorted({r.run.config.seed for section in sections for r in section.data.runs})
    return f"exploratory: pilot, seeds {_seed_range(seeds)}"


def _seed_range(seeds: list[int]) -> str:
    if not seeds:
        return "none"
    if seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 2:
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(map(str, seeds))


def pilot_cell(claim_id: str, pilot: PilotEvidence) -> list[Inline]:
    """The pilot's verdict of a claim: `inconclusive (leans holds: 5 of 5 seeds); p 0.438; 5 pairs`."""
    result = pilot.results.get(claim_id)
    if result is None:
        return text("not in the pilot")
    lean = f" ({lean_text(result)})" if result.verdict == "inconclusive" else ""
    seeds = "; ".join(check_seeds(c) for c in result.primary)
    return text(Verdict(result.verdict, result.verdict), f"{lean}; p {result.p_value:.3g}; {seeds}")


def pilot_summary(pilot: PilotEvidence) -> str:
    """What the pilot column shows, and the pilot's verdicts counted by family."""
    counts = family_counts(list(pilot.results.values()))
    return (
        f"Beside each verdict, the pilot's (exploratory: profile {pilot.profile}, seeds {_seed_range(list(pilot.seeds))}, "
        f"{pilot.runs_done} of its {pilot.runs} runs, listed in {PILOT_LOG_MANIFEST}), evaluated the same way on its own "
        f"runs. Pilot: {counts}."
    )


def _cells(row: ClaimRow, pilot: PilotEvidence | None = None) -> list[list[Inline]]:
    result, claim = row.result, row.result.claim
    figure = ByPage(
        html=[Link(claim.figure, f"#fig-{claim.figure}")] if claim.figure else [],
        markdown=[Link(row.figure.stem, row.figure)] if row.figure is not None else [],
    )
    return [
        text(Strong(claim.id), " ", Small(f"({claim.section})")),
        text(claim.text),
        text(endpoint_text(result)),
        text(Verdict(result.verdict, result.verdict, prominent=True), " " + diagnosis_text(row)),
        text("; ".join(check_interval(c) for c in result.primary)),
        text(p_text(result)),
        text("; ".join(check_seeds(c) for c in result.primary)),
        *([pilot_cell(claim.id, pilot)] if pilot is not None else []),
        [figure],
    ]


def replication_blocks(sections: list[SuiteSection], pilot: PilotEvidence | None = None) -> list[Block]:
    """The claims as one table per family, with the pilot's verdict beside each when `pilot`
    is given. Each claim's figure links to its place on the HTML page, and to its image (the
    figure's, else the claim's per-seed differences) in Markdown."""
    rows = claim_rows(sections)
    runs = {r.run.run_id: r.data is not None for section in sections for r in section.data.runs}
    evidence = f"Evidence: {evidence_label(sections)}."
    summary = (
        f"{family_counts([r.result for r in rows])}. From {sum(runs.values())} of the {len(runs)} runs of the suites; each "
        "verdict is its primary endpoint's one-sided exact test at 5% after Holm's correction within its family."
    )
    beside = f" {pilot_summary(pilot)}" if pilot is not None else ""
    blocks: list[Block] = [
        ByPage(html=[Paragraph(text(evidence + beside))], markdown=[Paragraph(text(f"{evidence} {summary}{beside}"))])
    ]
    header = HEADER if pilot is None else (*HEADER[:-1], PILOT_HEADER, HEADER[-1])
    for family, heading in FAMILIES.items():
        chosen = [r for r in rows if r.family == family]
        if chosen:
            blocks += [Label(3, heading), Table(header, [_cells(r, pilot) for r in chosen])]
    if not rows:
        blocks.append(
            ByPage(
                html=[Paragraph(text("No claim in these suites."))],
                markdown=[Paragraph(text("(none of the rendered suites declares a claim)"))],
            )
        )
    return blocks


def replication_table(sections: list[SuiteSection], link_from: Path, pilot: PilotEvidence | None = None) -> str:
    """The claims tables in Markdown, with figure links relative to the directory `link_from`
    (the report's, or the README's), and the pilot's verdicts when `pilot` is given."""
    return markdown(replication_blocks(sections, pilot), link_from)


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
