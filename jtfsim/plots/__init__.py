"""Figures of results: functions take data (time series, estimates, tables) and return a
`matplotlib.figure.Figure`; only `save` writes, and nothing here imports MuJoCo or pyplot.

Every figure is built under the house style (`plots.style`) and saved in the formats and
resolution the user asked for (`FigureOptions`: PNG, PDF, SVG; 200 dpi by default).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from matplotlib.figure import Figure

from jtfsim.errors import JtfsimError
from jtfsim.plots.style import RC, finish, style

FORMATS = ("png", "pdf", "svg")
DEFAULT_DPI = 200


@dataclass(frozen=True)
class FigureOptions:
    """Which files a figure becomes: one per format, raster formats at `dpi`."""

    formats: tuple[str, ...] = ("png",)
    dpi: int = DEFAULT_DPI

    @classmethod
    def parse(cls, formats: str = "png", dpi: int = DEFAULT_DPI) -> FigureOptions:
        """From the command line's `--figure-format png,pdf,svg` and `--dpi`."""
        chosen = tuple(dict.fromkeys(f.strip().lower().lstrip(".") for f in formats.split(",") if f.strip()))
        unknown = [f for f in chosen if f not in FORMATS]
        if not chosen or unknown:
            raise JtfsimError(
                f"--figure-format {formats!r}: expected a comma-separated list of {', '.join(FORMATS)}"
            )
        if not 20 <= dpi <= 2400:
            raise JtfsimError(f"--dpi {dpi}: expected 20 to 2400")
        return cls(chosen, int(dpi))

    @property
    def preferred(self) -> str:
        """The format to link from a Markdown report (one a browser shows)."""
        return next((f for f in ("png", "svg") if f in self.formats), self.formats[0])


def save(fig: Figure, path: str | Path, options: FigureOptions | None = None) -> list[Path]:
    """Write a figure once per format of `options` (default: the format of the path's suffix)."""
    path = Path(path)
    if options is None:
        options = FigureOptions((path.suffix.lstrip(".") or "png",))
    written = []
    with style():
        finish(fig)
        for fmt in options.formats:
            target = path.with_suffix(f".{fmt}")
            fig.savefig(target, dpi=options.dpi, format=fmt, metadata=_metadata(fmt))
            written.append(target)
    return written


def _metadata(fmt: str) -> dict[str, str | None]:
    # reproducible vector files: no creation date; the creator names the package
    if fmt == "svg":
        return {"Date": None, "Creator": "jtfsim"}
    if fmt == "pdf":
        return {"CreationDate": None, "Creator": "jtfsim"}
    return {"Software": "jtfsim"}


__all__ = ["DEFAULT_DPI", "FORMATS", "RC", "FigureOptions", "save"]
