"""`index.md`: the report's blocks for a code host, with images, CSV files and run logs linked
by paths relative to the page; also the README's claims table (`markdown`)."""

from __future__ import annotations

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
    Small,
    Strong,
    Table,
    Text,
    Verdict,
)
from reachbench.reports.runs import relative_href


class _Writer:
    def __init__(self, link_from: Path) -> None:
        self.link_from = link_from

    def href(self, target: str | Path) -> str:
        return relative_href(target, self.link_from) if isinstance(target, Path) else target

    def inline(self, part: Inline) -> str:
        match part:
            case Text(text) | Small(text):
                return text
            case Emphasis(text):
                return f"*{text}*"
            case Strong(text):
                return f"**{text}**"
            case Code(text):
                return f"`{text}`"
            case Link(text, target):
                return f"[{text}]({self.href(target)})"
            case Verdict(_, text, prominent):
                return f"**{text}**" if prominent else text
            case ByPage(_, chosen):
                return self.inlines(chosen)
        raise TypeError(f"not an inline part: {part!r}")

    def inlines(self, parts: list[Node]) -> str:
        return "".join(self.inline(part) for part in parts)

    def block(self, block: Block) -> str:
        match block:
            case Heading(level, text):
                return "#" * level + " " + self.inlines(text)
            case Label(_, text):
                return f"{text}:"
            case Paragraph(text, notice):
                return f"**{self.inlines(text)}**" if notice else self.inlines(text)
            case Image(path, alt):
                return self.image(path, alt)
            case Table(header, rows):
                return self.table(header, rows)
            case BulletList(items):
                return "\n".join(line for item in items for line in self.item(item))
            case Details(summary, blocks):
                # GitHub folds a <details> element and renders the Markdown inside it.
                return f"<details><summary>{summary}</summary>\n\n{self.blocks(blocks)}\n\n</details>"
            case Gallery(pictures):
                lines = []
                for picture in pictures:
                    lines.append(f"- {picture.caption} — {picture.note}")
                    if picture.animation is not None:
                        still = f" ([filmstrip]({self.href(picture.filmstrip)}))" if picture.filmstrip is not None else ""
                        lines.append(f"  {self.image(picture.animation, picture.caption)}{still}")
                return "\n".join(lines)
            case Group(blocks) | ByPage(_, blocks):
                return self.blocks(blocks)
        raise TypeError(f"not a block: {block!r}")

    def blocks(self, blocks: list[Node]) -> str:
        """The blocks, a blank line between them."""
        return "\n\n".join(text for text in map(self.block, blocks) if text)

    def image(self, path: Path, alt: str) -> str:
        return f"![{alt}]({self.href(path)})"

    def table(self, header: tuple[str, ...], rows: list[list[list[Inline]]]) -> str:
        # A line break ends a Markdown table row and a pipe a cell: cells get neither.
        cells = [[" ".join(self.inlines(cell).replace("|", "/").split()) for cell in row] for row in rows]
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in cells])

    def item(self, item: Item) -> list[str]:
        # The plot comes first among the nested items: Markdown cannot go on with an item after its nested list.
        nested = [[f"- {self.image(item.image.path, item.image.alt)}"]] if item.image is not None else []
        nested += [self.item(child) for child in item.children]
        return [f"- {self.inlines(item.text)}"] + ["  " + line for lines in nested for line in lines]


def markdown(blocks: list[Block], link_from: Path) -> str:
    """`blocks` as Markdown, files linked relative to the directory `link_from`."""
    return _Writer(link_from).blocks(blocks)


def markdown_page(blocks: list[Block], out_dir: Path) -> str:
    """The page of `blocks` for the report directory `out_dir`."""
    return markdown(blocks, out_dir) + "\n"
