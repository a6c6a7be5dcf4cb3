"""One tree of blocks, two writers: what each page makes of the same blocks."""

import base64

from reachbench.reports.document import (
    BulletList,
    ByPage,
    Gallery,
    Heading,
    Image,
    Item,
    Link,
    Paragraph,
    Picture,
    Strong,
    Table,
    Verdict,
    text,
)
from reachbench.reports.page_html import html_page
from reachbench.reports.page_markdown import markdown, markdown_page


def test_both_pages_write_one_tree_each_in_its_own_way(tmp_path):
    (tmp_path / "figures").mkdir()
    plot = tmp_path / "figures" / "plot.png"
    plot.write_bytes(b"not really a png")
    blocks = [
        Heading(2, text("Results ", Strong("now")), anchor="results"),
        Paragraph(
            text("See ", Link("the plot", plot), " and ", ByPage(html=[Link("above", "#results")], markdown=text("above")))
        ),
        Table(("claim", "status"), [[text("a | b\nc"), text("MISSING")], [text(Verdict("holds", "holds", prominent=True)), []]]),
        BulletList([Item(text("claim"), [Item(text("check"))], image=Image(plot, "differences"), missing=True)]),
    ]
    page = html_page(blocks, tmp_path, "title")
    assert "<h2 id='results'>Results <b>now</b></h2>" in page
    assert "<p>See <a href='figures/plot.png'>the plot</a> and <a href='#results'>above</a></p>" in page
    assert "<td class=''>a | b\nc</td><td class='missing'>MISSING</td>" in page
    assert "<td class=''><span class='holds'>holds</span></td>" in page
    image = f"<img src='data:image/png;base64,{base64.b64encode(b'not really a png').decode()}' alt='differences'>"
    assert f"<li class='missing'>claim<ul><li>check</li></ul><br>{image}</li>" in page
    assert page.endswith("</ul>\n</body></html>")

    assert markdown_page(blocks, tmp_path) == (
        "## Results **now**\n\n"
        "See [the plot](figures/plot.png) and above\n\n"
        "| claim | status |\n|---|---|\n| a / b c | MISSING |\n| **holds** |  |\n\n"
        "- claim\n  - ![differences](figures/plot.png)\n  - check\n"
    )
    # Files are linked relative to where the page lies: a README one directory up.
    assert markdown(blocks[1:2], tmp_path.parent) == f"See [the plot]({tmp_path.name}/figures/plot.png) and above"


def test_the_html_page_carries_each_animation_once_and_links_to_it_after(tmp_path):
    animation, filmstrip = tmp_path / "run.gif", tmp_path / "run.filmstrip.png"
    animation.write_bytes(b"GIF89a")
    filmstrip.write_bytes(b"png")
    shown = Picture("oracle", "reached 1 of 2", key="run", animation=animation, filmstrip=filmstrip)
    blocks = [Gallery([shown, Picture("random", "no pictures for this run")]), Gallery([shown])]
    page = html_page(blocks, tmp_path, "title")
    assert page.count("data:image/gif;base64,") == 1 and page.count("<figure id='pic-run'>") == 1
    assert "<figure><a href='#pic-run'>(animation shown above)</a><figcaption><b>oracle</b>" in page
    assert "<figure><figcaption><b>random</b><br>no pictures for this run</figcaption></figure>" in page
    # The Markdown page links files: every showing links the animation and its filmstrip.
    assert markdown(blocks, tmp_path).count("  ![oracle](run.gif) ([filmstrip](run.filmstrip.png))") == 2
