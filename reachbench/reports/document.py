"""The report as one tree of blocks, built once (`reachbench.reports.outline`) and written twice:
as HTML (`page_html`, one file with its images embedded) and as Markdown (`page_markdown`,
images linked). A block says what a part of the page is; each writer decides how it looks.

A `Path` in a block (an image, a linked file) is a file of the report directory: each
writer links or embeds it relative to where its page lies.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Text:
    text: str


@dataclass(frozen=True)
class Emphasis:
    text: str


@dataclass(frozen=True)
class Strong:
    text: str


@dataclass(frozen=True)
class Code:
    text: str


@dataclass(frozen=True)
class Small:
    """An aside (a claim's section, a suite's path): smaller in HTML, plain in Markdown."""

    text: str


@dataclass(frozen=True)
class Link:
    text: str
    target: str | Path  # a str as it is (an anchor, a path already relative to the page), a Path to a file


@dataclass(frozen=True)
class Verdict:
    """A verdict (holds, fails, inconclusive) coloured by its kind in HTML; `prominent` ones
    (a claim's own, not one of its checks') are bold in Markdown, which has no colour."""

    verdict: str
    text: str
    prominent: bool = False


@dataclass(frozen=True)
class ByPage:
    """Where the pages say a thing differently, each page's own blocks or inline parts: the
    HTML page links within itself and folds long tables away; the Markdown page, read on a
    code host, links files and shows some of those tables open."""

    html: list[Node]
    markdown: list[Node]


Inline = Text | Emphasis | Strong | Code | Small | Link | Verdict | ByPage


@dataclass(frozen=True)
class Heading:
    level: int
    text: list[Inline]
    anchor: str = ""  # an id others link to (`#anchor`); Markdown pages carry none


@dataclass(frozen=True)
class Label:
    """A minor heading: the Markdown page writes it as a line ending in a colon."""

    level: int
    text: str


@dataclass(frozen=True)
class Paragraph:
    text: list[Inline]
    notice: bool = False  # a warning the reader must not miss (mixed provenance)


@dataclass(frozen=True)
class Image:
    path: Path
    alt: str


@dataclass(frozen=True)
class Table:
    header: tuple[str, ...]
    rows: list[list[list[Inline]]]  # rows of cells, each cell its inline parts


@dataclass(frozen=True)
class Item:
    text: list[Inline]
    children: list[Item] = field(default_factory=list)
    image: Image | None = None  # a plot of the item (a claim's per-seed differences)
    missing: bool = False  # it names what is missing


@dataclass(frozen=True)
class BulletList:
    items: list[Item]


@dataclass(frozen=True)
class Details:
    """Blocks folded away under a summary."""

    summary: str
    blocks: list[Block]


@dataclass(frozen=True)
class Picture:
    """What a run looks like: its animation and still filmstrip, or a note why there are none.
    `key` names the run: a page shows each run's animation once."""

    caption: str
    note: str
    key: str = ""
    animation: Path | None = None
    filmstrip: Path | None = None


@dataclass(frozen=True)
class Gallery:
    pictures: list[Picture]


@dataclass(frozen=True)
class Group:
    """Blocks that belong together (a heading and its table); the HTML page keeps them on one line."""

    blocks: list[Block]


Block = Heading | Label | Paragraph | Image | Table | BulletList | Details | Gallery | Group | ByPage
Node = Inline | Block


def text(*parts: str | Inline) -> list[Inline]:
    """Inline parts, a plain str standing for `Text`."""
    return [Text(part) if isinstance(part, str) else part for part in parts]


def joined(parts: list[list[Inline]], separator: str = ", ") -> list[Inline]:
    """The parts one after another, `separator` between them."""
    out: list[Inline] = []
    for k, part in enumerate(parts):
        out += ([Text(separator)] if k else []) + part
    return out
