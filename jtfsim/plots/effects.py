"""Figures of the motor and bearing experiments (`ripple`, `friction`), from their runs and summaries."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from jtfsim.plots.style import FREQUENCY_LABEL, LABELS, WIDTH_IN, colour, legend_outside, styled


def _spectrum(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum (Hann window, amplitude-corrected) of x after removing its trend."""
    x = x - np.polyval(np.polyfit(t - t.mean(), x, 1), t - t.mean())
    window = np.hanning(x.size)
    dt = float(t[1] - t[0])
    spectrum = np.abs(np.fft.rfft(x * window)) * 2 / window.sum()
    return np.fft.rfftfreq(x.size, dt), spectrum


@styled
def ripple_spectra(runs: dict, rows: list[dict], settle_s: float) -> Figure:
    """Tracking-error amplitude spectra per speed (rows) and law, the harmonics' frequencies marked."""
    speeds = sorted({speed for speed, _ in runs})
    fig = Figure(figsize=(WIDTH_IN, 2.0 * len(speeds) + 0.4), layout="constrained")
    axes = fig.subplots(len(speeds), 1, squeeze=False)[:, 0]
    for ax, speed in zip(axes, speeds, strict=True):
        for law in LABELS:
            ts = runs.get((speed, law))
            if ts is None:
                continue
            keep = ts["t"] >= settle_s
            f, amp = _spectrum(ts["t"][keep], (ts["reference"] - ts["theta"])[keep])
            ax.loglog(f[1:], 1e6 * amp[1:] + 1e-9, lw=0.7, color=colour(law), label=LABELS[law])
        for r in rows:
            if r["speed_rad_s"] == speed:
                ax.axvline(r["frequency_hz"], color="0.6", lw=0.6, ls=":")
                ax.annotate(
                    f"{r['effect']} {r['periods_per_rev']}", (r["frequency_hz"], 0.98), xycoords=("data", "axes fraction"),
                    rotation=90, va="top", ha="right", fontsize=6.5, color="0.35",
                )
        ax.set_xlim(0.5, 200)
        ax.set_ylim(bottom=1e-4)
        ax.set(ylabel="|r − θ| [µrad]", title=f"ramp at {speed:g} rad/s")
    axes[-1].set_xlabel(FREQUENCY_LABEL)
    legend_outside(axes[0])
    return fig


@styled
def ripple_attenuation(grid: np.ndarray, curves: dict, rows: list[dict], band_hz) -> Figure:
    """Attenuation against no JTF per law: simulated harmonics (markers) over the full loop's prediction
    (solid) and the paper's ratio −20 log10 |χ| (dashed)."""
    fig = Figure(figsize=(WIDTH_IN, 3.2), layout="constrained")
    ax = fig.subplots()
    for law, curve in curves.items():
        ax.semilogx(grid, curve["predicted"], color=colour(law), lw=1.3, label=f"{LABELS[law]}: full loop")
        ax.semilogx(grid, curve["paper"], color=colour(law), lw=0.9, ls="--", label=f"{LABELS[law]}: −20 log|χ|")
        f = [r["frequency_hz"] for r in rows]
        ax.plot(f, [r["attenuation_db"][law] for r in rows], "o", color=colour(law), ms=4, mfc="none",
                label=f"{LABELS[law]}: simulated")
    ax.axhline(0, color="0.5", lw=0.6)
    ax.axvspan(*band_hz, color="0.93", zorder=0)
    ax.set_ylim(-30, 45)
    ax.set(xlabel=FREQUENCY_LABEL, ylabel="attenuation vs no JTF [dB]", title="cogging and ripple harmonics")
    legend_outside(ax)
    return fig


@styled
def friction_time(runs: dict) -> Figure:
    """Tracking error and friction torque against time, per law (sine case)."""
    fig = Figure(figsize=(WIDTH_IN, 4.0), layout="constrained")
    err, fr = fig.subplots(2, 1, sharex=True)
    for law, ts in runs.items():
        err.plot(ts["t"], 1e3 * (ts["reference"] - ts["theta"]), lw=0.7, color=colour(law), label=LABELS[law])
        fr.plot(ts["t"], ts["friction_torque"], lw=0.7, color=colour(law), label=LABELS[law])
    err.set(ylabel="r − θ [mrad]", title="sine tracking through velocity reversals")
    fr.set(xlabel="time [s]", ylabel="friction torque [N m]")
    legend_outside(err)
    return fig


@styled
def friction_velocity(runs: dict, velocities: dict) -> Figure:
    """Friction torque and tracking error against the rotor's velocity, per law (sine case)."""
    fig = Figure(figsize=(WIDTH_IN, 3.0), layout="constrained")
    fr, err = fig.subplots(1, 2, sharex=True)
    for law, ts in runs.items():
        v = velocities[law]
        fr.plot(v, ts["friction_torque"], ".", ms=1.0, color=colour(law), label=LABELS[law])
        err.plot(v, 1e3 * (ts["reference"] - ts["theta"]), ".", ms=1.0, color=colour(law), label=LABELS[law])
    fr.set(xlabel="rotor velocity [rad/s]", ylabel="friction torque [N m]")
    err.set(xlabel="rotor velocity [rad/s]", ylabel="r − θ [mrad]")
    legend_outside(err)
    return fig
