"""Figures of results: functions take data (time series, estimates, tables) and return a
`matplotlib.figure.Figure`; only `save` writes, and nothing here imports MuJoCo or pyplot."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure


def plain(text: object) -> str:
    """Text shown as written (matplotlib reads $...$ as mathtext, and a bad formula fails the save)."""
    return str(text).replace("$", r"\$")


def save(fig: Figure, path: str | Path) -> None:
    """Write a figure (format from the file suffix)."""
    fig.savefig(path, dpi=110)
