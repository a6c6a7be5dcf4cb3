"""`index.md`: the report for a code host, with images, CSV files and run logs linked by
paths relative to the report directory."""

from __future__ import annotations

from pathlib import Path

from harness.reports.claims import ClaimResult
from harness.reports.replication import replication_table
from harness.reports.runs import CurveRuns
from harness.reports.sections import (
    CURVE_RUNS_HEADER, LOG_MANIFEST, RUNS_HEADER, FigureSection, SuiteSection, check_role, claim_notes, picture_note, provenance_lines,
    runs_table, verdict_counts,
)


def _rel(path: Path, out_dir: Path) -> str:
    return path.relative_to(out_dir).as_posix()


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell.replace("|", "/") for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def _claims(claims: list[ClaimResult], plots: dict[str, Path], out_dir: Path) -> list[str]:
    out = []
    for result in claims:
        c = result.claim
        out.append(f"- **{c.id}** ({c.section}) — *{c.text}* → **{result.verdict.upper()}**")
        if c.id in plots:
            out.append(f"  - ![{c.id} per-seed differences]({_rel(plots[c.id], out_dir)})")
        for check in result.checks:
            seeds = ", ".join(f"{k} {v}" for k, v in check.seeds.items())
            out.append(f"  - {check_role(check)}: {check.description}: {check.verdict} (unadjusted); {check.reason}; seeds: {seeds}")
        out += [f"  - {note}" for note in claim_notes(result)]
        if result.missing_runs:
            out.append(f"  - missing runs: {', '.join(result.missing_runs)}")
    return out


def _curve_runs_row(entry: CurveRuns, links: dict[str, str]) -> tuple[str, ...]:
    logs = ", ".join(
        f"[{name}]({links[r.run.run_id]})" if r.run.run_id in links else name
        for r in entry.found for name in [f"seed {r.run.config.seed} ({r.run.run_id})"]
    )
    done = f"{len(entry.found)}/{len(entry.found) + entry.missing}"
    return (entry.panel, entry.curve, ", ".join(entry.algorithms), ", ".join(entry.envs), entry.params_cell(), done, logs)


def _pictures(f: FigureSection, out_dir: Path) -> list[str]:
    if not f.pictures:
        return []
    lines = ["Final policy, lowest seed of each curve:", ""]
    for picture in f.pictures:
        lines.append(f"- {picture.caption} — {picture_note(picture)}")
        if picture.rendering is not None:
            lines.append(f"  ![{picture.caption}]({_rel(picture.rendering.animation, out_dir)}) "
                         f"([filmstrip]({_rel(picture.rendering.filmstrip, out_dir)}))")
    return lines + [""]


def _figure(f: FigureSection, section: SuiteSection, out_dir: Path) -> list[str]:
    lines = [f"### {f.figure.title}", "", f"![{f.figure.id}]({_rel(f.images[0], out_dir)})", ""]
    if f.provenance_note:
        lines += [f"**{f.provenance_note}**", ""]
    if f.caption:
        lines += [f.caption, ""]
    lines += [_table(f.header, f.rows), ""]
    lines += ["Data: " + ", ".join(f"[{p.name}]({_rel(p, out_dir)})" for p in f.csvs), ""]
    if f.profile:
        lines += [f"![{f.figure.id} performance profile]({_rel(f.profile[0], out_dir)})", ""]
    lines += _pictures(f, out_dir)
    lines += ["Runs of this figure:", "", _table(CURVE_RUNS_HEADER, [_curve_runs_row(e, section.log_links) for e in f.runs]), ""]
    claims = _claims(f.claims, section.difference_plots, out_dir)
    return lines + (claims + [""] if claims else [])  # one blank line before the next heading, claims or none


def markdown_page(sections: list[SuiteSection], out_dir: Path, made: dict | None = None) -> str:
    lines = ["# reachbench report", "", f"Claims: {verdict_counts(sections)}.", ""]
    lines += [f"- {line}".replace(LOG_MANIFEST, f"[{LOG_MANIFEST}]({LOG_MANIFEST})") for line in provenance_lines(sections, made)] + [""]
    lines += ["## Does it replicate?", "", replication_table(sections, out_dir), ""]
    for section in sections:
        suite = section.suite
        lines += [f"## Suite `{suite.name}` ({suite.path}{', profile ' + suite.profile if suite.profile else ''})", ""]
        if suite.file.description:
            lines += [suite.file.description, ""]
        for f in section.figures:
            lines += _figure(f, section, out_dir)
        if section.other_claims:
            lines += ["### Other claims", ""] + _claims(section.other_claims, section.difference_plots, out_dir) + [""]
        rows = runs_table(section)
        missing = [r for r in rows if r[-1] == "MISSING"]
        lines += [f"Runs: {len(rows) - len(missing)} of {len(rows)} done."]
        if missing:
            lines += ["", "Missing runs:", ""] + [f"- {r[0]} {r[1]} {r[2]} seed {r[3]}" for r in missing]
        linked = [(f"[{r[0]}]({section.log_links[r[0]]})" if r[0] in section.log_links else r[0], *r[1:]) for r in rows]
        lines += ["", "<details><summary>All runs</summary>", "", _table(RUNS_HEADER, linked), "", "</details>", ""]
    return "\n".join(lines)
