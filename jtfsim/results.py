"""Results on disk: the resolved scenario, the compiled model, time series and metrics.

A run directory is written completely or not at all: files go to a temporary
sibling directory that is renamed into place at the end.
"""

from __future__ import annotations

import contextlib
import csv
import json
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from jtfsim.formats import DEFAULT_TABLE_FORMATS, write_json, write_yaml
from jtfsim.sim.result import RunResult

__all__ = ["read_sweep", "staged_directory", "write_json", "write_run", "write_yaml"]


@contextlib.contextmanager
def staged_directory(out_dir: str | Path) -> Iterator[Path]:
    """Yield a temporary directory that replaces `out_dir` only if the block completes."""
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    try:
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if out_dir.exists():
        shutil.rmtree(out_dir)
    staging.rename(out_dir)


def write_run(
    directory: Path, result: RunResult, table_formats: Iterable[str] = DEFAULT_TABLE_FORMATS
) -> None:
    """The data files of one run inside `directory`: resolved scenario, model, time series, metrics."""
    result.write(directory, table_formats)


def read_sweep(directory: str | Path) -> tuple[list[dict[str, str]], dict[str, Any]]:
    """sweep.csv rows (as text) and boundaries.json of a sweep directory."""
    out = Path(directory)
    with open(out / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return rows, json.loads((out / "boundaries.json").read_text())
