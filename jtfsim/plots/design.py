"""Figures of an H-infinity torque-filter design (theory side of the paper's Figs. 4 and 6).

Functions take data and return matplotlib Figures; nothing is saved here and MuJoCo is never
imported (only the CLI writes files).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from jtfsim.controller import DiscreteFilter
from jtfsim.hinf.cache import hinf_spec
from jtfsim.hinf.result import TorqueFilterDesign
from jtfsim.hinf.weights import Weights, build_weights
from jtfsim.plant import transfer
from jtfsim.scenario import Scenario


def _db(x) -> np.ndarray:
    return 20 * np.log10(np.maximum(np.abs(x), 1e-300))


def default_frequencies(scenario: Scenario, n: int = 800) -> np.ndarray:
    """Log grid from 0.1 Hz to just below the control Nyquist frequency."""
    return np.geomspace(0.1, 0.499 * scenario.controller.rate_hz, n)


def weights_figure(design: TorqueFilterDesign, weights: Weights, frequency_hz) -> Figure:
    """|W1|, |W2| and |Q| (continuous and discrete) against frequency."""
    f = np.asarray(frequency_hz, float)
    w = weights
    s = 2j * np.pi * f
    qc = np.polyval(design.q_num, s) / np.polyval(design.q_den, s)
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.add_subplot()
    ax.semilogx(f, _db(w.w1_magnitude(f)), label=f"|W1| ({w.w1_kind})")
    if w.w2 is not None or w.robust:
        ax.semilogx(f, _db(w.w2_magnitude(f)), label="|W2|")
    ax.semilogx(f, _db(qc), label="|Q| continuous")
    ax.semilogx(f, _db(design.q_discrete.frequency_response(f)), "--", label="|Q| discrete (Tustin)")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("magnitude [dB]")
    ax.set_title(f"H-infinity weights and filter (gamma = {design.gamma:.3g})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig


def sensitivity_figure(scenario: Scenario, filters: dict[str, DiscreteFilter | None], frequency_hz) -> Figure:
    """|chi| and |S_t| (sampled controller, exact delay) for each named torque filter.

    `filters` maps a label (e.g. "none", "unity", "H-infinity") to its DiscreteFilter (None = no JTF).
    """
    f = np.asarray(frequency_hz, float)
    fig = Figure(figsize=(7, 6.5), layout="constrained")
    ax_chi, ax_st = fig.subplots(2, 1, sharex=True)
    for label, filt in filters.items():
        resp = transfer.sensitivities(scenario, f, filt)
        ax_chi.semilogx(f, _db(resp.chi), label=label)
        ax_st.semilogx(f, _db(resp.torque), label=label)
    ax_chi.set_ylabel("|chi| = |HQ - 1| [dB]")
    ax_st.set_ylabel("|S_t| [dB rad/(N m)]")
    ax_st.set_xlabel("frequency [Hz]")
    ax_chi.set_title("disturbance sensitivity (eq. 4, eq. 8)")
    for ax in (ax_chi, ax_st):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    return fig


def load_figure(scenario: Scenario, load_inertias, frequency_hz) -> Figure:
    """|Lambda(jw)| = |tau_s/tau_n| of the rotor-sensor-link model for several load inertias."""
    f = np.asarray(frequency_hz, float)
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.add_subplot()
    for j in load_inertias:
        ax.semilogx(f, _db(transfer.load_response(scenario, f, j)), label=f"J_l = {j:g} kg m^2")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("|Lambda| [dB]")
    ax.set_title("rotor-load transfer function (eq. 9)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig


def design_figures(scenario: Scenario, design: TorqueFilterDesign, frequency_hz=None) -> dict[str, Figure]:
    """All design figures by name: weights (|W1|, |W2|, |Q|) and sensitivities for none/unity/H-infinity."""
    f = default_frequencies(scenario) if frequency_hz is None else np.asarray(frequency_hz, float)
    dt = scenario.control_period_s
    filters = {"none": None, "unity": DiscreteFilter.gain(1.0, dt), "H-infinity": design.q_discrete}
    figures = {
        "weights": weights_figure(design, build_weights(scenario, hinf_spec(scenario)), f),
        "sensitivity": sensitivity_figure(scenario, filters, f),
    }
    if design.w1_kind == "load":
        figures["load"] = load_figure(scenario, design.spec.get("load_inertias", []), f)
    return figures
