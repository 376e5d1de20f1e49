"""The link port report `jtfsim analyze --interaction` prints and writes: passivity, Z-width, coupled stability.

For one joint's scenario (`jtfsim.linear.link_port`): the driving-point impedance of its own
law on a frequency grid to Nyquist, the passivity test and index, and the impedance law's
Z-width around its inner loop in (K, B), passively and against the environment (k_e, b_e),
beside Colgate & Brown's closed form 2 (b - |B|)/dt for the rotor's damping b (a rigid sensor,
no actuator lag or delay: docs/interaction.md). numpy/scipy only.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from jtfsim.controller import DiscreteFilter
from jtfsim.linear import contact_edge, link_port, sampled
from jtfsim.plant.parameters import joint_parameters
from jtfsim.scenario import Scenario

STIFFNESS_POINTS, DAMPING_POINTS = 12, 8


def colgate_brown_limit(rotor_damping: float, damping, dt: float) -> np.ndarray:
    """K below which Colgate & Brown's sampled wall is passive: b > K dt/2 + |B| [N m/rad] (nan where b <= |B|)."""
    k = 2.0 * (rotor_damping - np.abs(np.asarray(damping, float))) / dt
    return np.where(k > 0, k, np.nan)


def default_ranges(scenario: Scenario) -> tuple[tuple[float, float], tuple[float, float]]:
    """(K range, B range) of the default Z-width map: B from -b to 10 b (b the rotor's damping, at
    least 0.1 N m s/rad), K from 0 to twice the K that b + B_max leaks away at the sampled wall's rate dt/2."""
    b = max(scenario.plant.rotor.damping, 0.1)
    damping = (-b, 10.0 * b)
    return (0.0, 4.0 * (b + damping[1]) / scenario.control_period_s), damping


def _number(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None  # JSON has no inf / NaN


def interaction_report(
    scenario: Scenario,
    torque_filter: DiscreteFilter | None = None,
    *,
    stiffness_range: tuple[float, float] | None = None,
    damping_range: tuple[float, float] | None = None,
    environment_stiffness: float = 0.0,
    environment_damping: float = 0.0,
    points: tuple[int, int] = (STIFFNESS_POINTS, DAMPING_POINTS),
) -> dict[str, Any]:
    """The report as a JSON-ready dict (one joint's scenario; `torque_filter` None: its own Q)."""
    defaults = default_ranges(scenario)
    k_lo, k_hi = defaults[0] if stiffness_range is None else stiffness_range
    b_lo, b_hi = defaults[1] if damping_range is None else damping_range
    p = joint_parameters(scenario)
    realisation = sampled.law_realisation(scenario, torque_filter)
    own = link_port.passivity(p, realisation)
    coupled = link_port.coupled_loop(p, realisation, environment_stiffness, environment_damping)
    laws = link_port.impedance_laws(scenario, torque_filter)
    width = link_port.z_width(
        p, laws, np.linspace(k_lo, k_hi, points[0]), np.linspace(b_lo, b_hi, points[1]),
        environment_stiffness, environment_damping,
    )
    colgate = colgate_brown_limit(p.rotor_damping, width.damping, p.dt)
    edge = contact_edge.edge_sides(scenario, realisation)  # the scenario's own wall, where the link starts on it
    return ({} if edge is None else {"contact_edge": edge.to_json()}) | {
        "law": scenario.controller.law,
        "passivity": {
            "passive": own.passive,
            "stable": own.stable,
            "min_real_impedance": own.min_real,
            "at_hz": own.at_hz,
            "growth_rate_per_s": own.loop.growth_rate_per_s,
        },
        "impedance": {
            "frequency_hz": own.frequency_hz.tolist(),
            "real": own.impedance.real.tolist(),
            "imag": own.impedance.imag.tolist(),
        },
        "environment": {"stiffness": environment_stiffness, "damping": environment_damping},
        "coupled": {
            "stable": coupled.stable,
            "growth_rate_per_s": coupled.growth_rate_per_s,
            "dominant_frequency_hz": coupled.dominant_frequency_hz,
        },
        "z_width": {
            "inner_loop": link_port.inner_loop(scenario),
            "stiffness": width.stiffness.tolist(),
            "damping": width.damping.tolist(),
            "passive": width.passive.tolist(),
            "stable": width.stable.tolist(),
            "passive_limit": [_number(x) for x in width.passive_limit],
            "stable_limit": [_number(x) for x in width.stable_limit],
            "colgate_brown_limit": [_number(x) for x in colgate],
        },
    }


def report_lines(name: str, report: dict[str, Any]) -> list[str]:
    """What `jtfsim analyze --interaction` prints."""
    own, env, c, w = report["passivity"], report["environment"], report["coupled"], report["z_width"]
    verdict = "passive" if own["passive"] else "NOT passive" + ("" if own["stable"] else " (the free joint is unstable)")
    # at the grid's lowest frequency Re Z may still be falling (an integrator's -ki/w^2): say so
    edge = " (the grid's lowest frequency)" if own["at_hz"] <= report["impedance"]["frequency_hz"][0] * (1 + 1e-9) else ""
    lines = [
        f"{name} ({report['law']}) at the link: {verdict}; passivity index min Re Z = "
        f"{own['min_real_impedance']:.4g} N m s/rad at {own['at_hz']:.4g} Hz{edge}",
        f"against the environment k_e = {env['stiffness']:g} N m/rad, b_e = {env['damping']:g} N m s/rad: "
        + ("stable" if c["stable"] else "UNSTABLE")
        + f", dominant {c['dominant_frequency_hz']:.2f} Hz, growth {c['growth_rate_per_s']:+.4g} /s",
        *([] if "contact_edge" not in report else [_edge_line(report["contact_edge"])]),
        f"Z-width of the impedance law around {w['inner_loop']}: the largest K [N m/rad] for each B [N m s/rad]",
        f"  {'B':>10} {'passive':>12} {'stable (env)':>13} {'Colgate-Brown':>14}",
    ]
    for b, kp, ks, kc in zip(w["damping"], w["passive_limit"], w["stable_limit"], w["colgate_brown_limit"], strict=True):
        lines.append(f"  {b:>10.4g} {_text(kp, w):>12} {_text(ks, w):>13} {_text(kc, None):>14}")
    return lines


def _edge_line(edge: dict[str, Any]) -> str:
    def said(side: dict[str, Any]) -> str:
        return f"{'stable' if side['stable'] else 'UNSTABLE'} ({side['growth_rate_per_s']:+.4g} /s)"

    return (
        f"the link starts on its wall's edge ({edge['position_rad']:g} rad): free {said(edge['free'])}, in contact "
        f"(k_e = {edge['stiffness']:g} N m/rad, b_e = {edge['damping']:g} N m s/rad) {said(edge['in_contact'])}; "
        + ("stable on both sides" if edge["stable"] else "NOT stable on both sides")
    )


def _text(k: float | None, width: dict | None) -> str:
    if k is None:
        return "none"
    if width is not None and k >= width["stiffness"][-1]:
        return f">= {k:.4g}"
    if width is not None and k < 1e-3 * width["stiffness"][-1]:
        return "K = 0 only"  # the region ends at the least K (the bisection closed in on it)
    return f"{k:.4g}"
