"""The linear analysis `jtfsim analyze` reports: stability at the scenario's load, margins, boundaries."""

from __future__ import annotations

import math
from typing import Any

from jtfsim import assembly, limits
from jtfsim.controller import DiscreteFilter
from jtfsim.linear import contact_edge, sampled
from jtfsim.linear.harmonics import harmonic_predictions
from jtfsim.plant.parameters import nonlinear_effects
from jtfsim.scenario import Scenario

DEFAULT_RANGE = (0.05, 5.0)  # kg m^2: the paper's loads sit well inside


def _number(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None  # JSON has no inf / NaN


def analyze(
    scenario: Scenario,
    torque_filter: DiscreteFilter | None = None,
    inertia_range=DEFAULT_RANGE,
    grid_points: int = 60,
    *,
    law=None,
) -> dict[str, Any]:
    """Sampled closed-loop stability, PID-loop margins and every stability transition in load inertia.

    `torque_filter`: the Q analysed; None, the scenario's own (what it simulates). `law`: a
    built law instead of the scenario's (then `torque_filter` is not used).
    """
    limits.check_inertia_range(inertia_range)
    if torque_filter is None and law is None:
        torque_filter = assembly.torque_filter(scenario)[0]
    realisation = sampled.law_realisation(scenario, torque_filter, law)
    loop = sampled.closed_loop(scenario, None, realisation=realisation)
    warnings = sampled.step_warnings(scenario, loop)
    margins = sampled.pid_margins(scenario)
    transitions = sampled.critical_load_inertias(
        scenario, torque_filter, *inertia_range, n=grid_points, law=law
    )
    messages = [w.message() for w in warnings]
    left_out = nonlinear_effects(scenario)
    if left_out:
        messages.append(f"the linear model leaves out the nonlinear plant effects {', '.join(left_out)}")
    c = scenario.controller
    if c.sensor_resolution_nm or c.sensor_offset_nm or c.sensor_drift_nm_per_s:
        messages.append("the linear model leaves out the torque sensor's resolution, offset and drift")
    edge = contact_edge.edge_sides(scenario, realisation)  # on a wall's edge: both sides, the worse decides
    if edge is not None:
        loop = edge.loop()
        messages.append(edge.message())
    elif scenario.environment.type != "none":  # the loop in contact is jtfsim.linear.contact's (docs/contact.md)
        messages.append(f"this is the free link's loop: the {scenario.environment.type} is left out")
    # cogging and ripple harmonics at the reference's constant speed (only with those effects)
    harmonics = harmonic_predictions(scenario, torque_filter) if law is None else []
    report = {
        "load_inertia": scenario.plant.link.inertia,
        "stable": loop.stable if edge is None else edge.stable,
        "max_pole_magnitude": loop.max_pole_magnitude,
        "dominant_frequency_hz": loop.dominant_frequency_hz,
        "growth_rate_per_s": loop.growth_rate_per_s,
        # the same units as a run's metrics.json dominant_mode, for comparison with the simulation
        "dominant_mode": {
            "frequency_hz": loop.dominant_frequency_hz,
            "growth_rate_per_s": loop.growth_rate_per_s,
        },
        "warnings": messages,
        "pid_margins": {
            "gain_margin": _number(margins.gain_margin),
            "gain_margin_db": _number(margins.gain_margin_db),
            "phase_margin_deg": _number(margins.phase_margin_deg),
            "crossover_hz": _number(margins.crossover_hz),
            "phase_crossover_hz": _number(margins.phase_crossover_hz),
        },
        "critical_load_inertia": [
            {
                "load_inertia": t.load_inertia,
                "becomes": t.becomes,
                "dominant_frequency_hz": t.dominant_frequency_hz,
            }
            for t in transitions
        ],
        "inertia_range": list(inertia_range),
        "grid_points": grid_points,
    }
    if harmonics:
        report["harmonics"] = harmonics
    if edge is not None:
        report["contact_edge"] = edge.to_json()
    return report
