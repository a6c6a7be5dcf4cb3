"""Building a report: every declared figure, its table, CSV files, runs and claim verdicts,
pictures of the behaviour behind it, plus provenance, written as `index.html` (everything
embedded, so it can be sent on its own) and `index.md` (relative links, for a code host).

Every bootstrap interval of a figure is drawn from a generator seeded by what it belongs to
(a figure's curves, table and profile by the figure id), so the same logs give the same
numbers in whatever order suites are rendered. Claim verdicts draw nothing at random; they
depend on the other rendered claims of their family only through Holm's correction.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from reachbench.core.provenance import provenance
from reachbench.core.suite import Suite
from reachbench.reports.data import SuiteData
from reachbench.reports.export import write_figure_csvs, write_log_manifest
from reachbench.reports.outline import TITLE, report_document
from reachbench.reports.page_html import html_page
from reachbench.reports.page_markdown import markdown_page
from reachbench.reports.pictures import render_pictures
from reachbench.reports.plots import render_differences, render_figure, render_profile
from reachbench.reports.replication import replication_table, update_readme
from reachbench.reports.report_spec import FigureSpec
from reachbench.reports.runs import curve_runs, log_link, mixed_provenance_note
from reachbench.reports.sections import LOG_MANIFEST, PILOT_LOG_MANIFEST, FigureSection, SuiteSection
from reachbench.reports.stats import seeded_rng
from reachbench.reports.tables import figure_table
from reachbench.reports.verdicts import PilotEvidence, adjusted_claims, unique_declarations
from reachbench.store.results_dir import ResultStore


def figure_rng(figure: FigureSpec, purpose: str) -> np.random.Generator:
    return seeded_rng(f"figure/{figure.id}/{purpose}")


def _figure_section(suite: Suite, figure: FigureSpec, data: SuiteData, out_dir: Path) -> FigureSection:
    images_dir = out_dir / "figures"
    images, ragged = render_figure(figure, data, images_dir, figure_rng(figure, "curves"))
    header, rows = figure_table(figure, data, figure_rng(figure, "table"))
    profile = [] if figure.sweep_param is not None else render_profile(figure, data, images_dir, figure_rng(figure, "profile"))
    runs = curve_runs(figure, data)
    figure_runs = list({id(r): r for entry in runs for r in entry.found}.values())
    return FigureSection(
        suite,
        figure,
        images,
        header,
        rows,
        [],
        profile,
        ragged,
        csvs=write_figure_csvs(figure, data, out_dir / "data"),
        runs=runs,
        provenance_note=mixed_provenance_note(figure_runs),
    )


def build_sections(
    suites: list[Suite],
    store: ResultStore,
    out_dir: Path,
    pictures: bool = False,
    link_logs: bool = True,
) -> list[SuiteSection]:
    """Evaluate and draw everything of `suites` under `out_dir` (figures/, data/, and
    pictures/ when `pictures`: rendering takes seconds per curve, so library callers ask for it).
    Without `link_logs` the pages name each run's log by its id and link none (for a report
    kept where its logs are not, such as one committed without them)."""
    sections = []
    declared = unique_declarations(suites)
    datas = {suite.path: SuiteData(suite, store) for suite in suites}
    adjusted = adjusted_claims(suites, declared, datas)
    for suite in suites:
        declarations = declared[suite.path]
        data = datas[suite.path]
        claims = adjusted[suite.path]
        plots = {c.claim.id: paths[0] for c in claims if (paths := render_differences(c, out_dir / "figures"))}
        figures = []
        for figure in declarations.figures:
            section = _figure_section(suite, figure, data, out_dir)
            section.claims = [c for c in claims if c.claim.figure == figure.id]
            figures.append(section)
        attached_ids = {id(c) for f in figures for c in f.claims}
        links = {r.run.run_id: log_link(store, r.run.run_id, out_dir) for r in data.runs if r.data is not None and link_logs}
        sections.append(SuiteSection(suite, data, figures, [c for c in claims if id(c) not in attached_ids], plots, links))
    if pictures:
        wanted = [(f.figure, s.data) for s in sections for f in s.figures]
        rendered = iter(render_pictures(wanted, store, out_dir / "pictures"))
        for section in sections:
            for f in section.figures:
                f.pictures = next(rendered)
    return sections


def build_report(
    suites: list[Suite],
    store: ResultStore,
    out_dir: Path,
    pictures: bool = False,
    link_logs: bool = True,
    readme: Path | None = None,
    pilot: PilotEvidence | None = None,
    fresh: bool = False,
) -> Path:
    """Render everything into `out_dir`, with the log manifest `data/logs.csv`; with `readme`,
    put the claims table between its markers (`reachbench.reports.replication`); with `pilot`,
    the pilot's verdicts stand beside the claims' (`reachbench.reports.verdicts`); with
    `fresh`, `figures/` and `data/` of `out_dir` are emptied first, so that a figure no longer
    drawn does not stay. Returns the path of `index.html`."""
    made = provenance()  # before the report's own files (or their removal) make the tree dirty
    if fresh:
        for stale in (out_dir / "figures", out_dir / "data"):
            shutil.rmtree(stale, ignore_errors=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    sections = build_sections(suites, store, out_dir, pictures, link_logs)
    write_log_manifest([s.data for s in sections], store, out_dir / LOG_MANIFEST)
    if pilot is not None:
        write_log_manifest(list(pilot.data), pilot.store, out_dir / PILOT_LOG_MANIFEST)
    if readme is not None:
        update_readme(readme, replication_table(sections, readme.parent, pilot))
    document = report_document(sections, made, pilot)
    (out_dir / "index.md").write_text(markdown_page(document, out_dir), encoding="utf-8")
    index = out_dir / "index.html"
    index.write_text(html_page(document, out_dir, TITLE), encoding="utf-8")
    return index
