"""Figures of saved run results. Each function takes data and returns a Figure; the CLI saves."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # headless: figures are only ever saved

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


def tracking_error(timeseries: dict[str, np.ndarray], title: str = "", verdict: str = "") -> Figure:
    """Tracking error r - theta over time (paper Figs. 5 and 8)."""
    fig, ax = plt.subplots(figsize=(7, 3.2), layout="constrained")
    t = timeseries["t"]
    ax.plot(t, 1e3 * (timeseries["reference"] - timeseries["theta"]), lw=0.8)
    ax.set(
        xlabel="time [s]", ylabel="tracking error [mrad]", title=" ".join(x for x in (title, verdict) if x)
    )
    ax.grid(alpha=0.3)
    return fig


def torques(timeseries: dict[str, np.ndarray], title: str = "") -> Figure:
    """Motor command, actuator output, sensor torque and disturbance over time."""
    fig, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
    t = timeseries["t"]
    for name, label in (
        ("u", "command u"),
        ("tau_d", "actuator output τ_d"),
        ("tau_s", "sensor τ_s"),
        ("disturbance", "disturbance τ_ext"),
    ):
        ax.plot(t, timeseries[name], lw=0.7, label=label)
    ax.set(xlabel="time [s]", ylabel="torque [N m]", title=title)
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(alpha=0.3)
    return fig


def overlay_errors(runs: dict[str, dict[str, np.ndarray]], title: str = "") -> Figure:
    """Tracking errors of several runs side by side (one panel per run, shared axes)."""
    fig, axes = plt.subplots(1, len(runs), figsize=(3.4 * len(runs), 3), sharey=True, layout="constrained")
    axes = np.atleast_1d(axes)
    for ax, (label, ts) in zip(axes, runs.items(), strict=True):
        ax.plot(ts["t"], 1e3 * (ts["reference"] - ts["theta"]), lw=0.7)
        ax.set(title=label, xlabel="time [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("tracking error [mrad]")
    if title:
        fig.suptitle(title)
    return fig


def save(fig: Figure, path) -> None:
    """Write a figure as PNG and release it."""
    fig.savefig(path, dpi=110)
    plt.close(fig)
