"""What a scenario showed, by the names its `expect` section uses: the run's metrics, its
sampled linear loop and its design, for the whole run and (an arm's) each joint.

The linear loop's stability is always measured, so that a disagreement with the run's
verdict can be reported; margins, the load boundary and gamma only when an expectation asks.
For an arm the linear loop is the coupled loop at the start configuration (one loop: each
joint's `linear` is that loop's), the margins are each joint's with the other loop closed,
as `jtfsim analyze` reports them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from jtfsim.assembly import Setup
from jtfsim.linear import contact_edge, sampled
from jtfsim.scenario.expectations import JointExpect
from jtfsim.sim.result import RunMetrics, RunResult

BOUNDARY_GRID_POINTS = 60  # as `jtfsim analyze`'s default, over its default range


@dataclass
class Measured:
    """One subject's measured values by expectation key (None: not measurable) and notes on them."""

    values: dict[str, Any] = field(default_factory=dict)
    notes: dict[str, str] = field(default_factory=dict)


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _from_metrics(m: RunMetrics, out: Measured) -> None:
    out.values.update(
        {
            "verdict": m.verdict,
            "rms_error_rad": _finite(m.rms_error_rad),
            "max_abs_error_rad": _finite(m.max_abs_error_rad),
            "growth_rate_per_s": _finite(m.growth_rate_per_s),
            "dominant_mode.frequency_hz": None if m.dominant_mode is None else _finite(m.dominant_mode.frequency_hz),
            "dominant_mode.growth_rate_per_s": None
            if m.dominant_mode is None
            else _finite(m.dominant_mode.growth_rate_per_s),
        }
    )
    note = m.divergence or m.stability_note
    if note:
        out.notes["verdict"] = note


def _linear_words(stable: bool, growth: float) -> tuple[str, str]:
    return ("stable" if stable else "unstable"), f"dominant pole {'growing' if growth > 0 else 'decaying'} at {abs(growth):.3g} /s"


def measure_joint(compiled: Setup, result: RunResult, wanted: JointExpect) -> Measured:
    """A one-joint scenario's values."""
    scen = compiled.scenario
    out = Measured()
    _from_metrics(result.metrics, out)
    realisation = sampled.law_realisation(scen, compiled.torque_filter)
    loop = sampled.closed_loop(scen, compiled.torque_filter, realisation=realisation)
    edge = contact_edge.edge_sides(scen, realisation)  # on a wall's edge: stable only if both sides are
    stable, growth = (loop.stable, loop.growth_rate_per_s) if edge is None else (edge.stable, edge.loop().growth_rate_per_s)
    out.values["linear"], out.notes["linear"] = _linear_words(stable, growth)
    if edge is not None:
        out.notes["linear"] += (f"; on the wall's edge, the {edge.deciding.replace('_', '-')} side's: free "
                                f"{edge.free.growth_rate_per_s:+.3g} /s, in contact {edge.in_contact.growth_rate_per_s:+.3g} /s")
    if wanted.gain_margin_db is not None or wanted.phase_margin_deg is not None:
        margins = sampled.pid_margins(scen)
        out.values["gain_margin_db"] = _finite(margins.gain_margin_db)
        out.values["phase_margin_deg"] = _finite(margins.phase_margin_deg)
    boundary = getattr(wanted, "stability_boundary", None)
    if boundary is not None:
        from jtfsim.linear.analysis import DEFAULT_RANGE  # python-control with it: only when asked

        lo, hi = DEFAULT_RANGE
        found = sampled.critical_load_inertias(scen, compiled.torque_filter, lo, hi, n=BOUNDARY_GRID_POINTS)
        out.values["stability_boundary.load_inertia"] = found[0].load_inertia if found else None
        out.notes["stability_boundary.load_inertia"] = (
            f"becomes {found[0].becomes} there" if found else f"no transition in [{lo:g}, {hi:g}] kg m^2"
        )
    if wanted.design is not None:
        out.values["design.gamma"] = None if compiled.design is None else float(compiled.design.gamma)
    return out


def measure_arm(compiled, result: RunResult, subjects: list[tuple[str, JointExpect]]) -> dict[str, Measured]:
    """An arm's values: the whole run's ("") and each joint's ("joint_1", "joint_2") that is asked for."""
    from jtfsim.linear import arm_analysis
    from jtfsim.linear import mechanism as linear_arm

    configuration = linear_arm.start_angles(compiled.scenario)
    loop = linear_arm.closed_loop(compiled, configuration)
    linear = _linear_words(loop.stable, loop.growth_rate_per_s)
    out = {}
    sampled_loop = None
    for name, wanted in subjects:
        m = Measured()
        m.values["linear"], m.notes["linear"] = linear
        if not name:
            _from_metrics(result.metrics, m)
            out[name] = m
            continue
        j = int(name.removeprefix("joint_"))
        _from_metrics(result.joint_metrics[j - 1], m)
        if wanted.gain_margin_db is not None or wanted.phase_margin_deg is not None:
            sampled_loop = sampled_loop or linear_arm.sampled_loop(compiled, configuration)
            margins = arm_analysis.joint_margins(sampled_loop, j)
            m.values["gain_margin_db"] = _finite(margins["gain_margin_db"])
            m.values["phase_margin_deg"] = _finite(margins["phase_margin_deg"])
        if wanted.design is not None:
            design = compiled.joints[j - 1].design
            m.values["design.gamma"] = None if design is None else float(design.gamma)
        out[name] = m
    return out
