"""Figures of an H∞ torque-filter design (theory side of the paper's Figs. 4 and 6).

Functions take data and return matplotlib Figures, every frequency response as a Bode plot
(magnitude and unwrapped phase); nothing is saved here and MuJoCo is never imported.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from jtfsim.controller import DiscreteFilter
from jtfsim.hinf.cache import hinf_spec
from jtfsim.hinf.result import TorqueFilterDesign
from jtfsim.hinf.weights import Weights, build_weights
from jtfsim.plant import transfer
from jtfsim.plots.style import (
    CHI,
    HINF,
    KG_M2,
    LABELS,
    LAMBDA,
    WIDTH_IN,
    bode_axes,
    colour,
    db,
    legend_outside,
    phase_deg,
    styled,
)
from jtfsim.scenario import Scenario


def default_frequencies(scenario: Scenario, n: int = 800) -> np.ndarray:
    """Log grid from 0.1 Hz to just below the control Nyquist frequency."""
    return np.geomspace(0.1, 0.499 * scenario.controller.rate_hz, n)


@styled
def weights_figure(design: TorqueFilterDesign, weights: Weights, frequency_hz) -> Figure:
    """|W1|, |W2| and Q (continuous and Tustin, magnitude and phase) against frequency."""
    f = np.asarray(frequency_hz, float)
    qc = design.continuous_response(f)
    qd = design.q_discrete.frequency_response(f)
    fig = Figure(figsize=(WIDTH_IN, 4.2), layout="constrained")
    mag, ph = bode_axes(fig)
    mag.semilogx(f, db(weights.w1_magnitude(f)), color="0.3", label=f"$|W_1|$ ({weights.w1_kind})")
    if weights.w2 is not None or weights.robust:
        mag.semilogx(f, db(weights.w2_magnitude(f)), color="0.6", label="$|W_2|$")
    for response, style, label in ((qc, "-", "$Q$ continuous"), (qd, "--", "$Q$ discrete (Tustin)")):
        mag.semilogx(f, db(response), style, color=colour("hinf"), label=label)
        ph.semilogx(f, phase_deg(response), style, color=colour("hinf"))
    mag.set_title(f"{HINF} weights and filter $Q$ ($\\gamma$ = {design.gamma:.3g})")
    legend_outside(mag)
    return fig


@styled
def sensitivity_figure(scenario: Scenario, filters: dict[str, DiscreteFilter | None], frequency_hz) -> Figure:
    """Bode plots of χ = HQ − 1 and S_t (sampled controller, exact delay) for each torque filter.

    `filters` maps a torque-feedback type ("none", "unity", "hinf") to its DiscreteFilter (None: no JTF).
    """
    f = np.asarray(frequency_hz, float)
    fig = Figure(figsize=(WIDTH_IN, 4.2), layout="constrained")
    left, right = fig.add_gridspec(1, 2, wspace=0.08)
    chi_mag, chi_ph = bode_axes(fig, left, f"$|{CHI[1:-1]}| = |HQ - 1|$ [dB]")
    st_mag, st_ph = bode_axes(fig, right, "$|S_t|$ [dB rad/(N m)]")
    for kind, filt in filters.items():
        resp = transfer.sensitivities(scenario, f, filt)
        style = {"color": colour(kind), "label": LABELS.get(kind, kind)}
        chi_mag.semilogx(f, db(resp.chi), **style)
        chi_ph.semilogx(f, phase_deg(resp.chi), color=style["color"])
        st_mag.semilogx(f, db(resp.torque), **style)
        st_ph.semilogx(f, phase_deg(resp.torque), color=style["color"])
    chi_mag.set_title(f"{CHI} (eq. 4)")
    st_mag.set_title("disturbance sensitivity $S_t = \\theta/\\tau_s = -S_d\\,\\chi$")
    legend_outside(st_mag)
    return fig


@styled
def load_figure(scenario: Scenario, load_inertias, frequency_hz) -> Figure:
    """Bode plot of Λ(jω) = τ_s/τ_n of the rotor-sensor-link model for several load inertias."""
    f = np.asarray(frequency_hz, float)
    fig = Figure(figsize=(WIDTH_IN, 4.0), layout="constrained")
    mag, ph = bode_axes(fig, magnitude_label=f"$|{LAMBDA[1:-1]}|$ [dB]")
    for i, j in enumerate(load_inertias):
        response = transfer.load_response(scenario, f, j)
        shade = str(0.55 * i / max(1, len(load_inertias) - 1))
        mag.semilogx(f, db(response), color=shade, label=f"$J_l$ = {j:g} {KG_M2}")
        ph.semilogx(f, phase_deg(response), color=shade)
    mag.set_title(f"rotor-load transfer function {LAMBDA} = $\\tau_s/\\tau_n$ (eq. 9)")
    legend_outside(mag)
    return fig


def design_figures(scenario: Scenario, design: TorqueFilterDesign, frequency_hz=None) -> dict[str, Figure]:
    """All design figures by name: weights (|W1|, |W2|, Q) and sensitivities for none / unity / H∞."""
    f = default_frequencies(scenario) if frequency_hz is None else np.asarray(frequency_hz, float)
    dt = scenario.control_period_s
    filters = {"none": None, "unity": DiscreteFilter.gain(1.0, dt), "hinf": design.q_discrete}
    figures = {
        "weights": weights_figure(design, build_weights(scenario, hinf_spec(scenario)), f),
        "sensitivity": sensitivity_figure(scenario, filters, f),
    }
    if design.w1_kind == "load":
        figures["load"] = load_figure(scenario, design.spec.get("load_inertias", []), f)
    return figures
