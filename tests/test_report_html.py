"""report.html: the report as one self-contained page (figures inline, claims coloured by holds/fails).

The whole page is checked on the real quick reproduction (tests/test_reproduce.py) and on an
experiment's (tests/test_experiment_command.py) through `check_page`; here, the Markdown subset
the experiments write, rendered on its own.
"""

from __future__ import annotations

import base64
from html.parser import HTMLParser
from pathlib import Path

from jtfsim.experiments import report_html


class Page(HTMLParser):
    """What a browser would fetch (every src and href) and each table row's class and cells."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.sources: list[str] = []
        self.links: list[str] = []
        self.tags: set[str] = set()
        self.rows: list[tuple[str | None, list[str]]] = []
        self._cell: list[str] | None = None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.add(tag)
        if "src" in attrs:
            self.sources.append(attrs["src"])
        if tag == "a":
            self.links.append(attrs["href"])
        if tag == "tr":
            self.rows.append((attrs.get("class"), []))
        if tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.rows[-1][1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def check_page(directory: Path, summary: dict) -> Page:
    """report.html beside report.md: nothing to fetch, every figure file inlined byte for byte,
    one row per claim coloured by its computed `holds`."""
    text = (directory / "report.html").read_text(encoding="utf-8")
    page = Page(text)
    assert not page.tags & {"link", "script", "iframe"}
    assert page.sources and all(src.startswith("data:image/") for src in page.sources)
    inlined = {base64.b64decode(src.split(",", 1)[1]) for src in page.sources}
    for png in directory.glob("*.png"):
        assert png.read_bytes() in inlined, png.name
    assert all(not link.startswith(("http:", "https:", "/")) for link in page.links)
    coloured = {cells[0]: cls for cls, cells in page.rows if cls in ("holds", "fails")}
    assert coloured == {f"({c['id']})": "holds" if c["holds"] else "fails" for c in summary["claims"]}
    assert "tr.holds td { background: #e3f3e0; }" in text and "tr.fails td { background: #f8dcdc; }" in text
    held = sum(c["holds"] for c in summary["claims"])
    assert f"{held} of {len(summary['claims'])} hold as stated" in text
    return page


def test_the_markdown_subset_becomes_html():
    lines = [
        "## Dynamic load (Fig. 8)",
        "",
        "| load / Q | verdict |",
        "|---|---|",
        "| 0.7/none | **no** |",
        "",
        "Text with `a<b`, a <tag> and a [link](file.mp4).",
        "- first",
        "- second",
    ]
    got = report_html.blocks(lines)
    assert got.splitlines() == [
        "<h2>Dynamic load (Fig. 8)</h2>",
        "<table><tr><th>load / Q</th><th>verdict</th></tr><tr><td>0.7/none</td><td><strong>no</strong></td></tr></table>",
        '<p>Text with <code>a&lt;b</code>, a &lt;tag&gt; and a <a href="file.mp4">link</a>.</p>',
        "<ul><li>first</li><li>second</li></ul>",
    ]


def _claim(id_: str, holds: bool) -> dict:
    return {"id": id_, "paper": "it works", "where": "§5", "quantity": "q", "criterion": "c", "holds": holds}


def test_each_claims_row_is_coloured_by_its_computed_verdict(tmp_path):
    summary = {"quick": True, "design_from_identified_actuator": False, "claims": [_claim("a", True), _claim("b", False)]}
    from matplotlib.figure import Figure

    fig = Figure(figsize=(1, 1))
    fig.subplots().plot([0, 1])
    text = report_html.page(summary, {"fig": fig}, tmp_path, ("pdf",), experiments=())
    (tmp_path / "report.html").write_text(text)
    page = check_page(tmp_path, summary)  # holds -> green row, fails -> red row
    assert [cells[-1] for cls, cells in page.rows if cls] == ["yes", "no"]
    assert len(page.sources) == 1  # no PNG or SVG beside it: the figure drawn into the page
