"""Figures of a finished sweep: the stability map and the error against load inertia.

Each function takes the sweep's rows (sweep.csv, as text or typed) and boundaries
(boundaries.json) and returns a Figure; the CLI saves them. Monte Carlo parameters
(`sampled`) are drawn as an axis of their own, never as one row per sample. No MuJoCo here.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from decimal import Decimal
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from jtfsim.plots import plain
from jtfsim.plots.style import (
    KG_M2,
    LABELS,
    WIDTH_IN,
    colour,
    feedback_kind,
    figure_legend,
    legend_outside,
    scale_for,
    styled,
)

AXIS = "plant.link.load_inertia"
FEEDBACK = "controller.torque_feedback"
_AXIS_LABELS = {
    AXIS: f"load inertia $J_l$ [{KG_M2}]",
    "plant.sensor.stiffness": "sensor stiffness $k_s$ [N m/rad]",
    "arm.payload.mass": "tip payload mass [kg]",
    "mechanism.payload.mass": "tip payload mass [kg]",
    "joints.1.reference.offset": "elbow angle $q_2$ [rad]",
    "arm.elbow_reference.offset": "elbow angle $q_2$ [rad]",
}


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
    if isinstance(value, float):
        return f"{value:.4g}"
    return plain(
        value if isinstance(value, str) else json.dumps(value, sort_keys=True, separators=(",", ":"))
    )


def _label(column: str, value: Any) -> str:
    if column == FEEDBACK:
        kind = feedback_kind(value)
        return LABELS[kind] if kind != "other" else _text(value)
    try:
        shown = f"{float(value):.4g}"
    except OverflowError:  # an integer beyond the range of a float (a seed, say)
        shown = f"{Decimal(value):.4g}"
    except (TypeError, ValueError):
        shown = _text(value)
    return f"{column.rsplit('.', 1)[-1]}={shown}"


def axis_label(column: str) -> str:
    """A swept key as an axis label (with its unit where known)."""
    return _AXIS_LABELS.get(column, column)


def _group_name(values: dict[str, Any], grouping: Sequence[str]) -> str:
    """The label of a group of cases (a row or a boundaries group) from its grouping values."""
    return ", ".join(_label(c, values[c]) for c in grouping) or "all"


def _series(
    rows: list[dict[str, Any]], axis: str, grouping: Sequence[str]
) -> dict[str, list[dict[str, Any]]]:
    """Rows grouped by the grouping columns, each group sorted along the axis."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(_group_name(row, grouping), []).append(row)
    for members in groups.values():
        members.sort(key=lambda r: float(r[axis]))
    return groups


def _group_colour(members: list[dict[str, Any]]) -> str:
    return colour(feedback_kind(members[0].get(FEEDBACK, ""))) if FEEDBACK in members[0] else "k"


Mark = tuple[float, float | None]  # a transition along the axis, at the sampled value (if any)


def _boundary_marks(
    boundaries: dict[str, Any], name: str, grouping: Sequence[str], sampled: Sequence[str]
) -> tuple[list[Mark], list[Mark]]:
    """Simulated and linear transitions of the boundaries groups named `name`; with a sampled
    parameter each of its values is a group of its own, and its marks carry that value."""
    sim: list[Mark] = []
    lin: list[Mark] = []
    for group in boundaries.get("groups", []):
        values = group.get("values", {})
        if _group_name(values, grouping) != name:
            continue
        y = float(values[sampled[0]]) if sampled else None
        sim += [(t["simulation"], y) for t in group.get("transitions", []) if t.get("simulation") is not None]
        # a joint's linear transitions are at a load inertia, an arm's at a value of the axis
        lin += [(t.get("value", t.get("load_inertia")), y) for t in group.get("linear_transitions", [])]
    return sim, lin


def _grouped(
    rows: list[dict[str, Any]], axis: str, swept: Sequence[str], sampled: Sequence[str]
) -> tuple[list[str], list[str], dict[str, list[dict[str, Any]]]]:
    """(sampled keys present in the rows, grouping keys, rows by group): the cases split by
    every swept key but the axis and the sampled ones."""
    sampled = [c for c in sampled if rows and c in rows[0]]
    grouping = [c for c in swept if c != axis and c not in sampled]
    return sampled, grouping, _series(rows, axis, grouping)


_VERDICT_STYLE = {
    True: ("stable", {"marker": "o", "color": "#009E73", "ms": 6}),
    False: ("unstable", {"marker": "X", "color": "#b2182b", "ms": 7}),
    None: ("failed", {"marker": "s", "color": "0.6", "ms": 6}),
}


@styled
def stability_map(
    rows: list[dict[str, Any]],
    boundaries: dict[str, Any],
    swept: Sequence[str],
    axis: str = AXIS,
    sampled: Sequence[str] = (),
) -> Figure:
    """Verdict of every case along the axis, one row per group of the other swept values (or,
    with a sampled Monte Carlo parameter, one scatter panel per group with that parameter as the
    y-axis), and the stability boundaries found along the axis."""
    sampled, grouping, groups = _grouped(rows, axis, swept, sampled)
    xs = [float(r[axis]) for r in rows]
    if sampled:
        fig = Figure(figsize=(WIDTH_IN, 2.4 * len(groups) + 0.4), layout="constrained")
        axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    else:
        fig = Figure(figsize=(WIDTH_IN, 0.9 + 0.45 * max(1, len(groups))), layout="constrained")
        axes = [fig.subplots()]
    shown: set[str] = set()

    def mark(ax, x, y, label, **style):
        ax.plot(x, y, linestyle="none", label=None if label in shown else label, **style)
        shown.add(label)

    for index, (name, members) in enumerate(groups.items()):
        ax = axes[index] if sampled else axes[0]
        for row in members:
            x = float(row[axis])
            y = float(row[sampled[0]]) if sampled else index
            label, style = _VERDICT_STYLE[_flag(row["stable"])]
            mark(ax, x, y, label, **style)
        sim, lin = _boundary_marks(boundaries, name, grouping, sampled)
        for x, y in sim:
            mark(
                ax, x, index if y is None else y, "boundary (simulation)", marker="|", color="k", ms=18, mew=2
            )
        for x, y in lin:
            mark(
                ax,
                x,
                index if y is None else y,
                "boundary (linear)",
                marker="d",
                mfc="none",
                color="#0072B2",
                ms=9,
                mew=1.2,
            )
        if sampled:
            ax.set_title(name)
            ax.set_ylabel(axis_label(sampled[0]))
            scale_for(ax.yaxis, [float(r[sampled[0]]) for r in members])
    if not sampled:
        axes[0].set_yticks(range(len(groups)), list(groups))
        axes[0].set_ylim(-0.6, len(groups) - 0.4)
        axes[0].grid(False, axis="y")
    for ax in axes:
        scale_for(ax.xaxis, xs)
    axes[-1].set_xlabel(axis_label(axis))
    if sampled:
        figure_legend(fig, axes, ncol=5)
    else:
        legend_outside(axes[0])
    return fig


@styled
def error_vs_inertia(
    rows: list[dict[str, Any]],
    boundaries: dict[str, Any],
    swept: Sequence[str],
    axis: str = AXIS,
    sampled: Sequence[str] = (),
) -> Figure:
    """RMS tracking error along the axis per group of the other swept values; unstable cases hollow."""
    sampled, grouping, groups = _grouped(rows, axis, swept, sampled)
    fig = Figure(figsize=(WIDTH_IN, 3.2), layout="constrained")
    ax = fig.subplots()
    ys, xs, any_unstable, any_boundary = [], [], False, False
    for name, members in groups.items():
        points = [(float(r[axis]), _number(r["rms_error_rad"]), _flag(r["stable"])) for r in members]
        points = [p for p in points if p[1] is not None]
        if not points:
            continue
        c = _group_colour(members)
        x = np.array([p[0] for p in points])
        y = 1e3 * np.array([p[1] for p in points])
        stable = np.array([bool(p[2]) for p in points])
        at = np.unique(x)
        # one line through the median at each axis value (one value per point without sampling)
        ax.plot(at, [np.median(y[x == v]) for v in at], lw=1.2, color=c, label=name)
        ax.plot(x[stable], y[stable], "o", color=c, ms=4)
        ax.plot(x[~stable], y[~stable], "o", mfc="white", color=c, ms=4)
        any_unstable |= bool((~stable).any())
        for b in sorted({x for x, _ in _boundary_marks(boundaries, name, grouping, sampled)[0]}):
            ax.axvline(b, color=c, ls=":", lw=1)
            any_boundary = True
        xs += x.tolist()
        ys += y.tolist()
    scale_for(ax.xaxis, xs)
    scale_for(ax.yaxis, ys)
    notes = (["hollow: unstable"] if any_unstable else []) + (
        ["dotted: boundary in simulation"] if any_boundary else []
    )
    ax.set(xlabel=axis_label(axis), ylabel="RMS tracking error [mrad]")
    ax.set_title("RMS tracking error" + (f" ({'; '.join(notes)})" if notes else ""))
    legend_outside(ax)
    return fig


def figures(
    rows: list[dict[str, Any]],
    boundaries: dict[str, Any],
    swept: Sequence[str],
    axis: str | None = None,
    sampled: Sequence[str] = (),
) -> dict[str, Figure]:
    """Both sweep figures by file stem: stability_map, error_vs_inertia. `swept` are the keys that
    vary between cases (the grid's and the sampled ones), `sampled` the Monte Carlo ones."""
    axis = axis or boundaries.get("axis", AXIS)
    if not rows or axis not in rows[0]:
        return {}
    return {
        "stability_map": stability_map(rows, boundaries, swept, axis, sampled),
        "error_vs_inertia": error_vs_inertia(rows, boundaries, swept, axis, sampled),
    }
