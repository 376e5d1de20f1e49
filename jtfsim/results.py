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
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from jtfsim.sim.result import RunResult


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


def write_yaml(path: Path, data: dict[str, Any]) -> None:
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def write_json(path: Path, data: Any) -> None:
    path.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n")


def write_timeseries(directory: Path, timeseries: dict[str, np.ndarray]) -> None:
    """timeseries.npz (exact) and timeseries.csv (for spreadsheets), same columns."""
    np.savez(directory / "timeseries.npz", **timeseries)
    names = list(timeseries)
    table = np.column_stack([timeseries[n] for n in names]) if names else np.zeros((0, 0))
    np.savetxt(
        directory / "timeseries.csv", table, delimiter=",", header=",".join(names), comments="", fmt="%.10g"
    )


def write_run(directory: Path, result: RunResult) -> None:
    """The data files of one run inside `directory`: resolved scenario, model, time series, metrics."""
    write_yaml(directory / "scenario.yaml", result.scenario.to_dict())
    (directory / "model.xml").write_text(result.model_xml)
    write_timeseries(directory, result.timeseries)
    write_json(directory / "metrics.json", result.metrics.to_json())


def read_sweep(directory: str | Path) -> tuple[list[dict[str, str]], dict[str, Any]]:
    """sweep.csv rows (as text) and boundaries.json of a sweep directory."""
    out = Path(directory)
    with open(out / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return rows, json.loads((out / "boundaries.json").read_text())
