"""Results on disk: the resolved scenario, the compiled model, time series and metrics.

A run directory is written completely or not at all, into a staging directory that
`jtfsim.outputs` puts in place at the end. JSON is strict: non-finite numbers are null.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from jtfsim.sim.result import RunResult


def write_yaml(path: Path, data: dict[str, Any]) -> None:
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def finite_or_null(data: Any) -> Any:
    """`data` with every non-finite float replaced by None (JSON has no NaN or Infinity)."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {key: finite_or_null(value) for key, value in data.items()}
    if isinstance(data, list | tuple):
        return [finite_or_null(value) for value in data]
    if isinstance(data, np.generic):
        return finite_or_null(data.item())
    return data


def json_text(data: Any, indent: int | None = 2) -> str:
    """Strict JSON text of `data` (non-finite numbers as null)."""
    return json.dumps(finite_or_null(data), indent=indent, sort_keys=False, allow_nan=False)


def write_json(path: Path, data: Any) -> None:
    """A strict JSON file (non-finite numbers as null)."""
    path.write_text(json_text(data) + "\n")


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
