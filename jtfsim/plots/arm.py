"""Figures of the two-link arm experiment (`arm2`), from its runs and summary."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from jtfsim.plots.style import FREQUENCY_LABEL, LABELS, WIDTH_IN, colour, legend_outside, styled


@styled
def coupling(runs: dict, spectra: dict, settle_s: float) -> Figure:
    """Joint 1's error while joint 2 swings (time, after the start-up) and its spectrum, per law."""
    fig = Figure(figsize=(WIDTH_IN, 4.6), layout="constrained")
    top, bottom = fig.subplots(2, 1)
    for law, ts in runs.items():
        keep = ts["t"] >= settle_s
        top.plot(ts["t"][keep], 1e3 * (ts["reference_1"] - ts["theta_1"])[keep], lw=0.7, color=colour(law), label=LABELS[law])
        f, p = spectra[law]
        bottom.loglog(f[1:], np.sqrt(p[1:]) * 1e3 + 1e-12, lw=0.7, color=colour(law), label=LABELS[law])
    top.set(xlabel="time [s]", ylabel="joint 1 error [mrad]", title="Joint 1 holds while joint 2 swings")
    bottom.set(xlabel=FREQUENCY_LABEL, ylabel="error ASD [mrad/√Hz]")
    legend_outside(top)
    return fig


def _map(grid: dict, key: str, title: str):
    elbows, payloads = np.asarray(grid["elbow_rad"]), np.asarray(grid["payload_kg"])
    growth = np.asarray(grid[key])
    fig = Figure(figsize=(WIDTH_IN, 3.6), layout="constrained")
    ax = fig.subplots()
    # a symmetric scale clipped at 20 /s, so a fast-growing corner does not wash out the boundary
    scale = min(max(float(np.max(np.abs(growth))), 1e-9), 20.0)
    shown = ax.pcolormesh(np.degrees(elbows), payloads, growth, cmap="RdBu_r", vmin=-scale, vmax=scale, shading="nearest")
    if growth.min() < 0 < growth.max():
        ax.contour(np.degrees(elbows), payloads, growth, levels=[0.0], colors="k", linewidths=0.8)
    fig.colorbar(shown, ax=ax, label="linear growth rate [1/s] (> 0: unstable)")
    ax.set(xlabel="elbow angle q2 [deg]", ylabel="tip payload [kg]", title=title)
    return fig, ax


@styled
def growth_map(grid: dict, title: str) -> Figure:
    """The arm's linear growth rate over elbow angle and payload (black: |z| = 1)."""
    return _map(grid, "growth_rate_per_s", title)[0]


@styled
def stability_map(bounds: dict) -> Figure:
    """Unity gain's linear growth rate over elbow angle and payload, its boundaries (linear, simulated)."""
    fig, ax = _map(bounds["map"], "linear_growth_per_s", "Unity gain on both joints: stability (black: |z| = 1)")
    e, p = bounds["elbow"], bounds["payload"]
    if e.get("simulated") is not None:
        ax.plot(np.degrees(e["simulated"]), bounds["payload_for_elbow_kg"], "o", mfc="none", mec="k", label="simulated boundary")
    if p.get("simulated") is not None:
        ax.plot(0.0, p["simulated"], "o", mfc="none", mec="k")
    ax.legend(loc="upper right", fontsize=7)
    return fig
