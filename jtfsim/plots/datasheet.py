"""The one-page datasheet: the numbers as text and four plots, on an A4 page. Takes the datasheet's
data and returns a Figure; the CLI saves it (PDF, PNG). `number` is the one format every printed
value goes through, so a test can find `jtfsim analyze`'s and `jtfsim design`'s numbers on the page."""

from __future__ import annotations

import textwrap
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from jtfsim.plots import plain
from jtfsim.plots.style import HINF, LABELS, PLAIN_LABELS, colour, db, legend_above, phase_deg, styled

A4_IN = (8.27, 11.69)


def number(x: float | None, digits: int = 4) -> str:
    """A value as the page prints it: `digits` significant digits, "n/a" for None."""
    return "n/a" if x is None else f"{x:.{digits}g}"


def _boundaries(report: dict[str, Any]) -> str:
    found = report["critical_load_inertia"]
    if not found:
        lo, hi = report["inertia_range"]
        return f"none in [{number(lo)}, {number(hi)}] kg m²"
    return "; ".join(f"{t['becomes']} at {number(t['load_inertia'])} kg m²" for t in found)


def text_lines(sheet: dict[str, Any]) -> list[str]:
    """The page's text: parameters, per-law analysis, margins, design, bandwidth, resolution."""
    p = sheet["parameters"]
    lines = [
        f"rotor J_r {number(p['rotor_inertia_kg_m2'])} kg m², b {number(p['rotor_damping_nms_per_rad'])} N m s/rad;  "
        f"sensor k_s {number(p['sensor_stiffness_nm_per_rad'])} N m/rad, c_s {number(p['sensor_damping_nms_per_rad'])} N m s/rad",
        f"link J_l {number(p['load_inertia_kg_m2'])} kg m², m g r {number(p['gravity_stiffness_nm_per_rad'])} N m/rad;  "
        f"actuator tau_a {number(1e3 * p['actuator_time_constant_s'])} ms, T {number(1e3 * p['actuator_delay_s'])} ms, "
        f"limit {number(p['torque_limit_nm'])} N m;  {number(p['control_rate_hz'])} Hz",
    ]
    m = sheet["analysis"]["none"]["pid_margins"]
    lines.append(
        f"PID loop C H M: gain margin {number(m['gain_margin_db'])} dB, phase margin {number(m['phase_margin_deg'])} deg "
        f"at {number(m['crossover_hz'])} Hz"
    )
    for law in ("none", "unity", "hinf"):
        a = sheet["analysis"][law]
        lines.append(
            f"{PLAIN_LABELS[law]}: {'stable' if a['stable'] else 'UNSTABLE'} at {number(a['load_inertia'])} kg m², "
            f"max |z| {a['max_pole_magnitude']:.6f}, growth {number(a['growth_rate_per_s'])} /s; boundaries: {_boundaries(a)}"
        )
    d = sheet["design"]
    lines.append(
        f"H∞ design: gamma {number(d['gamma'])}, achieved norm {number(d['achieved_norm'])} (exact delay), "
        f"order {d['order']} of {d['full_order']}, W1 {d['w1']}, Tustin mismatch {number(100 * d['mismatch'])} % "
        f"below {number(d['mismatch_below_hz'])} Hz"
    )
    bw = sheet["torque_bandwidth"]
    lines.append(f"torque bandwidth (-3 dB of tau_s/u): output locked {number(bw['locked_output_hz'])} Hz")
    res = sheet["smallest_resolvable_disturbance_nm"]
    if p["encoder_resolution_rad"] > 0:
        enc = "; ".join(
            f"{PLAIN_LABELS[law]} "
            + ", ".join(f"{number(v)} N m at {k.removesuffix('_hz')} Hz" for k, v in res["encoder"][law].items())
            for law in res["encoder"]
        )
        lines.append(f"smallest resolvable rotor torque (one encoder quantum, q/|theta/tau_rotor|): {enc}")
    else:
        lines.append("smallest resolvable disturbance: an ideal encoder (encoder_resolution_rad 0) sets no bound")
    lines.append(f"torque sensor noise {number(res['sensor_noise_rms'])} N m RMS")
    return lines


@styled
def page(sheet: dict[str, Any], frequency_hz: np.ndarray, st: dict[str, np.ndarray], q: np.ndarray) -> Figure:
    """The datasheet page (module doc)."""
    fig = Figure(figsize=A4_IN)
    fig.text(0.06, 0.975, plain(f"jtfsim joint datasheet: {sheet['scenario']}"), fontsize=12, va="top")
    wrapped = [part for line in text_lines(sheet) for part in textwrap.wrap(line, 125, subsequent_indent="    ")]
    for i, line in enumerate(wrapped):
        fig.text(0.06, 0.95 - i * 0.0135, plain(line), fontsize=7.0, va="top", ha="left")
    top = 0.95 - len(wrapped) * 0.0135 - 0.05
    grid = fig.add_gridspec(3, 2, left=0.1, right=0.96, bottom=0.05, top=top, hspace=0.55, wspace=0.32)
    ax_st = fig.add_subplot(grid[0, :])
    for law, values in st.items():
        ax_st.semilogx(frequency_hz, db(values), color=colour(law), label=LABELS[law])
    ax_st.set(xlabel="frequency [Hz]", ylabel="$|S_t|$ [dB rad/(N m)]")
    legend_above(ax_st, ncol=3)
    ax_bw = fig.add_subplot(grid[1, 0])
    free = [(r["inertia_ratio"], r["bandwidth_hz"]) for r in sheet["torque_bandwidth"]["free_output"] if r["bandwidth_hz"]]
    if free:
        ax_bw.loglog(*zip(*free, strict=True), "o-", ms=3, color="k", label="output free")
    locked = sheet["torque_bandwidth"]["locked_output_hz"]
    if locked:
        ax_bw.axhline(locked, color="#b2182b", ls="--", lw=0.8, label="output locked")
    ax_bw.set(xlabel="load-to-rotor inertia ratio", ylabel="torque bandwidth [Hz]")
    legend_above(ax_bw, ncol=2)
    mag = fig.add_subplot(grid[1, 1])
    mag.semilogx(frequency_hz, db(q), color=colour("hinf"))
    mag.set(ylabel=f"|Q| of {HINF} [dB]", xlabel="frequency [Hz]")
    ph = fig.add_subplot(grid[2, 1], sharex=mag)
    ph.semilogx(frequency_hz, phase_deg(q), color=colour("hinf"))
    ph.set(ylabel="phase of Q [°]", xlabel="frequency [Hz]")
    boundary = fig.add_subplot(grid[2, 0])
    for i, law in enumerate(("none", "unity", "hinf")):
        for t in sheet["analysis"][law]["critical_load_inertia"]:
            boundary.plot([t["load_inertia"]], [i], "o", color=colour(law))
        lo, hi = sheet["analysis"][law]["inertia_range"]
        boundary.plot([lo, hi], [i, i], color=colour(law), lw=0.8)
    boundary.set(xscale="log", yticks=[0, 1, 2], yticklabels=[LABELS[k] for k in ("none", "unity", "hinf")],
                 xlabel="stability transitions in load inertia [kg m²]")
    return fig
