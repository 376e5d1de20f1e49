"""Figures of one run's time series. Each function takes data and returns a Figure; the CLI saves."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from jtfsim.plots import plain


def tracking_error(timeseries: dict[str, np.ndarray], title: str = "", verdict: str = "") -> Figure:
    """Tracking error r - theta over time (paper Figs. 5 and 8)."""
    fig = Figure(figsize=(7, 3.2), layout="constrained")
    ax = fig.subplots()
    t = timeseries["t"]
    ax.plot(t, 1e3 * (timeseries["reference"] - timeseries["theta"]), lw=0.8)
    ax.set(
        xlabel="time [s]",
        ylabel="tracking error [mrad]",
        title=plain(" ".join(x for x in (title, verdict) if x)),
    )
    ax.grid(alpha=0.3)
    return fig


def torques(timeseries: dict[str, np.ndarray], title: str = "") -> Figure:
    """Motor command, actuator output, sensor torque and disturbance over time."""
    fig = Figure(figsize=(7, 3.6), layout="constrained")
    ax = fig.subplots()
    t = timeseries["t"]
    for name, label in (
        ("u", "command u"),
        ("tau_d", "actuator output τ_d"),
        ("tau_s", "sensor τ_s"),
        ("disturbance", "disturbance τ_ext"),
    ):
        ax.plot(t, timeseries[name], lw=0.7, label=label)
    ax.set(xlabel="time [s]", ylabel="torque [N m]", title=plain(title))
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(alpha=0.3)
    return fig
