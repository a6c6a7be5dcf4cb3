"""The report's outline: the blocks of both pages (`reachbench.reports.document`), built from
what `build_sections` computed by one function per part of the page, in page order."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from reachbench.reports.claims import ClaimResult
from reachbench.reports.document import (
    Block,
    BulletList,
    ByPage,
    Code,
    Details,
    Emphasis,
    Gallery,
    Group,
    Heading,
    Image,
    Inline,
    Item,
    Label,
    Link,
    Paragraph,
    Picture,
    Small,
    Strong,
    Table,
    Text,
    Verdict,
    joined,
    text,
)
from reachbench.reports.replication import replication_blocks
from reachbench.reports.runs import CurveRuns
from reachbench.reports.sections import (
    CURVE_RUNS_HEADER,
    LOG_MANIFEST,
    RUNS_HEADER,
    FigureSection,
    SuiteSection,
    check_role,
    claim_notes,
    picture_note,
    provenance_lines,
    runs_table,
    verdict_counts,
)
from reachbench.reports.verdicts import PilotEvidence

TITLE = "reachbench report"


@dataclass(frozen=True)
class Contents:
    sections: list[SuiteSection]
    made: dict | None = None  # the rendering code's provenance (`reachbench.core.provenance`); None: taken now
    pilot: PilotEvidence | None = None  # the pilot's verdicts, beside the claims'


def _title(contents: Contents) -> list[Block]:
    return [Heading(1, text(TITLE))]


def _summary(contents: Contents) -> list[Block]:
    """The verdicts counted, and where the runs and the report come from."""
    items = [Item(_linking_manifest(line)) for line in provenance_lines(contents.sections, contents.made)]
    return [Group([Paragraph(text(f"Claims: {verdict_counts(contents.sections)}.")), BulletList(items)])]


def _linking_manifest(line: str) -> list[Inline]:
    """The line, the log manifest's name in it a link to the manifest."""
    first, *rest = line.split(LOG_MANIFEST)
    parts = text(first)
    for part in rest:
        parts += [Link(LOG_MANIFEST, LOG_MANIFEST), Text(part)]
    return parts


def _replication(contents: Contents) -> list[Block]:
    return [Group([Heading(2, text("Does it replicate?")), *replication_blocks(contents.sections, contents.pilot)])]


def _suites(contents: Contents) -> list[Block]:
    return [block for section in contents.sections for part in SUITE_PARTS for block in part(section)]


#: The page, part by part.
PAGE: tuple[Callable[[Contents], list[Block]], ...] = (_title, _summary, _replication, _suites)


def report_document(sections: list[SuiteSection], made: dict | None = None, pilot: PilotEvidence | None = None) -> list[Block]:
    """Both pages' blocks; `made` is the rendering code's provenance, taken before the report
    writes anything (its own outputs would make a clean tree look dirty); `pilot`, the pilot's
    verdicts to show beside the claims'."""
    contents = Contents(sections, made, pilot)
    return [block for part in PAGE for block in part(contents)]


def _suite_heading(section: SuiteSection) -> list[Block]:
    suite = section.suite
    profile = f", profile {suite.profile}" if suite.profile else ""
    heading = Heading(2, text("Suite ", Code(suite.name), " ", Small(f"({suite.path}{profile})")))
    return [heading] + ([Paragraph(text(suite.file.description))] if suite.file.description else [])


def _figures(section: SuiteSection) -> list[Block]:
    return [block for f in section.figures for block in figure_blocks(f, section)]


def _other_claims(section: SuiteSection) -> list[Block]:
    """The claims about no figure of the suite."""
    heading = ByPage(html=[Heading(4, text("Claims"))], markdown=[Heading(3, text("Other claims"))])
    return claims_blocks(section.other_claims, section, heading)


def _runs(section: SuiteSection) -> list[Block]:
    rows = runs_table(section)
    cells = [[_log_link(r[0], r[0], section), *map(text, r[1:])] for r in rows]
    table = Table(RUNS_HEADER, cells)
    missing = [r for r in rows if r[-1] == "MISSING"]
    # A code host shows no colour: the Markdown page names the missing runs above its folded
    # table, where the HTML page marks them red in its own.
    counted = [Paragraph(text(f"Runs: {len(rows) - len(missing)} of {len(rows)} done."))]
    if missing:
        counted += [Label(4, "Missing runs"), BulletList([Item(text(f"{r[0]} {r[1]} {r[2]} seed {r[3]}")) for r in missing])]
    return [ByPage(html=[Details("Runs", [table])], markdown=[*counted, Details("All runs", [table])])]


#: A suite's part of the page, part by part.
SUITE_PARTS: tuple[Callable[[SuiteSection], list[Block]], ...] = (_suite_heading, _figures, _other_claims, _runs)


def _log_link(name: str, run_id: str, section: SuiteSection) -> list[Inline]:
    """The run's log linked by `name`, or `name` alone where logs are not linked."""
    return [Link(name, section.log_links[run_id])] if run_id in section.log_links else text(name)


def figure_blocks(f: FigureSection, section: SuiteSection) -> list[Block]:
    """A figure: its image, notes, table, data, profile, pictures, runs and claims."""
    blocks: list[Block] = [Heading(3, text(f.figure.title), anchor=f"fig-{f.figure.id}"), Image(f.images[0], f.figure.id)]
    if f.provenance_note:
        blocks.append(Paragraph(text(f.provenance_note), notice=True))
    if f.caption:
        blocks.append(Paragraph(text(Small(f.caption))))
    blocks.append(Table(f.header, [list(map(text, row)) for row in f.rows]))
    blocks.append(Paragraph(text("Data: ", *joined([[Link(p.name, p)] for p in f.csvs]))))
    if f.profile:
        profile = Image(f.profile[0], f"{f.figure.id} performance profile")
        blocks.append(ByPage(html=[Details("Performance profile", [profile])], markdown=[profile]))
    blocks += _pictures(f)
    runs = Table(CURVE_RUNS_HEADER, [_curve_runs_row(entry, section) for entry in f.runs])
    blocks.append(ByPage(html=[Details("Runs of this figure", [runs])], markdown=[Label(4, "Runs of this figure"), runs]))
    return blocks + claims_blocks(f.claims, section, ByPage(html=[Heading(4, text("Claims"))], markdown=[]))


def _curve_runs_row(entry: CurveRuns, section: SuiteSection) -> list[list[Inline]]:
    logs = joined([_log_link(f"seed {r.run.config.seed} ({r.run.run_id})", r.run.run_id, section) for r in entry.found])
    done = f"{len(entry.found)}/{len(entry.found) + entry.missing}"
    cells = (entry.panel, entry.curve, ", ".join(entry.algorithms), ", ".join(entry.envs), entry.params_cell(), done)
    return [*map(text, cells), logs]


def _pictures(f: FigureSection) -> list[Block]:
    if not f.pictures:
        return []
    pictures = [
        Picture(
            p.caption, picture_note(p), key=p.rendering.run_id, animation=p.rendering.animation, filmstrip=p.rendering.filmstrip
        )
        if p.rendering is not None
        else Picture(p.caption, picture_note(p))
        for p in f.pictures
    ]
    return [Group([Label(4, "Final policy, lowest seed of each curve"), Gallery(pictures)])]


def claims_blocks(claims: list[ClaimResult], section: SuiteSection, heading: Block) -> list[Block]:
    """Each claim with its verdict, checks, notes, missing runs and per-seed differences plot."""
    if not claims:
        return []
    return [Group([heading, BulletList([_claim_item(result, section) for result in claims])])]


def _claim_item(result: ClaimResult, section: SuiteSection) -> Item:
    claim = result.claim
    checks = [
        Item(
            text(
                f"{check_role(k)}: {k.description}: ",
                Verdict(k.verdict, k.verdict),
                f" (unadjusted); {k.reason}; seeds: {', '.join(f'{a} {b}' for a, b in k.seeds.items())}",
            )
        )
        for k in result.checks
    ]
    notes = [Item(text(note)) for note in claim_notes(result)]
    missing = [Item(text(f"missing runs: {', '.join(result.missing_runs)}"), missing=True)] if result.missing_runs else []
    plot = section.difference_plots.get(claim.id)
    headline = text(
        Strong(claim.id),
        " ",
        Small(f"({claim.section})"),
        ByPage(html=text(" "), markdown=text(" — ")),
        Emphasis(claim.text),
        " → ",
        Verdict(result.verdict, result.verdict.upper(), prominent=True),
    )
    return Item(headline, checks + notes + missing, Image(plot, f"{claim.id} per-seed differences") if plot else None)
