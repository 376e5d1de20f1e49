"""Figures of the reproduction, mirroring the paper's Figs. 3, 4, 5, 6 and 8.

Each function takes estimates and model responses and returns a Figure (no MuJoCo).
Empirical estimates are drawn as dashed lines over the model's prediction, as in Fig. 3.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

LABELS = {"none": "no JTF (Q = 0)", "unity": "unity JTF (Q = 1)", "hinf": "H∞ JTF"}
COLOURS = {"none": "tab:red", "unity": "tab:orange", "hinf": "tab:blue"}


def _db(x) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return 20 * np.log10(np.abs(x))


def _freq_axes(ax, ylabel: str, title: str = "") -> None:
    """Log-frequency axes with a grid; with a title, also the legend (a finished panel)."""
    ax.set_xscale("log")
    ax.set(xlabel="frequency [Hz]", ylabel=ylabel)
    ax.grid(alpha=0.3, which="both")
    if title:
        ax.set_title(title)
        ax.legend(fontsize="small")


def _coherent_db(estimate, coherence_min: float) -> np.ndarray:
    """|estimate| in dB where coherence exceeds the threshold, NaN (not drawn) elsewhere."""
    return np.where(estimate.coherence > coherence_min, estimate.magnitude_db, np.nan)


def fig3_identification(st, st_model, actuator, actuator_model, actuator_fit, coherence_min: float) -> Figure:
    """Fig. 3: empirical S_t (no JTF) and H over their parametric models (estimates where coherent)."""
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    (left, right) = fig.subplots(1, 2)
    f = st.frequency_hz
    left.plot(f, _db(st_model), "k", lw=1.2, label="model S_t (sampled loop)")
    left.plot(f, _coherent_db(st, coherence_min), "--", color="tab:red", lw=1, label="estimate (Welch H1)")
    _freq_axes(left, "|S_t| [dB rad/(N m)]", "disturbance sensitivity, no JTF")
    fa = actuator.frequency_hz
    right.plot(fa, _db(actuator_model), "k", lw=1.2, label="true actuator (held command, sampled)")
    right.plot(
        fa, _coherent_db(actuator, coherence_min), "--", color="tab:green", lw=1, label="estimate u → τ_d"
    )
    right.plot(
        fa,
        _db(actuator_fit.sampled_response(fa)),
        ":",
        color="tab:purple",
        lw=1.5,
        label=f"fit τ={1e3 * actuator_fit.time_constant_s:.3f} ms, T={1e3 * actuator_fit.delay_s:.3f} ms",
    )
    _freq_axes(right, "|H| [dB]", "actuator")
    return fig


def fig4_uncertainty_and_load(
    actuator, nominal, bound_f, bound_mag, coherence_min: float, loads: dict
) -> Figure:
    """Fig. 4: uncertainty |H_est/H − 1| with its bound (left); |Λ| per load (right)."""
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    (left, right) = fig.subplots(1, 2)
    keep = (actuator.frequency_hz <= bound_f[-1]) & (actuator.coherence > coherence_min)
    f = actuator.frequency_hz[keep]
    with np.errstate(divide="ignore", invalid="ignore"):
        left.plot(
            f,
            _db(actuator.response[keep] / nominal[keep] - 1),
            "--",
            color="tab:green",
            lw=1,
            label="|H_est / H − 1| (estimate)",
        )
    left.plot(bound_f, _db(bound_mag), "k", lw=1.2, label="first-order bound |Δ_H| (default)")
    _freq_axes(left, "[dB]", "actuator uncertainty")
    for (load, (estimate, model)), colour in zip(loads.items(), ("tab:blue", "tab:red"), strict=False):
        right.plot(estimate.frequency_hz, _db(model), color=colour, lw=1.2, label=f"model {load} kg m²")
        right.plot(
            estimate.frequency_hz,
            _coherent_db(estimate, coherence_min),
            "--",
            color=colour,
            lw=0.9,
            label=f"estimate {load} kg m²",
        )
    _freq_axes(right, "|Λ| = |τ_s / τ_n| [dB]", "rotor-load transfer function")
    return fig


def fig5_ramp_errors(runs: dict) -> Figure:
    """Fig. 5: ramp tracking errors under random torque disturbance."""
    fig = Figure(figsize=(8, 3.6), layout="constrained")
    ax = fig.subplots()
    for case, ts in runs.items():
        ax.plot(
            ts["t"], 1e3 * (ts["reference"] - ts["theta"]), lw=0.7, color=COLOURS[case], label=LABELS[case]
        )
    ax.set(xlabel="time [s]", ylabel="tracking error [mrad]", title="ramp with random torque disturbance")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    return fig


def fig6_sensitivity(estimates: dict, models: dict, coherence_min: float) -> Figure:
    """Fig. 6: |S_t| per torque feedback, estimate (dashed, where coherent) over model."""
    fig = Figure(figsize=(8, 4.2), layout="constrained")
    ax = fig.subplots()
    for case, est in estimates.items():
        f = est.frequency_hz
        ax.plot(f, _db(models[case]), color=COLOURS[case], lw=1.3, label=f"{LABELS[case]}: model")
        ax.plot(
            f,
            _coherent_db(est, coherence_min),
            "--",
            color=COLOURS[case],
            lw=0.9,
            label=f"{LABELS[case]}: estimate",
        )
    _freq_axes(ax, "|S_t| = |θ / τ_s| [dB rad/(N m)]")
    ax.set_title(f"disturbance sensitivity (estimates shown where coherence > {coherence_min})")
    ax.legend(fontsize="small", ncol=2)
    return fig


def fig8_dynamic_errors(runs: dict, verdicts: dict) -> Figure:
    """Fig. 8: tracking errors, rows = loads, columns = no / unity / H∞ JTF."""
    loads = sorted({load for load, _ in runs})
    cases = [c for c in LABELS if any(c == k for _, k in runs)]
    fig = Figure(figsize=(11, 2.8 * len(loads)), layout="constrained")
    axes = fig.subplots(len(loads), len(cases), sharex=True, squeeze=False)
    for i, load in enumerate(loads):
        for j, case in enumerate(cases):
            ts = runs[(load, case)]
            ax = axes[i][j]
            ax.plot(ts["t"], 1e3 * (ts["reference"] - ts["theta"]), lw=0.7, color=COLOURS[case])
            ax.set_title(f"{LABELS[case]}, {load} kg m²: {verdicts[(load, case)]}", fontsize="small")
            ax.grid(alpha=0.3)
            if j == 0:
                ax.set_ylabel("error [mrad]")
            if i == len(loads) - 1:
                ax.set_xlabel("time [s]")
    return fig
