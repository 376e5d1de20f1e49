"""Figures of one run's time series. Each function takes data and returns a Figure; the CLI saves.

They need nothing but the house style, so a run's result can draw itself (`RunResult.plot`).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from jtfsim.plots.style import TAU_S, WIDTH_IN, legend_outside, plain, styled


def _error(ax, ts: dict[str, np.ndarray], title: str, verdict: str) -> None:
    ax.plot(ts["t"], 1e3 * (ts["reference"] - ts["theta"]), lw=0.8, color="k")
    ax.set(xlabel="time [s]", ylabel="tracking error $r - \\theta$ [mrad]")
    ax.set_title(plain(", ".join(x for x in (title, verdict.strip("()")) if x)))


def _torques(top, bottom, ts: dict[str, np.ndarray], torque_limit: float | None) -> None:
    t = ts["t"]
    # the command drawn wide and light under the actuator output: both stay visible where they agree
    top.plot(t, ts["u"], lw=2.4, color="#9ecae1", label="command $u$")
    top.plot(t, ts["tau_d"], lw=0.8, color="#08306b", label="actuator output $\\tau_d$")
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
    bottom.plot(t, ts["tau_s"], lw=0.8, color="#1b7837", label=f"sensor {TAU_S}")
    if np.any(ts["disturbance"]):
        bottom.plot(t, ts["disturbance"], lw=0.7, color="#762a83", label="disturbance $\\tau_{ext}$")
    bottom.set(xlabel="time [s]", ylabel="torque [N m]")
    for ax in (top, bottom):
        legend_outside(ax)


@styled
def tracking_error(timeseries: dict[str, np.ndarray], title: str = "", verdict: str = "") -> Figure:
    """Tracking error r − θ over time (paper Figs. 5 and 8)."""
    fig = Figure(figsize=(WIDTH_IN, 2.6), layout="constrained")
    _error(fig.subplots(), timeseries, title, verdict)
    return fig


@styled
def torques(timeseries: dict[str, np.ndarray], title: str = "", torque_limit: float | None = None) -> Figure:
    """Command and actuator torque (with the torque limit) above, sensor torque and disturbance below."""
    fig = Figure(figsize=(WIDTH_IN, 4.2), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    _torques(top, bottom, timeseries, torque_limit)
    if title:
        top.set_title(plain(title))
    return fig


@styled
def overview(series: list[tuple[str, dict[str, np.ndarray], str]], torque_limit: float | None = None) -> Figure:
    """A run in one figure: per joint (a column each) the tracking error, the motor torques and
    the sensor torque; `series` holds (title, one-joint time series, verdict) per joint."""
    fig = Figure(figsize=(WIDTH_IN * len(series), 6.4), layout="constrained")
    axes = fig.subplots(3, len(series), sharex=True, squeeze=False)
    for column, (title, ts, verdict) in enumerate(series):
        error, top, bottom = axes[:, column]
        _error(error, ts, title, verdict)
        _torques(top, bottom, ts, torque_limit)
        error.set_xlabel("")
    return fig
