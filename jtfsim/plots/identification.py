"""Figures of an identification: measured against model Bode with coherence, the time-domain
overlay, and the residuals. Each takes arrays and returns a Figure; the CLI saves."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from jtfsim.plots.style import TAU_S, WIDTH_IN, db, legend_above, phase_deg, styled

CHANNELS = ("$\\theta/u$ [dB rad/(N m)]", f"{TAU_S}$/u$ [dB]")


@styled
def bode(frequency_hz, measured, model, coherence) -> Figure:
    """theta/u and tau_s/u: the H1 estimates against the identified model, coherence below."""
    fig = Figure(figsize=(WIDTH_IN, 5.0), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True, height_ratios=(3, 2, 1.2))
    for j, label in enumerate(CHANNELS):
        mag, ph, coh = axes[:, j]
        mag.semilogx(frequency_hz, db(measured[j]), ".", ms=2.5, color="#999999", label="measured (H1)")
        mag.semilogx(frequency_hz, db(model[j]), lw=1.0, color="#0072B2", label="identified model")
        mag.set_ylabel(label)
        ph.semilogx(frequency_hz, phase_deg(measured[j]), ".", ms=2.5, color="#999999")
        ph.semilogx(frequency_hz, phase_deg(model[j]), lw=1.0, color="#0072B2")
        ph.set_ylabel("phase [°]")
        coh.semilogx(frequency_hz, coherence[j], lw=0.8, color="k")
        coh.set(ylim=(0, 1.05), ylabel="coherence", xlabel="frequency [Hz]")
    legend_above(axes[0, 0], ncol=2)
    return fig


@styled
def time_overlay(t, theta_log, theta_model, window_s: float = 0.5) -> Figure:
    """The log's theta and the identified scenario's, over the last `window_s` and their difference throughout."""
    fig = Figure(figsize=(WIDTH_IN, 4.2), layout="constrained")
    top, bottom = fig.subplots(2, 1)
    last = t >= t[-1] - window_s
    top.plot(t[last], 1e3 * theta_log[last], lw=2.0, color="#9ecae1", label="log")
    top.plot(t[last], 1e3 * theta_model[last], lw=0.8, color="#08306b", label="identified.yaml simulated")
    top.set(xlabel="time [s]", ylabel="$\\theta$ [mrad]")
    legend_above(top, ncol=2)
    bottom.plot(t, 1e6 * (theta_model - theta_log), lw=0.5, color="k")
    bottom.set(xlabel="time [s]", ylabel="model $-$ log [µrad]")
    return fig


@styled
def residuals(frequency_hz, measured, model, sigma) -> Figure:
    """Normalised residuals |model - measured| / sigma of both channels (about 1 where the noise explains them)."""
    fig = Figure(figsize=(WIDTH_IN, 2.8), layout="constrained")
    ax = fig.subplots()
    for j, (label, colour) in enumerate(zip(("$\\theta/u$", f"{TAU_S}$/u$"), ("#0072B2", "#E69F00"), strict=True)):
        ax.semilogx(frequency_hz, np.abs(model[j] - measured[j]) / sigma[j], ".", ms=2.5, color=colour, label=label)
    ax.axhline(1.0, color="#b2182b", ls="--", lw=0.8, label="one standard deviation")
    ax.set(xlabel="frequency [Hz]", ylabel="|model $-$ H1| / $\\sigma$", yscale="log")
    legend_above(ax, ncol=3)
    return fig
