"""`jtfsim analyze` for the arm: its coupled loop at the start configuration, each joint's
margins with the other loop closed, and stability over the elbow angle and the payload."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from jtfsim.errors import JtfsimError
from jtfsim.linear import mechanism as linear_mechanism
from jtfsim.linear.mechanism import start_angles

ELBOW_POINTS = 27
PAYLOAD_POINTS = 5
TOP_POLES = 8


def joint_margins(loop: linear_mechanism.MechanismSampledLoop, joint: int) -> dict[str, float]:
    """Gain and phase margins of the loop opened at one joint's command (L = -u_law / u_applied)."""
    import control  # margins only

    a, b, c = linear_mechanism.broken_at(loop, joint)
    gm, pm, _, wpc, wgc, _ = control.stability_margins(control.ss(a, b, -c, 0.0, loop.dt), method="frd")
    to_hz = 1 / (2 * math.pi)
    return {
        # with unstable open-loop poles (positive torque feedback inside the opened loop) the
        # classical margins do not decide stability on their own: Nyquist counts encirclements
        "open_loop_unstable_poles": int(np.sum(np.abs(np.linalg.eigvals(a)) > 1.0)),
        "gain_margin_db": float(20 * math.log10(gm)) if math.isfinite(gm) and gm > 0 else math.inf,
        "phase_margin_deg": float(pm),
        "crossover_hz": float(wgc * to_hz),
        "phase_crossover_hz": float(wpc * to_hz) if math.isfinite(wpc) else math.nan,
    }


def _poles(summary: linear_mechanism.MechanismLoop) -> list[dict[str, float]]:
    order = np.argsort(-np.abs(summary.poles))
    shown = [p for p in summary.poles[order] if p.imag >= 0][:TOP_POLES]
    return [
        {
            "magnitude": float(abs(p)),
            "frequency_hz": float(abs(np.angle(p)) / (2 * math.pi * summary.dt)),
            "growth_rate_per_s": float(math.log(max(abs(p), 1e-300)) / summary.dt),
        }
        for p in shown
    ]


def stability_map(setup_of, scenario, elbows: np.ndarray, payloads: np.ndarray) -> list[list[float]]:
    """Linear growth rate [1/s] at each (payload, elbow): one compile per payload, the laws unchanged."""
    grid = []
    shoulder = start_angles(scenario)[0]
    for payload in payloads:
        compiled = setup_of(scenario.with_values({"mechanism.payload.mass": float(payload)}))
        grid.append([linear_mechanism.closed_loop(compiled, (shoulder, float(q2))).growth_rate_per_s for q2 in elbows])
    return grid


def design_range_check(setup) -> dict[str, list[dict[str, float]]]:
    """Each joint's own one-joint loop (its law, its Q) at the ends of its design range: is the
    per-joint design stable on the joint alone over the loads it was designed for?"""
    from jtfsim.linear import sampled

    out = {}
    for j, joint in enumerate(setup.joints, start=1):
        rows = []
        for load in setup.scenario.chain.load_inertias[j - 1]:
            loop = sampled.closed_loop(joint.scenario, joint.torque_filter, load)
            rows.append({"load_inertia": load, "stable": loop.stable, "growth_rate_per_s": loop.growth_rate_per_s})
        out[f"joint_{j}"] = rows
    return out


def analyze(setup, setup_of) -> dict[str, Any]:
    """The arm's linear report; `setup_of(scenario)` compiles a variant (jtfsim.setup.compile)."""
    scenario = setup.scenario
    if scenario.n_joints != 2:
        raise JtfsimError(
            f"analyze: the chain's report (its map over the elbow and the payload) is for two links, not "
            f"{scenario.n_joints}; jtfsim.linearize gives any chain's loop"
        )
    configuration = start_angles(scenario)
    loop = linear_mechanism.sampled_loop(setup, configuration)
    summary = linear_mechanism.closed_loop(setup, configuration)
    elbows = np.linspace(*scenario.chain.links[1].range_rad, ELBOW_POINTS)
    payloads = np.linspace(0.0, scenario.chain.payload.capacity, PAYLOAD_POINTS)
    grid = stability_map(setup_of, scenario, elbows, payloads)
    return {
        "configuration_rad": list(configuration),
        "payload_kg": scenario.chain.payload.mass,
        "load_inertias": scenario.chain.load_inertias,
        "stable": summary.stable,
        "max_pole_magnitude": summary.max_pole_magnitude,
        "dominant_frequency_hz": summary.dominant_frequency_hz,
        "growth_rate_per_s": summary.growth_rate_per_s,
        "poles": _poles(summary),
        "joint_margins": {f"joint_{j}": joint_margins(loop, j) for j in (1, 2)},
        "one_joint_loops": design_range_check(setup),
        "stability_map": {
            "elbow_rad": elbows.tolist(),
            "payload_kg": payloads.tolist(),
            "growth_rate_per_s": grid,
            "stable_fraction": float(np.mean(np.asarray(grid) < 0)),
        },
        "warnings": [
            f"{name.replace('_', ' ')}: its law is unstable on the joint alone at {row['load_inertia']:.4g} kg m^2, "
            "an end of its design range"
            for name, rows in design_range_check(setup).items()
            for row in rows
            if not row["stable"]
        ],
    }
