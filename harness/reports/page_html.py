"""`index.html`: the report as one file. Every image is embedded as a `data:` URI, so the
page shows whole when sent as a mail attachment; CSV files and run logs are linked by paths
relative to the report directory, for whoever has the directory too."""

from __future__ import annotations

import base64
import html
from pathlib import Path

from harness.reports.claims import ClaimResult
from harness.reports.replication import (
    HEADER, ClaimRow, check_interval, check_seeds, claim_rows, diagnosis_text, endpoint_text, evidence_label, p_text,
)
from harness.reports.spec import FAMILIES
from harness.reports.runs import CurveRuns
from harness.reports.sections import (
    CURVE_RUNS_HEADER, LOG_MANIFEST, RUNS_HEADER, FigureSection, SuiteSection, check_role, claim_notes, picture_note, provenance_lines,
    runs_table, verdict_counts,
)

IMAGE_TYPES = {".png": "image/png", ".gif": "image/gif"}

_STYLE = """
body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1em;font-size:0.9em}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:left} th{background:#f3f3f3}
img{max-width:100%} .holds{color:#1a7f37;font-weight:bold} .fails{color:#c62828;font-weight:bold}
.inconclusive{color:#9a6700;font-weight:bold} .missing{color:#c62828} small{color:#555}
.mixed{background:#fff4e5;border-left:4px solid #9a6700;padding:4px 8px}
.pictures{display:flex;flex-wrap:wrap;gap:12px} .pictures figure{margin:0;max-width:260px}
.pictures figcaption{font-size:0.8em;color:#555}
"""


def _h(text: object) -> str:
    return html.escape(str(text))


def data_uri(path: Path) -> str:
    """The image at `path` as a `data:` URI (PNG or GIF)."""
    kind = IMAGE_TYPES.get(path.suffix.lower())
    if kind is None:
        raise ValueError(f"{path}: cannot embed a {path.suffix or 'suffix-less'} file (allowed: {', '.join(IMAGE_TYPES)})")
    return f"data:{kind};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _img(path: Path, alt: str) -> str:
    return f"<img src='{data_uri(path)}' alt='{_h(alt)}'>"


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]], raw_columns: tuple[int, ...] = ()) -> str:
    """Cells are escaped, except the `raw_columns`, which the caller built as HTML."""
    head = "".join(f"<th>{_h(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(
            f"<td class='{'missing' if c == 'MISSING' else ''}'>{c if k in raw_columns else _h(c)}</td>" for k, c in enumerate(row)
        ) + "</tr>"
        for row in rows
    )
    return f"<table><tr>{head}</tr>{body}</table>"


def _link(href: str, text: str) -> str:
    return f"<a href='{_h(href)}'>{_h(text)}</a>"


def _claims(claims: list[ClaimResult], plots: dict[str, Path]) -> str:
    if not claims:
        return ""
    items = []
    for result in claims:
        c = result.claim
        checks = "".join(
            f"<li>{_h(check_role(k))}: {_h(k.description)}: <span class='{k.verdict}'>{k.verdict}</span> (unadjusted); "
            f"{_h(k.reason)}; seeds: {_h(', '.join(f'{a} {b}' for a, b in k.seeds.items()))}</li>"
            for k in result.checks
        ) + "".join(f"<li>{_h(note)}</li>" for note in claim_notes(result))
        missing = f"<li class='missing'>missing runs: {_h(', '.join(result.missing_runs))}</li>" if result.missing_runs else ""
        plot = "<br>" + _img(plots[c.id], f"{c.id} per-seed differences") if c.id in plots else ""
        items.append(
            f"<li><b>{_h(c.id)}</b> <small>({_h(c.section)})</small> <i>{_h(c.text)}</i> → "
            f"<span class='{result.verdict}'>{result.verdict.upper()}</span><ul>{checks}{missing}</ul>{plot}</li>"
        )
    return "<h4>Claims</h4><ul>" + "".join(items) + "</ul>"


def _replication(sections: list[SuiteSection]) -> str:
    """The claims tables at the top, one per family: each claim's figure links to its place in the page."""
    rows = claim_rows(sections)

    def table(chosen: list[ClaimRow]) -> str:
        cells = [
            (f"<b>{_h(r.result.claim.id)}</b> <small>({_h(r.result.claim.section)})</small>", _h(r.result.claim.text),
             _h(endpoint_text(r.result)),
             f"<span class='{r.result.verdict}'>{r.result.verdict}</span> {_h(diagnosis_text(r))}",
             _h("; ".join(check_interval(c) for c in r.result.primary)), _h(p_text(r.result)),
             _h("; ".join(check_seeds(c) for c in r.result.primary)),
             _link(f"#fig-{r.result.claim.figure}", r.result.claim.figure) if r.result.claim.figure else "")
            for r in chosen
        ]
        return _table(HEADER, cells, raw_columns=tuple(range(len(HEADER))))

    parts = ["<h2>Does it replicate?</h2>", f"<p>Evidence: {_h(evidence_label(sections))}.</p>"]
    for family, heading in FAMILIES.items():
        chosen = [r for r in rows if r.family == family]
        if chosen:
            parts += [f"<h3>{_h(heading)}</h3>", table(chosen)]
    if not rows:
        parts.append("<p>No claim in these suites.</p>")
    return "".join(parts)


def _curve_runs_row(entry: CurveRuns, links: dict[str, str]) -> tuple[str, ...]:
    logs = ", ".join(
        _link(links[r.run.run_id], name) if r.run.run_id in links else _h(name)
        for r in entry.found for name in [f"seed {r.run.config.seed} ({r.run.run_id})"]
    )
    done = f"{len(entry.found)}/{len(entry.found) + entry.missing}"
    return (entry.panel, entry.curve, ", ".join(entry.algorithms), ", ".join(entry.envs), entry.params_cell(), done, logs)


def _pictures(f: FigureSection, embedded: set[str]) -> str:
    """Each run's animation is embedded once per page (they are the bulk of its size); a
    figure showing a run already shown links to it."""
    if not f.pictures:
        return ""
    shown = []
    for picture in f.pictures:
        image, anchor = "", ""
        if picture.rendering is not None and picture.rendering.run_id in embedded:
            image = f"<a href='#pic-{_h(picture.rendering.run_id)}'>(animation shown above)</a>"
        elif picture.rendering is not None:
            embedded.add(picture.rendering.run_id)
            image, anchor = _img(picture.rendering.animation, picture.caption), f" id='pic-{_h(picture.rendering.run_id)}'"
        shown.append(f"<figure{anchor}>{image}<figcaption><b>{_h(picture.caption)}</b><br>{_h(picture_note(picture))}</figcaption></figure>")
    return "<h4>Final policy, lowest seed of each curve</h4><div class='pictures'>" + "".join(shown) + "</div>"


def _figure(f: FigureSection, section: SuiteSection, out_dir: Path, embedded: set[str]) -> list[str]:
    parts = [f"<h3 id='fig-{_h(f.figure.id)}'>{_h(f.figure.title)}</h3>", _img(f.images[0], f.figure.id)]
    if f.provenance_note:
        parts.append(f"<p class='mixed'>{_h(f.provenance_note)}</p>")
    if f.caption:
        parts.append(f"<p><small>{_h(f.caption)}</small></p>")
    parts.append(_table(f.header, f.rows))
    parts.append("<p>Data: " + ", ".join(_link(p.relative_to(out_dir).as_posix(), p.name) for p in f.csvs) + "</p>")
    if f.profile:
        parts.append(f"<details><summary>Performance profile</summary>{_img(f.profile[0], f'{f.figure.id} performance profile')}</details>")
    parts.append(_pictures(f, embedded))
    rows = [_curve_runs_row(e, section.log_links) for e in f.runs]
    parts.append("<details><summary>Runs of this figure</summary>" + _table(CURVE_RUNS_HEADER, rows, raw_columns=(6,)) + "</details>")
    parts.append(_claims(f.claims, section.difference_plots))
    return parts


def html_page(sections: list[SuiteSection], out_dir: Path, made: dict | None = None) -> str:
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>reachbench report</title><style>{_STYLE}</style></head><body>"]
    parts.append("<h1>reachbench report</h1>")
    provenance = "".join(
        f"<li>{_h(line)}</li>".replace(LOG_MANIFEST, _link(LOG_MANIFEST, LOG_MANIFEST)) for line in provenance_lines(sections, made)
    )
    parts.append(f"<p>Claims: {_h(verdict_counts(sections))}.</p><ul>{provenance}</ul>")
    parts.append(_replication(sections))
    embedded: set[str] = set()  # run ids whose animation the page already carries
    for section in sections:
        suite = section.suite
        profile = f", profile {suite.profile}" if suite.profile else ""
        parts.append(f"<h2>Suite <code>{_h(suite.name)}</code> <small>({_h(suite.path)}{_h(profile)})</small></h2>")
        if suite.file.description:
            parts.append(f"<p>{_h(suite.file.description)}</p>")
        for f in section.figures:
            parts += _figure(f, section, out_dir, embedded)
        if section.other_claims:
            parts.append(_claims(section.other_claims, section.difference_plots))
        rows = [(_link(section.log_links[r[0]], r[0]) if r[0] in section.log_links else _h(r[0]), *r[1:]) for r in runs_table(section)]
        parts.append("<details><summary>Runs</summary>" + _table(RUNS_HEADER, rows, raw_columns=(0,)) + "</details>")
    parts.append("</body></html>")
    return "\n".join(part for part in parts if part)  # no empty line for a figure without pictures or claims
