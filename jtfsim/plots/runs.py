"""Figures of one run's time series. Each function takes data and returns a Figure; the CLI saves."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from jtfsim.plots import plain
from jtfsim.plots.style import TAU_S, WIDTH_IN, legend_outside, styled


@styled
def tracking_error(timeseries: dict[str, np.ndarray], title: str = "", verdict: str = "") -> Figure:
    """Tracking error r − θ over time (paper Figs. 5 and 8)."""
    fig = Figure(figsize=(WIDTH_IN, 2.6), layout="constrained")
    ax = fig.subplots()
    t = timeseries["t"]
    ax.plot(t, 1e3 * (timeseries["reference"] - timeseries["theta"]), lw=0.8, color="k")
    ax.set(xlabel="time [s]", ylabel="tracking error $r - \\theta$ [mrad]")
    ax.set_title(plain(", ".join(x for x in (title, verdict.strip("()")) if x)))
    return fig


@styled
def torques(timeseries: dict[str, np.ndarray], title: str = "", torque_limit: float | None = None) -> Figure:
    """Command and actuator torque (with the torque limit) above, sensor torque and disturbance below."""
    fig = Figure(figsize=(WIDTH_IN, 4.2), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    t = timeseries["t"]
    # the command drawn wide and light under the actuator output: both stay visible where they agree
    top.plot(t, timeseries["u"], lw=2.4, color="#9ecae1", label="command $u$")
    top.plot(t, timeseries["tau_d"], lw=0.8, color="#08306b", label="actuator output $\\tau_d$")
    if torque_limit is not None:
        for sign in (1, -1):
            top.axhline(
                sign * torque_limit,
                color="#b2182b",
                ls="--",
                lw=0.8,
                label=f"torque limit ±{torque_limit:g} N m" if sign > 0 else None,
            )
    top.set_ylabel("motor torque [N m]")
    bottom.plot(t, timeseries["tau_s"], lw=0.8, color="#1b7837", label=f"sensor {TAU_S}")
    if np.any(timeseries["disturbance"]):
        bottom.plot(t, timeseries["disturbance"], lw=0.7, color="#762a83", label="disturbance $\\tau_{ext}$")
    bottom.set(xlabel="time [s]", ylabel="torque [N m]")
    for ax in (top, bottom):
        legend_outside(ax)
    if title:
        top.set_title(plain(title))
    return fig
