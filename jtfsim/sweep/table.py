"""sweep.csv: one row per case, in grid order, with the swept values, the run's metrics and, for an
H-infinity Q, its design's gamma and achieved norm (exact delay); a sweep over the arm also has
each joint's verdict and errors (`JOINT_METRICS` with the joint's suffix _1, _2)."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from typing import Any

from jtfsim.sweep.cases import Case
from jtfsim.sweep.log import CaseLog
from jtfsim.sweep.spec import SweepFile, canonical

TABLE_METRICS = ("stable", "rms_error_rad", "max_abs_error_rad", "growth_rate_per_s", "divergence")
TABLE_DESIGN = ("gamma", "achieved_norm")  # empty without an H-infinity Q
JOINT_METRICS = ("stable", "rms_error_rad", "max_abs_error_rad", "growth_rate_per_s")


def joint_columns(cases: Sequence[Case]) -> list[str]:
    """The per-joint columns of a sweep over a chain (none for the link's): one set per joint."""
    joints = max((c.scenario.n_joints for c in cases if c.scenario is not None and c.scenario.chain is not None), default=0)
    return [f"{name}_{joint}" for joint in range(1, joints + 1) for name in JOINT_METRICS]


def table(spec: SweepFile, cases: Sequence[Case], log: CaseLog) -> tuple[list[str], list[dict[str, Any]]]:
    """One row per case, in grid order: case, key, swept values, verdict and error metrics."""
    swept = spec.swept_keys()
    per_joint = joint_columns(cases)
    columns = ["case", "key", *swept, *TABLE_METRICS, *per_joint, *TABLE_DESIGN, "error"]
    rows = []
    for case in cases:
        record = log.get(case.key)
        metrics = record.metrics.to_json() if record is not None and record.metrics is not None else {}
        design = (record.design if record is not None else None) or {}
        row = {"case": case.index, "key": case.key, **{k: case.values[k] for k in swept}}
        for name in TABLE_METRICS:
            row[name] = metrics.get(name)
        joints = [m.to_json() for m in record.joints] if record is not None else []
        for column in per_joint:
            name, _, joint = column.rpartition("_")
            row[column] = joints[int(joint) - 1].get(name) if len(joints) >= int(joint) else None
        for name in TABLE_DESIGN:
            row[name] = design.get(name)
        row["error"] = "not run" if record is None else record.error or ""
        rows.append(row)
    return columns, rows


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)  # shortest text that reads back to the same float
    if isinstance(value, dict | list):
        return canonical(value)
    return str(value)


def csv_text(columns: list[str], rows: list[dict[str, Any]]) -> str:
    """The table as CSV text (floats written to read back exactly)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row[c]) for c in columns])
    return buffer.getvalue()
