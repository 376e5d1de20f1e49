"""Figures of the inner-loop comparison: one per quantity, one colour per law in all of them."""

from __future__ import annotations

from matplotlib.figure import Figure

from jtfsim.plots.reproduction import _estimate, _model
from jtfsim.plots.style import KG_M2, TAU_S, WIDTH_IN, bode_axes, legend_outside, styled

# Okabe-Ito, the torque-feedback colours of style.COLOURS for the pid_jtf laws
LAW_COLOURS = {"none": "#4D4D4D", "unity": "#E69F00", "hinf": "#0072B2", "dob": "#D55E00", "kalman": "#CC79A7"}
OBSERVER_KEYS = {"pid_dob": "dob", "pid_kalman": "kalman"}  # controller.law -> the comparison's key
LAW_LABELS = {"none": "no JTF", "unity": "unity JTF", "hinf": "H$_\\infty$ JTF", "dob": "DOB", "kalman": "Kalman"}


@styled
def sensitivity(estimates: dict, models: dict, coherence_min: float) -> Figure:
    """|S_t| per law: the sampled loop's (line) and the ramp logs' estimate (dashed, where trusted)."""
    fig = Figure(figsize=(WIDTH_IN, 4.4), layout="constrained")
    mag, ph = bode_axes(fig, magnitude_label=f"$|\\theta/{TAU_S[1:-1]}|$ [dB rad/(N m)]")
    for law, est in estimates.items():
        colour, label = LAW_COLOURS[law], LAW_LABELS[law]
        _model(mag, ph, models[law], color=colour, lw=1.3, label=f"{label}: sampled loop")
        _estimate(mag, ph, est, coherence_min, models[law], color=colour, label=f"{label}: estimate")
    mag.set_title(f"disturbance sensitivity per inner loop (estimates where coherence > {coherence_min:g})")
    legend_outside(mag)
    return fig


def _grouped_bars(groups: list[str], laws: list[str], value, ylabel: str, hatched=lambda law, group: False) -> Figure:
    """One bar per law in each group, `value(law, group)` high, the laws side by side in their colours."""
    fig = Figure(figsize=(WIDTH_IN / 2, 2.8), layout="constrained")
    ax = fig.add_subplot()
    width = 0.8 / len(laws)
    for i, law in enumerate(laws):
        for j, group in enumerate(groups):
            ax.bar(j + (i - (len(laws) - 1) / 2) * width, value(law, group), width, color=LAW_COLOURS[law],
                   hatch="///" if hatched(law, group) else None, edgecolor="white",
                   label=LAW_LABELS[law] if j == 0 else None)
    ax.set_xticks(range(len(groups)), groups)
    ax.set_ylabel(ylabel)
    ax.grid(axis="x", visible=False)
    legend_outside(ax)
    return fig


def _number(x: float | None) -> float:
    return float("nan") if x is None else x  # a band with no coherent bins is left empty


@styled
def attenuation(bands: dict) -> Figure:
    """Band-mean attenuation of S_t on no JTF, per law and band."""
    names = list(bands)
    return _grouped_bars([f"{b} Hz" for b in names], list(bands[names[0]]),
                         lambda law, band: _number(bands[band.removesuffix(" Hz")][law]), "attenuation on no JTF [dB]")


@styled
def dynamic_errors(cases: dict, loads) -> Figure:
    """RMS tracking error per law at each load (log scale); unstable runs hatched."""
    laws = list(dict.fromkeys(key.split("/", 1)[1] for key in cases))
    by_label = {f"{load:g} {KG_M2}": load for load in loads}

    def case(law, group):
        return cases[f"{by_label[group]}/{law}"]

    fig = _grouped_bars(list(by_label), laws, lambda law, g: 1e3 * case(law, g)["rms_error_rad"],
                        "RMS error [mrad], hatched: unstable", lambda law, g: not case(law, g)["stable"])
    fig.axes[0].set_yscale("log")
    return fig


@styled
def boundaries(found: dict, span) -> Figure:
    """Each law's stability transitions in load inertia: linear (circle) and simulated (cross)."""
    fig = Figure(figsize=(WIDTH_IN / 2, 2.8), layout="constrained")
    ax = fig.add_subplot()
    laws = list(found)
    for i, law in enumerate(laws):
        ax.plot(span, [i, i], color=LAW_COLOURS[law], lw=0.6, alpha=0.5)
        for t in found[law]:
            ax.plot(t["linear"], i, "o", mfc="none", color=LAW_COLOURS[law])
            if t["simulation"] is not None:
                ax.plot(t["simulation"], i, "x", color=LAW_COLOURS[law])
            ax.annotate(t["becomes"][0], (t["linear"], i), xytext=(0, 5), textcoords="offset points", fontsize=7, ha="center")
    ax.set_xscale("log")
    ax.set_yticks(range(len(laws)), [LAW_LABELS[law] for law in laws])
    ax.set_xlabel(f"load inertia [{KG_M2}] (o linear, x simulation; u/s: becomes unstable/stable)")
    return fig
