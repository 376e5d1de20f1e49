"""`jtfsim experiment interaction`: the joint against a wall, for every inner loop (docs/contact.md).

Five laws on the link of ``contact_wall`` (no JTF, unity JTF, H-inf JTF, the disturbance
observer, the Kalman estimator): the loop in sustained contact linearised from MuJoCo
(`jtfsim.linear.contact`) and its stability boundaries in the wall's stiffness k_e over
`STIFFNESS_RANGE`; each boundary bracketed at +-5 % in simulation and, in the full mode, bisected
to a tenth of that (`contact_cases.refine`); a law without a boundary is run at `CHECK_POINTS`;
the wall's integration limit (omega h < 2) against its closed form; and an impact (the link
driven into the wall at `IMPACT_SPEED_RAD_S`: peak torque, rebound, settling). The claims are
in `interaction_claims`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from jtfsim import assembly
from jtfsim.experiments import bisection, contact_cases, interaction_zwidth
from jtfsim.experiments.cases import QUICK, Case, load_case
from jtfsim.experiments.interaction_claims import interaction_claims
from jtfsim.experiments.interaction_comparison import comparison
from jtfsim.experiments.interaction_zwidth_claims import z_width_claims
from jtfsim.experiments.section import Context, Section
from jtfsim.linear.contact import contact_loop, stiffness_boundaries, with_stiffness
from jtfsim.plant.environment import added_inertia
from jtfsim.registry import EXPERIMENTS
from jtfsim.scenario import Scenario
from jtfsim.sim import lockstep, single

LAWS = ("none", "unity", "hinf", "dob", "kalman")
LAW_VALUES = {
    "none": {"controller.torque_feedback": "none"},
    "unity": {"controller.torque_feedback": "unity"},
    "hinf": {"controller.torque_feedback": {"hinf": {}}},
    "dob": {"controller.law": "pid_dob"},
    "kalman": {"controller.law": "pid_kalman"},
}
STIFFNESS_RANGE = (1e2, 1e8)  # N m/rad; below the integration limit of the 0.1 ms step (2.8e8)
GRID = 49  # log points over the range (8 per decade)
AGREEMENT = 0.05  # the simulated boundary within 5 % of the linear one
RESOLUTION = AGREEMENT / 10  # the full mode bisects to a tenth of it
QUICK_RESOLUTION = 0.12  # the quick mode runs the +-5 % bracket's ends only
PROBE_S = 3.0
CHECK_POINTS = (1e3, 1e5, 1e7)  # a law without a boundary: the simulation must agree at these
LIMIT_RANGE = (1e7, 1e9)  # where the integration limit is sought
IMPACT_STIFFNESS = 2.0e4  # inside every law's stable range
IMPACT_SPEED_RAD_S = 0.5
IMPACT_APPROACH_RAD = 0.05
IMPACT_HOLD_NM = 20.0
IMPACT_S = 1.5
SETTLE_BAND = 0.05  # settled: the wall torque within 5 % of its hold for the rest of the run


def _said(stable: bool | None) -> str:
    return "undetermined" if stable is None else "stable" if stable else "unstable"


def law_scenario(law: str, overrides: dict | None) -> Scenario:
    return load_case("contact_wall", PROBE_S, overrides, name=f"contact-{law}", **LAW_VALUES[law])


def _curve(compiled, grid: np.ndarray) -> list[float]:
    return [contact_loop(with_stiffness(compiled, k)).growth_rate_per_s for k in grid]


def impact_measures(t: np.ndarray, wall_torque: np.ndarray, link_angle: np.ndarray, wall_at: float) -> dict[str, Any]:
    """Peak wall torque, rebound (the largest gap after first contact, and contacts made), settling time."""
    touching = wall_torque > 0
    if not touching.any():
        return {"touched": False}
    first = int(np.argmax(touching))
    after = slice(first, None)
    gap = np.maximum(wall_at - link_angle[after], 0.0)
    starts = int(np.sum(touching[first + 1 :] & ~touching[first:-1])) + 1
    hold = float(np.mean(wall_torque[-max(1, len(t) // 10) :]))
    outside = np.flatnonzero(np.abs(wall_torque[after] - hold) > SETTLE_BAND * abs(hold))
    settle = float(t[first + outside[-1] + 1] - t[first]) if outside.size and first + outside[-1] + 1 < len(t) else (
        0.0 if not outside.size else None)
    return {
        "touched": True,
        "contact_time_s": float(t[first]),
        "peak_torque_nm": float(wall_torque.max()),
        "hold_torque_nm": hold,
        "rebound_rad": float(gap.max()),
        "contacts": starts,
        "settling_s": settle,
    }


def run_impact(scen: Scenario) -> tuple[Case, dict[str, Any]]:
    """The driven run on the serial engine, the wall's torque read from MuJoCo at every tick."""
    compiled = assembly.assemble(scen)
    torque: list[float] = []

    def observe(k, m, d) -> None:
        torque.append(float(d.efc_force[: d.nefc].sum()))  # the wall's row is the model's only constraint

    result = single.run(compiled, observe)
    ts = result.timeseries
    n = len(ts["t"])
    measures = impact_measures(ts["t"], np.array(torque[:n]), ts["theta_link"], scen.environment.position_rad)
    measures["verdict"] = result.metrics.verdict
    return Case(scen, compiled.torque_filter, result), {**measures, "wall_torque": torque[:n]}


@EXPERIMENTS.add("interaction")
class InteractionExperiment:
    """Contact stability against k_e (linear and simulated) and an impact, for every inner loop."""

    name = "interaction"
    steps = ("loops in contact (linear)", "boundaries in simulation", "impact", "comparison metrics", "Z-width maps (linear)")
    scenario_files = ("contact_wall",)

    def run(self, context: Context) -> Section:
        quick = context.durations == QUICK
        laws = {law: law_scenario(law, context.overrides) for law in LAWS}
        compiled = {law: assembly.assemble(s) for law, s in laws.items()}
        grid = np.geomspace(*STIFFNESS_RANGE, GRID)
        curves = {law: _curve(c, grid) for law, c in compiled.items()}
        found = {law: stiffness_boundaries(c, *STIFFNESS_RANGE, GRID) for law, c in compiled.items()}
        limit = stiffness_boundaries(compiled["unity"], *LIMIT_RANGE, 5)
        impedance = interaction_zwidth.impedance_law_scenario(laws["none"])
        found["impedance"] = stiffness_boundaries(assembly.assemble(impedance), *STIFFNESS_RANGE, GRID)
        context.done(self.steps[0])
        bases = {**laws, "impedance": impedance}
        searches = [
            bisection.Bracket(law, bases[law], t.stiffness, t.becomes, t.dominant_frequency_hz,
                              (1 - AGREEMENT) * t.stiffness, (1 + AGREEMENT) * t.stiffness)
            for law in (*LAWS, "impedance") for t in found[law]
        ]
        contact_cases.refine(searches, QUICK_RESOLUTION if quick else RESOLUTION, PROBE_S)
        free = [law for law in LAWS if not found[law]]
        checks = [(law, k) for law in free for k in CHECK_POINTS]
        probes = [assembly.assemble(contact_cases.pressed(laws[law], k, PROBE_S)) for law, k in checks]
        checked = lockstep.run_batch(probes, keep_timeseries=False)
        context.done(self.steps[1])
        cases, impacts = {}, {}
        for law in LAWS:
            scen = contact_cases.driven(laws[law], IMPACT_STIFFNESS, IMPACT_SPEED_RAD_S, IMPACT_APPROACH_RAD,
                                        IMPACT_HOLD_NM, IMPACT_S).with_values({"name": f"impact-{law}"})
            cases[law], impacts[law] = run_impact(scen)
        context.done(self.steps[2])
        everywhere = {law: not found[law] and max(curves[law]) < 0 for law in LAWS}
        compared = comparison(laws, everywhere)
        context.done(self.steps[3])
        maps = interaction_zwidth.z_width_maps(laws)
        context.done(self.steps[4])
        base = laws["none"]
        h, link = base.simulation.timestep_s, base.plant.link.inertia
        summary = {
            "interaction": {
                "stiffness_range": list(STIFFNESS_RANGE),
                "agreement": AGREEMENT,
                "resolution": QUICK_RESOLUTION if quick else RESOLUTION,
                "probe_s": PROBE_S,
                "grid": grid.tolist(),
                "growth_per_s": curves,
                "boundaries": {law: [s.to_json(verdicts=True) for s in searches if s.law == law] for law in LAWS},
                "checks": {law: [[k, _said(contact_cases.growth_verdict(getattr(r, "metrics", None)))]
                                 for (other, k), r in zip(checks, checked, strict=True) if other == law]
                           for law in free},
                "check_run_verdicts": {law: [[k, getattr(getattr(r, "metrics", None), "verdict", "failed")]
                                             for (other, k), r in zip(checks, checked, strict=True) if other == law]
                                       for law in free},
                "integration_limit": {
                    "linear": limit[0].stiffness if limit else None,
                    "closed_form": 4 * (link + added_inertia(link)) / h**2 - base.plant.sensor.stiffness,
                    "timestep_s": h,
                },
                "impact": {
                    "stiffness": IMPACT_STIFFNESS, "speed_rad_s": IMPACT_SPEED_RAD_S,
                    "passive_peak_nm": IMPACT_SPEED_RAD_S * math.sqrt(IMPACT_STIFFNESS * (link + base.plant.rotor.inertia)),
                    "hold_nm": IMPACT_HOLD_NM, "settle_band": SETTLE_BAND,
                    "laws": {law: {k: v for k, v in m.items() if k != "wall_torque"} for law, m in impacts.items()},
                },
                "comparison": compared,
                "impedance_law": {"values": interaction_zwidth.IMPEDANCE_LAW,
                                  "boundaries": [s.to_json(verdicts=True) for s in searches if s.law == "impedance"]},
                "z_width": maps,
            }
        }
        extra = {"impacts": impacts}
        return Section(self.name, cases, summary, interaction_claims(summary) + z_width_claims(summary), extra)

    def report_lines(self, summary: dict[str, Any]) -> list[str]:
        from jtfsim.experiments.interaction_report import report_lines
        from jtfsim.experiments.interaction_zwidth_claims import z_width_report_lines

        return report_lines(summary) + z_width_report_lines(summary)

    def figures(self, section: Section, sections: dict[str, Section]) -> dict:
        from jtfsim.plots import interaction as plots

        s = section.summary["interaction"]
        runs = {law: (section.cases[law].result.timeseries["t"], section.extra["impacts"][law]["wall_torque"])
                for law in LAWS}
        return {"contact_growth": plots.contact_growth(s["grid"], s["growth_per_s"], s["boundaries"]),
                "contact_impact": plots.impact(runs)}
