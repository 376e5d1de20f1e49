"""Figures of a finished sweep: the stability map and the error against load inertia.

Each function takes the sweep's rows (sweep.csv, as text or typed) and boundaries
(boundaries.json) and returns a Figure; the CLI saves them. No MuJoCo here.
"""

from __future__ import annotations

import json
from typing import Any

from matplotlib.figure import Figure

from jtfsim.plots import plain

AXIS = "plant.link.load_inertia"
FEEDBACK = "controller.torque_feedback"
_AXIS_LABELS = {AXIS: "load inertia J_l [kg m²]"}


def _number(value: Any) -> float | None:
    if value is None or value == "":
        return None
    return float(value)


def _flag(value: Any) -> bool | None:
    if value is None or value == "":
        return None
    if isinstance(value, str):
        return value.lower() == "true"
    return bool(value)


def _text(value: Any) -> str:
    return plain(
        value if isinstance(value, str) else json.dumps(value, sort_keys=True, separators=(",", ":"))
    )


def _series(rows: list[dict[str, Any]], axis: str) -> dict[str, list[dict[str, Any]]]:
    """Rows grouped by every swept column but the axis, each group sorted along the axis."""
    fixed = {
        "case",
        "key",
        "stable",
        "rms_error_rad",
        "max_abs_error_rad",
        "growth_rate_per_s",
        "divergence",
        "error",
    }
    others = [c for c in rows[0] if c not in fixed and c != axis] if rows else []
    groups: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        name = ", ".join(
            _text(row[c]) if c == FEEDBACK else f"{c.rsplit('.', 1)[-1]}={_text(row[c])}" for c in others
        )
        groups.setdefault(name or "all", []).append(row)
    for members in groups.values():
        members.sort(key=lambda r: float(r[axis]))
    return groups


def _boundary_marks(boundaries: dict[str, Any], name: str) -> tuple[list[float], list[float]]:
    """Simulated and linear transitions of the boundaries group whose label is `name`."""
    sim, lin = [], []
    for group in boundaries.get("groups", []):
        values = group.get("values", {})
        label = ", ".join(
            _text(v) if k == FEEDBACK else f"{k.rsplit('.', 1)[-1]}={_text(v)}" for k, v in values.items()
        )
        if (label or "all") != name:
            continue
        sim += [t["simulation"] for t in group.get("transitions", []) if t.get("simulation") is not None]
        lin += [t["load_inertia"] for t in group.get("linear_transitions", [])]
    return sim, lin


def _log_axis(rows: list[dict[str, Any]], axis: str) -> bool:
    xs = [float(r[axis]) for r in rows]
    return bool(xs) and min(xs) > 0 and max(xs) / min(xs) >= 10


def stability_map(rows: list[dict[str, Any]], boundaries: dict[str, Any], axis: str = AXIS) -> Figure:
    """Verdict of every case along the axis, one row per torque-feedback type, with the boundaries."""
    groups = _series(rows, axis)
    fig = Figure(figsize=(7.5, 0.8 + 0.6 * max(1, len(groups))), layout="constrained")
    ax = fig.subplots()
    shown: set[str] = set()

    def mark(x, y, label, **style):
        ax.plot(x, y, linestyle="none", label=None if label in shown else label, **style)
        shown.add(label)

    for y, (name, members) in enumerate(groups.items()):
        for row in members:
            x, stable = float(row[axis]), _flag(row["stable"])
            if stable is None:
                mark(x, y, "failed", marker="s", color="0.6", ms=7)
            elif stable:
                mark(x, y, "stable", marker="o", color="tab:green", ms=8)
            else:
                mark(x, y, "unstable", marker="X", color="tab:red", ms=9)
        sim, lin = _boundary_marks(boundaries, name)
        for x in sim:
            mark(x, y, "boundary (simulation)", marker="|", color="k", ms=22, mew=2)
        for x in lin:
            mark(x, y, "boundary (linear)", marker="d", mfc="none", color="tab:blue", ms=11, mew=1.5)
    ax.set_yticks(range(len(groups)), list(groups))
    ax.set_ylim(-0.6, len(groups) - 0.4)
    if _log_axis(rows, axis):
        ax.set_xscale("log")
    ax.set(xlabel=_AXIS_LABELS.get(axis, axis), title="stability map")
    ax.grid(alpha=0.3, axis="x")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)
    return fig


def error_vs_inertia(rows: list[dict[str, Any]], boundaries: dict[str, Any], axis: str = AXIS) -> Figure:
    """RMS tracking error along the axis per torque-feedback type; unstable cases hollow."""
    groups = _series(rows, axis)
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    for name, members in groups.items():
        points = [(float(r[axis]), _number(r["rms_error_rad"]), _flag(r["stable"])) for r in members]
        points = [p for p in points if p[1] is not None]
        if not points:
            continue
        (line,) = ax.plot([p[0] for p in points], [1e3 * p[1] for p in points], lw=1.2, label=name)
        color = line.get_color()
        stable = [p for p in points if p[2]]
        unstable = [p for p in points if not p[2]]
        ax.plot([p[0] for p in stable], [1e3 * p[1] for p in stable], "o", color=color)
        ax.plot([p[0] for p in unstable], [1e3 * p[1] for p in unstable], "o", mfc="white", color=color)
        for x in _boundary_marks(boundaries, name)[0]:
            ax.axvline(x, color=color, ls=":", lw=1)
    if _log_axis(rows, axis):
        ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set(
        xlabel=_AXIS_LABELS.get(axis, axis),
        ylabel="rms tracking error [mrad]",
        title="tracking error (hollow: unstable; dotted: boundary found in simulation)",
    )
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small")
    return fig


def figures(
    rows: list[dict[str, Any]], boundaries: dict[str, Any], axis: str | None = None
) -> dict[str, Figure]:
    """Both sweep figures by file stem: stability_map, error_vs_inertia."""
    axis = axis or boundaries.get("axis", AXIS)
    if not rows or axis not in rows[0]:
        return {}
    return {
        "stability_map": stability_map(rows, boundaries, axis),
        "error_vs_inertia": error_vs_inertia(rows, boundaries, axis),
    }
