"""HTML of results: small tables and figures inlined as PNG data URIs, for notebooks and reports.

A notebook shows an object's ``_repr_html_``; a self-contained report page carries its figures
as ``data:`` URIs, so the one file can be mailed or opened anywhere. Nothing here writes files.
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Iterable
from typing import Any

from matplotlib.figure import Figure

from jtfsim.plots.style import finish, style

INLINE_DPI = 100  # a notebook's or page's figure: sharp on screen, small to embed
PAGE_STYLE = """
body { font-family: Georgia, serif; max-width: 62em; margin: 2em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #eee; }
tr.holds td { background: #e3f3e0; }
tr.fails td { background: #f8dcdc; }
tr.unevaluated td { background: #ececec; }
img { max-width: 100%; }
code { background: #f3f3f3; padding: 0 0.2em; }
"""


def png_data_uri(fig: Figure, dpi: int = INLINE_DPI) -> str:
    """The figure as a ``data:image/png;base64,...`` URI, drawn under the house style."""
    buffer = io.BytesIO()
    with style():
        finish(fig)
        fig.savefig(buffer, format="png", dpi=dpi, metadata={"Software": "jtfsim"})
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def figure(fig: Figure, alt: str, dpi: int = INLINE_DPI) -> str:
    """An ``<img>`` element holding the figure itself."""
    return f'<img alt="{html.escape(alt)}" src="{png_data_uri(fig, dpi)}">'


def cell(value: Any) -> str:
    """A value as table text: numbers to 4 significant digits, None as a dash, text escaped."""
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.4g}"
    return html.escape(str(value))


def table(rows: Iterable[tuple[str, Any]], caption: str = "") -> str:
    """A two-column table of (name, value) rows."""
    body = "".join(f"<tr><th>{html.escape(name)}</th><td>{cell(value)}</td></tr>" for name, value in rows)
    head = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    return f"<table>{head}{body}</table>"


def card(title: str, rows: Iterable[tuple[str, Any]], fig: Figure | None = None) -> str:
    """A result as a notebook shows it: a bold title, the table, then the key figure."""
    shown = figure(fig, title) if fig is not None else ""
    return f"<div><strong>{html.escape(title)}</strong>{table(rows)}{shown}</div>"


def page(title: str, body: str) -> str:
    """A whole self-contained HTML document (no external style, script or image)."""
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>{PAGE_STYLE}</style>\n</head>\n"
        f"<body>\n{body}\n</body>\n</html>\n"
    )
