"""Building a report: every declared figure, its table and claim verdicts, plus provenance,
written as `index.html` and `index.md`.

Every interval is drawn from a generator seeded by what it belongs to (a claim check by its
claim id and index, a figure's curves, table and profile by the figure id), so the same
logs give the same numbers whichever suites are rendered together, in whatever order.
"""

from __future__ import annotations

import html
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from harness.provenance import provenance
from harness.reports.claims import ClaimResult, evaluate_claim
from harness.reports.data import SuiteData
from harness.reports.render import RAGGED_NOTE, render_figure, render_improvement, render_profile
from harness.reports.spec import FigureSpec, load_declarations
from harness.reports.stats import seeded_rng
from harness.reports.tables import figure_table
from harness.store import ResultStore
from harness.suite import Suite


@dataclass
class FigureSection:
    suite: Suite
    figure: FigureSpec
    images: list[Path]
    header: tuple[str, ...]
    rows: list[tuple[str, ...]]
    claims: list[ClaimResult]
    profile: list[Path]
    ragged: bool = False

    @property
    def caption(self) -> str:
        return " ".join(part for part in (self.figure.caption.strip(), RAGGED_NOTE if self.ragged else "") if part)


@dataclass
class SuiteSection:
    suite: Suite
    data: SuiteData
    figures: list[FigureSection]
    other_claims: list[ClaimResult]
    improvement_plots: dict[str, Path]  # claim id -> its probability-of-improvement plot (png)


def figure_rng(figure: FigureSpec, purpose: str) -> np.random.Generator:
    return seeded_rng(f"figure/{figure.id}/{purpose}")


def build_sections(suites: list[Suite], store: ResultStore, out_dir: Path) -> list[SuiteSection]:
    """Evaluate and draw everything of `suites`, writing images under `out_dir/figures`."""
    images_dir = out_dir / "figures"
    sections = []
    for suite in suites:
        declarations = load_declarations(suite)
        data = SuiteData(suite, store)
        claims = [evaluate_claim(claim, data) for claim in declarations.claims]
        plots = {c.claim.id: paths[0] for c in claims if (paths := render_improvement(c, images_dir))}
        figures = []
        for figure in declarations.figures:
            images, ragged = render_figure(figure, data, images_dir, figure_rng(figure, "curves"))
            header, rows = figure_table(figure, data, figure_rng(figure, "table"))
            profile = [] if figure.sweep_param is not None else render_profile(figure, data, images_dir, figure_rng(figure, "profile"))
            attached = [c for c in claims if c.claim.figure == figure.id]
            figures.append(FigureSection(suite, figure, images, header, rows, attached, profile, ragged))
        attached_ids = {id(c) for f in figures for c in f.claims}
        sections.append(SuiteSection(suite, data, figures, [c for c in claims if id(c) not in attached_ids], plots))
    return sections


def build_report(suites: list[Suite], store: ResultStore, out_dir: Path) -> Path:
    """Render everything into `out_dir`; returns the path of `index.html`."""
    out_dir.mkdir(parents=True, exist_ok=True)
    sections = build_sections(suites, store, out_dir)
    (out_dir / "index.md").write_text(_markdown(sections, out_dir))
    index = out_dir / "index.html"
    index.write_text(_html(sections, out_dir))
    return index


def _provenance_lines(sections: list[SuiteSection]) -> list[str]:
    versions: dict[str, set[str]] = {}
    commits: set[str] = set()
    for section in sections:
        for run in section.data.runs:
            for name, version in run.provenance.get("versions", {}).items():
                versions.setdefault(name, set()).add(version)
            if run.provenance.get("git_commit"):
                commits.add(run.provenance["git_commit"])
    made = provenance()
    lines = [
        f"Made {time.strftime('%Y-%m-%d %H:%M:%S %Z')} at git commit {made['git_commit']} (Python {made['python']}).",
        f"Runs were made at git commit(s): {', '.join(sorted(commits)) or 'none'}.",
        "Versions in the run logs: " + (", ".join(f"{k} {'/'.join(sorted(v))}" for k, v in sorted(versions.items())) or "none") + ".",
    ]
    return lines


def _verdict_counts(sections: list[SuiteSection]) -> str:
    claims = [c for s in sections for f in s.figures for c in f.claims] + [c for s in sections for c in s.other_claims]
    counts = {v: sum(1 for c in claims if c.verdict == v) for v in ("holds", "fails", "inconclusive")}
    return ", ".join(f"{n} {v}" for v, n in counts.items())


def _runs_table(section: SuiteSection) -> list[tuple[str, ...]]:
    return [
        (r.run.run_id, r.run.title, r.run.config.env.label(), str(r.run.config.seed), "done" if r.data else "MISSING")
        for r in section.data.runs
    ]


# ---------------------------------------------------------------- markdown


def _md_table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell.replace("|", "/") for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def _md_claims(claims: list[ClaimResult], plots: dict[str, Path], out_dir: Path) -> list[str]:
    out = []
    for result in claims:
        c = result.claim
        out.append(f"- **{c.id}** ({c.section}) — *{c.text}* → **{result.verdict.upper()}**")
        if c.id in plots:
            out.append(f"  - ![{c.id} probability of improvement]({plots[c.id].relative_to(out_dir)})")
        for check in result.checks:
            seeds = ", ".join(f"{k} {v}" for k, v in check.seeds.items())
            out.append(f"  - {check.description}: {check.verdict}; {check.reason}; seeds: {seeds}")
        if result.missing_runs:
            out.append(f"  - missing runs: {', '.join(result.missing_runs)}")
    return out


def _markdown(sections: list[SuiteSection], out_dir: Path) -> str:
    lines = ["# reachbench report", "", f"Claims: {_verdict_counts(sections)}.", ""]
    lines += [f"- {line}" for line in _provenance_lines(sections)] + [""]
    for section in sections:
        suite = section.suite
        lines += [f"## Suite `{suite.name}` ({suite.path}{', profile ' + suite.profile if suite.profile else ''})", ""]
        if suite.file.description:
            lines += [suite.file.description, ""]
        for f in section.figures:
            lines += [f"### {f.figure.title}", "", f"![{f.figure.id}]({f.images[0].relative_to(out_dir)})", ""]
            if f.caption:
                lines += [f.caption, ""]
            lines += [_md_table(f.header, f.rows), ""]
            if f.profile:
                lines += [f"![{f.figure.id} performance profile]({f.profile[0].relative_to(out_dir)})", ""]
            lines += _md_claims(f.claims, section.improvement_plots, out_dir) + [""]
        if section.other_claims:
            lines += ["### Other claims", ""] + _md_claims(section.other_claims, section.improvement_plots, out_dir) + [""]
        missing = [r for r in _runs_table(section) if r[-1] == "MISSING"]
        lines += [f"Runs: {len(section.data.runs) - len(missing)} of {len(section.data.runs)} done."]
        if missing:
            lines += ["", "Missing runs:", ""] + [f"- {r[0]} {r[1]} {r[2]} seed {r[3]}" for r in missing]
        lines += [""]
    return "\n".join(lines)


# ---------------------------------------------------------------- html

_STYLE = """
body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1em;font-size:0.9em}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:left} th{background:#f3f3f3}
img{max-width:100%} .holds{color:#1a7f37;font-weight:bold} .fails{color:#c62828;font-weight:bold}
.inconclusive{color:#9a6700;font-weight:bold} .missing{color:#c62828} small{color:#555}
"""


def _h(text: object) -> str:
    return html.escape(str(text))


def _html_table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    head = "".join(f"<th>{_h(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td class='{'missing' if c == 'MISSING' else ''}'>{_h(c)}</td>" for c in row) + "</tr>"
        for row in rows
    )
    return f"<table><tr>{head}</tr>{body}</table>"


def _html_claims(claims: list[ClaimResult], plots: dict[str, Path], out_dir: Path) -> str:
    if not claims:
        return ""
    items = []
    for result in claims:
        c = result.claim
        checks = "".join(
            f"<li>{_h(k.description)}: <span class='{k.verdict}'>{k.verdict}</span>; {_h(k.reason)}; "
            f"seeds: {_h(', '.join(f'{a} {b}' for a, b in k.seeds.items()))}</li>"
            for k in result.checks
        )
        missing = f"<li class='missing'>missing runs: {_h(', '.join(result.missing_runs))}</li>" if result.missing_runs else ""
        plot = f"<br><img src='{_h(plots[c.id].relative_to(out_dir))}' alt='{_h(c.id)} probability of improvement'>" if c.id in plots else ""
        items.append(
            f"<li><b>{_h(c.id)}</b> <small>({_h(c.section)})</small> <i>{_h(c.text)}</i> → "
            f"<span class='{result.verdict}'>{result.verdict.upper()}</span><ul>{checks}{missing}</ul>{plot}</li>"
        )
    return "<h4>Claims</h4><ul>" + "".join(items) + "</ul>"


def _html(sections: list[SuiteSection], out_dir: Path) -> str:
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>reachbench report</title><style>{_STYLE}</style></head><body>"]
    parts.append("<h1>reachbench report</h1>")
    parts.append(f"<p>Claims: {_h(_verdict_counts(sections))}.</p><ul>" + "".join(f"<li>{_h(l)}</li>" for l in _provenance_lines(sections)) + "</ul>")
    for section in sections:
        suite = section.suite
        profile = f", profile {suite.profile}" if suite.profile else ""
        parts.append(f"<h2>Suite <code>{_h(suite.name)}</code> <small>({_h(suite.path)}{_h(profile)})</small></h2>")
        if suite.file.description:
            parts.append(f"<p>{_h(suite.file.description)}</p>")
        for f in section.figures:
            parts.append(f"<h3>{_h(f.figure.title)}</h3>")
            parts.append(f"<img src='{_h(f.images[0].relative_to(out_dir))}' alt='{_h(f.figure.id)}'>")
            if f.caption:
                parts.append(f"<p><small>{_h(f.caption)}</small></p>")
            parts.append(_html_table(f.header, f.rows))
            if f.profile:
                parts.append(f"<details><summary>Performance profile</summary><img src='{_h(f.profile[0].relative_to(out_dir))}' alt='{_h(f.figure.id)} performance profile'></details>")
            parts.append(_html_claims(f.claims, section.improvement_plots, out_dir))
        if section.other_claims:
            parts.append(_html_claims(section.other_claims, section.improvement_plots, out_dir))
        parts.append("<details><summary>Runs</summary>")
        parts.append(_html_table(("run id", "label", "env", "seed", "status"), _runs_table(section)))
        parts.append("</details>")
    parts.append("</body></html>")
    return "\n".join(parts)
