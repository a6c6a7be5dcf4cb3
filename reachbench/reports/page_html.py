"""`index.html`: the report's blocks as one file. Every image is embedded as a `data:` URI, so
the page shows whole when sent as a mail attachment; CSV files and run logs are linked by
paths relative to the report directory, for whoever has the directory too."""

from __future__ import annotations

import base64
import html
from pathlib import Path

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
    Node,
    Paragraph,
    Picture,
    Small,
    Strong,
    Table,
    Text,
    Verdict,
)
from reachbench.reports.runs import relative_href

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


class _Writer:
    def __init__(self, out_dir: Path) -> None:
        self.out_dir = out_dir
        # Run keys whose animation the page already carries: animations are the bulk of a
        # page's size, so a run shown again links to its first showing.
        self.animated: set[str] = set()

    def inline(self, part: Inline) -> str:
        match part:
            case Text(text):
                return _h(text)
            case Emphasis(text):
                return f"<i>{_h(text)}</i>"
            case Strong(text):
                return f"<b>{_h(text)}</b>"
            case Code(text):
                return f"<code>{_h(text)}</code>"
            case Small(text):
                return f"<small>{_h(text)}</small>"
            case Link(text, target):
                href = relative_href(target, self.out_dir) if isinstance(target, Path) else target
                return f"<a href='{_h(href)}'>{_h(text)}</a>"
            case Verdict(verdict, text):
                return f"<span class='{_h(verdict)}'>{_h(text)}</span>"
            case ByPage(chosen, _):
                return self.inlines(chosen)
        raise TypeError(f"not an inline part: {part!r}")

    def inlines(self, parts: list[Node]) -> str:
        return "".join(self.inline(part) for part in parts)

    def block(self, block: Block) -> str:
        match block:
            case Heading(level, text, anchor):
                anchor_attribute = f" id='{_h(anchor)}'" if anchor else ""
                return f"<h{level}{anchor_attribute}>{self.inlines(text)}</h{level}>"
            case Label(level, text):
                return f"<h{level}>{_h(text)}</h{level}>"
            case Paragraph(text, notice):
                css = " class='mixed'" if notice else ""
                return f"<p{css}>{self.inlines(text)}</p>"
            case Image(path, alt):
                return self.image(path, alt)
            case Table(header, rows):
                return self.table(header, rows)
            case BulletList(items):
                return "<ul>" + "".join(self.item(item) for item in items) + "</ul>"
            case Details(summary, blocks):
                return f"<details><summary>{_h(summary)}</summary>{self.blocks(blocks)}</details>"
            case Gallery(pictures):
                return "<div class='pictures'>" + "".join(self.picture(p) for p in pictures) + "</div>"
            case Group(blocks) | ByPage(blocks, _):
                return self.blocks(blocks)
        raise TypeError(f"not a block: {block!r}")

    def blocks(self, blocks: list[Node]) -> str:
        return "".join(self.block(block) for block in blocks)

    def image(self, path: Path, alt: str) -> str:
        return f"<img src='{data_uri(path)}' alt='{_h(alt)}'>"

    def table(self, header: tuple[str, ...], rows: list[list[list[Inline]]]) -> str:
        head = "".join(f"<th>{_h(h)}</th>" for h in header)
        cells = [[self.inlines(cell) for cell in row] for row in rows]
        body = "".join(
            "<tr>" + "".join(f"<td class='{'missing' if c == 'MISSING' else ''}'>{c}</td>" for c in row) + "</tr>"
            for row in cells
        )
        return f"<table><tr>{head}</tr>{body}</table>"

    def item(self, item: Item) -> str:
        children = "<ul>" + "".join(self.item(child) for child in item.children) + "</ul>" if item.children else ""
        # A plot is wide: below the item's list, not in it.
        image = "<br>" + self.image(item.image.path, item.image.alt) if item.image is not None else ""
        css = " class='missing'" if item.missing else ""
        return f"<li{css}>{self.inlines(item.text)}{children}{image}</li>"

    def picture(self, picture: Picture) -> str:
        image, anchor = "", ""
        if picture.animation is not None and picture.key in self.animated:
            image = f"<a href='#pic-{_h(picture.key)}'>(animation shown above)</a>"
        elif picture.animation is not None:
            self.animated.add(picture.key)
            image, anchor = self.image(picture.animation, picture.caption), f" id='pic-{_h(picture.key)}'"
        return f"<figure{anchor}>{image}<figcaption><b>{_h(picture.caption)}</b><br>{_h(picture.note)}</figcaption></figure>"


def html_page(blocks: list[Block], out_dir: Path, title: str) -> str:
    """The page of `blocks`, each top-level block on a line of its own; files are linked
    relative to `out_dir`, the report directory."""
    writer = _Writer(out_dir)
    head = f"<!doctype html><html><head><meta charset='utf-8'><title>{_h(title)}</title><style>{_STYLE}</style></head><body>"
    lines = [writer.block(block) for block in blocks]
    return "\n".join([head, *(line for line in lines if line), "</body></html>"])
