"""Figures of the reproduction, mirroring the paper's Figs. 3, 4, 5, 6 and 8.

Each function takes estimates and model responses and returns a Figure (no MuJoCo). Models
are drawn as solid curves on their own log-frequency grid (smooth at low frequency); the
estimates as dashed lines over them, only where they mean something: coherence above the
threshold and below the aliasing band near Nyquist. Every frequency response is a Bode
plot: magnitude and unwrapped phase.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from jtfsim.plots.style import (
    KG_M2,
    LABELS,
    LAMBDA,
    TAU_S,
    WIDTH_IN,
    bode_axes,
    colour,
    db,
    figure_legend,
    legend_outside,
    phase_deg,
    styled,
)

# above this fraction of Nyquist the held command's spectral images alias into the logs and
# the estimates stray; the figures draw estimates below it only (the identification's fit band
# ends at the same frequency)
ESTIMATE_BAND_FRACTION = 0.6
CLIP_MARGIN = 1.15  # a row's y-range over its largest stable error


def _trusted(estimate, coherence_min: float) -> np.ndarray:
    """Bins to draw: coherent and below the aliasing band."""
    nyquist = estimate.sample_rate_hz / 2
    return (estimate.coherence > coherence_min) & (estimate.frequency_hz <= ESTIMATE_BAND_FRACTION * nyquist)


def _aligned_phase(estimate, keep: np.ndarray, model) -> np.ndarray:
    """Unwrapped phase [deg] of the trusted bins (NaN elsewhere), each contiguous stretch on the
    model's branch: phase is known modulo 360°, and noisy bins between stretches say nothing."""
    f = estimate.frequency_hz
    out = np.full(f.shape, np.nan)
    model_phase = phase_deg(model[1]) if model is not None else None
    edges = np.flatnonzero(np.diff(np.r_[0, keep.astype(int), 0]))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        stretch = np.degrees(np.unwrap(np.angle(estimate.response[start:stop])))
        if model_phase is not None:
            target = np.interp(f[start], model[0], model_phase)
            stretch -= 360.0 * np.round((stretch[0] - target) / 360.0)
        out[start:stop] = stretch
    return out


def _estimate(mag, ph, estimate, coherence_min: float, model=None, **style) -> None:
    """Dashed magnitude and phase of an estimate, NaN (not drawn) where not trusted."""
    keep = _trusted(estimate, coherence_min)
    f = estimate.frequency_hz
    phase = _aligned_phase(estimate, keep, model)
    mag.semilogx(f, np.where(keep, db(estimate.response), np.nan), "--", lw=0.9, **style)
    style.pop("label", None)
    ph.semilogx(f, phase, "--", lw=0.9, **style)


def _model(mag, ph, model, **style) -> None:
    """Solid magnitude and phase of a model given as (frequency_hz, response)."""
    f, response = model
    mag.semilogx(f, db(response), **style)
    style.pop("label", None)
    ph.semilogx(f, phase_deg(response), **style)


@styled
def fig3_identification(st, st_model, actuator, actuator_model, actuator_fit, coherence_min: float) -> Figure:
    """Fig. 3: Bode plots of S_t (no JTF) and of the actuator H, estimates over models, with the fit."""
    fig = Figure(figsize=(WIDTH_IN, 4.4), layout="constrained")
    left, right = fig.add_gridspec(1, 2, wspace=0.1)
    st_mag, st_ph = bode_axes(fig, left, "$|S_t|$ [dB rad/(N m)]")
    _model(st_mag, st_ph, st_model, color="k", lw=1.2, label="model (sampled loop)")
    _estimate(st_mag, st_ph, st, coherence_min, st_model, color=colour("none"), label="estimate (Welch H1)")
    st_mag.set_title("disturbance sensitivity $\\theta/\\tau_s$, no JTF")
    h_mag, h_ph = bode_axes(fig, right, "$|H|$ [dB]")
    # not black: the figure's one legend would show two identical solid black entries
    _model(h_mag, h_ph, actuator_model, color="#8C510A", lw=1.2, label="true actuator (held command)")
    _estimate(
        h_mag,
        h_ph,
        actuator,
        coherence_min,
        actuator_model,
        color="#009E73",
        label="estimate $u \\to \\tau_d$",
    )
    f = actuator_model[0]
    fit = actuator_fit.sampled_response(f)
    tau, delay = 1e3 * actuator_fit.time_constant_s, 1e3 * actuator_fit.delay_s
    _model(
        h_mag,
        h_ph,
        (f, fit),
        color="#CC79A7",
        ls=":",
        lw=1.6,
        label=f"fit $\\tau_a$={tau:.3f} ms, $T$={delay:.3f} ms",
    )
    # the fitted delay's own phase line, with the hold's half tick: what the phase reveals
    half_tick = 0.5 / st.sample_rate_hz
    h_ph.semilogx(
        f,
        -360.0 * f * (actuator_fit.delay_s + half_tick),
        color="0.5",
        lw=0.8,
        label="delay alone, $-360° f\\,(T + \\Delta/2)$",
    )
    h_mag.set_title("actuator $H = e^{-sT}/(\\tau_a s + 1)$")
    figure_legend(fig, (st_mag, h_mag, h_ph), ncol=3)
    return fig


@styled
def fig4_uncertainty_and_load(
    actuator, nominal, bound_f, bound_mag, coherence_min: float, loads: dict, true_delta=None, seen_delta=None
) -> Figure:
    """Fig. 4: uncertainty |H_est/H − 1| with its bound (left); Bode plot of Λ per load (right).

    `nominal`: the nominal actuator on the estimate's bins; `loads`: load -> (estimate, (f, model));
    `true_delta`: (f, Δ) of the stand-in's actual modelling error, `seen_delta` the model of what the
    estimate measures (Δ through the τ_d rebuild), each drawn if given.
    """
    fig = Figure(figsize=(WIDTH_IN, 3.8), layout="constrained")
    left, right = fig.add_gridspec(1, 2, wspace=0.12)
    ax = fig.add_subplot(left)
    keep = _trusted(actuator, coherence_min) & (actuator.frequency_hz <= bound_f[-1])
    f = actuator.frequency_hz[keep]
    with np.errstate(divide="ignore", invalid="ignore"):
        ax.semilogx(
            f,
            db(actuator.response[keep] / nominal[keep] - 1),
            "--",
            color="#009E73",
            lw=0.9,
            label="estimate",
        )
    if true_delta is not None:
        ax.semilogx(true_delta[0], db(true_delta[1]), color="#E69F00", lw=1.0, label="stand-in's true $|\\Delta|$")
    if seen_delta is not None:
        ax.semilogx(seen_delta[0], db(seen_delta[1]), color="#56B4E9", lw=1.0, ls="-.", label="model of the estimate (via the rebuild)")
    ax.semilogx(bound_f, db(bound_mag), "k", lw=1.2, label="first-order bound $|\\Delta_H|$")
    ax.set(xlabel="frequency [Hz]", ylabel="$|H_{est}/H - 1|$ [dB]", title="actuator uncertainty")
    mag, ph = bode_axes(fig, right, f"$|{LAMBDA[1:-1]}| = |\\tau_s/\\tau_n|$ [dB]")
    for (load, (estimate, model)), shade in zip(loads.items(), ("#0072B2", "#D55E00"), strict=False):
        _model(mag, ph, model, color=shade, lw=1.2, label=f"model {load} {KG_M2}")
        _estimate(mag, ph, estimate, coherence_min, model, color=shade, label=f"estimate {load} {KG_M2}")
    mag.set_title(f"rotor-load transfer function {LAMBDA}")
    figure_legend(fig, (ax, mag), ncol=3)
    return fig


ROBUST_COLOUR = "#CC79A7"  # the robust design's run (--hardware-like), apart from the torque-feedback types
ENDED_COLOUR = "#b2182b"


@styled
def fig5_ramp_errors(runs: dict, ended: dict | None = None, labels: dict | None = None) -> Figure:
    """Fig. 5: ramp tracking errors under random torque disturbance.

    `ended`: case -> why its run ended early (a divergence rule): its trace ends in a marked cross
    with the reason and the time, clipped to the scale of the runs that lasted. `labels`: the
    legend's names of cases that are not a torque-feedback type (``"robust"``: the robust design's
    run of ``reproduce --hardware-like``).
    """
    ended, labels = ended or {}, labels or {}
    fig = Figure(figsize=(WIDTH_IN, 2.8), layout="constrained")
    ax = fig.subplots()
    errors = {case: 1e3 * (ts["reference"] - ts["theta"]) for case, ts in runs.items()}
    lasted = [e for case, e in errors.items() if not ended.get(case) and e.size] or [e for e in errors.values() if e.size]
    peak = max((float(np.max(np.abs(e))) for e in lasted), default=0.0)
    limit = CLIP_MARGIN * peak if peak > 0 else 1.0
    for case, ts in runs.items():
        e, name = errors[case], labels.get(case, LABELS.get(case, case))
        shade = ROBUST_COLOUR if case == "robust" else colour(case)
        ax.plot(ts["t"], np.clip(e, -limit, limit), lw=0.7, color=shade, label=name)
        if ended.get(case) and e.size:
            end = float(np.clip(e[-1], -limit, limit))
            ax.plot(ts["t"][-1], end, marker="X", ms=8, color=ENDED_COLOUR, mec="k", mew=0.5, ls="none", zorder=5)
            ax.annotate(
                f"{name}: run ended at {ts['t'][-1]:.2f} s ({ended[case]})",
                (ts["t"][-1], end),
                xytext=(8, -10 if end > 0 else 10),
                textcoords="offset points",
                fontsize=7,
                color=ENDED_COLOUR,
                va="center",
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.9},
            )
    ax.set_ylim(-limit, limit)
    ax.set(xlabel="time [s]", ylabel="tracking error $r - \\theta$ [mrad]")
    legend_outside(ax)
    return fig


@styled
def fig6_sensitivity(estimates: dict, models: dict, coherence_min: float) -> Figure:
    """Fig. 6: Bode plot of S_t per torque feedback, estimate (dashed, where trusted) over model (f, S_t)."""
    fig = Figure(figsize=(WIDTH_IN, 4.4), layout="constrained")
    mag, ph = bode_axes(fig, magnitude_label=f"$|S_t| = |\\theta/{TAU_S[1:-1]}|$ [dB rad/(N m)]")
    for case, est in estimates.items():
        _model(mag, ph, models[case], color=colour(case), lw=1.3, label=f"{LABELS[case]}: model")
        _estimate(
            mag, ph, est, coherence_min, models[case], color=colour(case), label=f"{LABELS[case]}: estimate"
        )
    mag.set_title(f"disturbance sensitivity (estimates where coherence > {coherence_min:g})")
    legend_outside(mag)
    return fig


@styled
def fig8_dynamic_errors(runs: dict, verdicts: dict) -> Figure:
    """Fig. 8: tracking errors, rows = loads (one y-scale per row), columns = no / unity / H∞ JTF.

    A row's scale fits its stable runs; an unstable run beyond it is clipped, with a marker
    where it leaves the scale. Every panel states its RMS error; a run not made (its design
    refused) leaves its panel empty, saying so.
    """
    loads = sorted({load for load, _ in runs})
    cases = [c for c in LABELS if any(c == k for _, k in runs)]
    fig = Figure(figsize=(WIDTH_IN, 2.1 * len(loads) + 0.3), layout="constrained")
    axes = fig.subplots(len(loads), len(cases), sharex=True, squeeze=False)
    for i, load in enumerate(loads):
        errors = {
            case: 1e3 * (runs[(load, case)]["reference"] - runs[(load, case)]["theta"])
            for case in cases
            if (load, case) in runs
        }
        stable = [c for c in errors if verdicts[(load, c)] == "stable"] or list(errors)
        peak = max(float(np.max(np.abs(errors[c]))) if errors[c].size else 0.0 for c in stable)
        limit = CLIP_MARGIN * peak if peak > 0 else 1.0
        for j, case in enumerate(cases):
            if case not in errors:
                axes[i][j].set_title(f"{LABELS[case]}, {load} {KG_M2}: not run")
                axes[i][j].text(0.5, 0.5, "design refused", transform=axes[i][j].transAxes, ha="center", va="center")
                continue
            ts, e, ax = runs[(load, case)], errors[case], axes[i][j]
            ax.plot(ts["t"], np.clip(e, -limit, limit), lw=0.7, color=colour(case))
            ax.set_ylim(-limit, limit)
            outside = np.flatnonzero(np.abs(e) > limit)
            if outside.size:
                k = outside[0]
                ax.plot(
                    ts["t"][k], np.sign(e[k]) * limit, marker="^" if e[k] > 0 else "v", color="#b2182b", ms=6
                )
                ax.text(
                    0.02,
                    0.96,
                    f"clipped: off scale from {ts['t'][k]:.2f} s (peak {np.max(np.abs(e)):.3g} mrad)",
                    transform=ax.transAxes,
                    va="top",
                    fontsize=7,
                    color="#b2182b",
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.9},
                )
            rms = float(np.sqrt(np.mean(e**2))) if e.size else float("nan")
            ax.text(
                0.98,
                0.04,
                f"RMS {rms:.3g} mrad",
                transform=ax.transAxes,
                ha="right",
                va="bottom",
                fontsize=7.5,
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.8", "alpha": 0.9},
            )
            ax.set_title(f"{LABELS[case]}, {load} {KG_M2}: {verdicts[(load, case)]}")
            if j == 0:
                ax.set_ylabel("$r - \\theta$ [mrad]")
            if i == len(loads) - 1:
                ax.set_xlabel("time [s]")
    return fig
