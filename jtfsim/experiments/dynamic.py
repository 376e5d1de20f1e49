"""Experiment 2 (§5.2, Fig. 8): the 7.2 kg link under gravity at 0.7 and 1.9 kg m^2.

A sinusoidal reference with Q = none / unity / H-inf (load-decoupling design) at each load:
verdicts, growth rates and tracking errors.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from jtfsim.errors import JtfsimError
from jtfsim.experiments import claims
from jtfsim.experiments.cases import Case, load_case, run_designed
from jtfsim.experiments.identified_design import context_joint, design_values
from jtfsim.experiments.section import Context, Section
from jtfsim.linear import theorem1
from jtfsim.registry import EXPERIMENTS
from jtfsim.scenario import Scenario, SineRef
from jtfsim.sim.result import VERDICT_OF

CASES = ("none", "unity", "hinf")
LOADS = (0.7, 1.9)


def dynamic_cases(
    durations, overrides: dict | None = None, hinf_values: dict | None = None
) -> tuple[dict[tuple[float, str], Case], dict[str, str]]:
    """The 0.7 / 1.9 kg m^2 loads with each torque feedback; `hinf_values` set in the H-inf cases
    (the identified joint their design assumes, `jtfsim.experiments.identified_design`). Beside
    the cases, "load/case" -> why its H-inf design was refused, for the cases not run."""
    cases, refused = run_designed(
        {
            (load, case): load_case(
                f"dynamic_load_{load}_{case}", durations.dynamic_s, overrides, **(hinf_values if case == "hinf" else {})
            )
            for load in LOADS
            for case in CASES
        }
    )
    return cases, {f"{load}/{case}": why for (load, case), why in refused.items()}


def derivative_lag_rms(scen: Scenario) -> float:
    """RMS tracking error that the part of the derivative acting on the measurement alone causes on a sine.

    With setpoint weight c < 1 the command carries -kd (1 - c) theta' that the reference path
    lacks, which the P and I terms must cancel with an error of
    kd (1 - c) w A / |kp + ki/(j w)|: a floor no torque feedback removes (it does not come
    from the load). Steady state, sine amplitude A at w; 0 for c = 1.
    """
    ref, pid = scen.reference, scen.controller.pid
    w = 2 * np.pi * ref.frequency_hz
    weight = 1.0 - pid.setpoint_weight.d
    return float(pid.kd * weight * w * ref.amplitude / abs(pid.kp + pid.ki / (1j * w)) / np.sqrt(2))


def theorem1_lines(premise: dict[str, Any]) -> list[str]:
    """Theorem 1's premise ||Delta_G||_inf << 1 against the run's Q, and the sampled loop's margins."""
    if not premise:
        return []
    failing = sum(p["load_perturbation"]["peak"] >= 1 for p in premise.values())
    lines = [
        "",
        f"Theorem 1 (§3) assumes ‖Δ_G‖∞ = ‖Λχ‖∞ ≪ 1; {failing} of the {len(premise)} loops below have "
        "‖Λχ‖∞ ≥ 1, where the theorem says nothing. What decides stability is then the whole sampled loop's "
        "margin (broken at the position error; docs/model.md §3):",
        "",
        "| load / Q | max abs(Λχ) | at | phase margin | at | peak abs(S) |",
        "|---|---|---|---|---|---|",
    ]
    for key, p in premise.items():
        d, m = p["load_perturbation"], p["error_loop"]
        pm = "n/a" if m["phase_margin_deg"] is None else f"{m['phase_margin_deg']:+.1f}°"
        at = "n/a" if m["crossover_hz"] is None else f"{m['crossover_hz']:.1f} Hz"
        lines.append(
            f"| {key} | {d['peak']:.1f} ({d['decades']:.2f} decades above 1) | {d['frequency_hz']:.1f} Hz | {pm} | "
            f"{at} | {m['max_sensitivity_db']:.1f} dB at {m['max_sensitivity_hz']:.1f} Hz |"
        )
    return lines


def _designed_for(joint: dict[str, Any] | None) -> dict[str, Any] | None:
    """The identified joint the H-inf design assumed (None: the stand-in's own model)."""
    if joint is None:
        return None
    return {**joint["nominal_actuator"], **joint["nominal_plant"], "lambda_fit": joint.get("lambda_fit")}


@EXPERIMENTS.add("dynamic-load", paper=3)
class DynamicLoadExperiment:
    """Both loads under each torque feedback: does unity gain lose stability, does H-inf keep it?"""

    name = "dynamic_load"
    steps = ("dynamic loads",)
    scenario_files = ("dynamic_load_",)

    def check(self, overrides: dict) -> None:
        """The runs follow a sine (the derivative-lag floor and the claims are the sine's): refuse
        overrides that replace it, before any run."""
        ref = load_case(f"dynamic_load_{LOADS[0]}_{CASES[0]}", 1.0, overrides).reference
        if not isinstance(ref, SineRef):
            raise JtfsimError(
                f"--set reference: the {self.name} experiment follows a sine reference (Fig. 8; its claims "
                f"and derivative-lag floor are the sine's), found type {ref.type}; leave reference unset"
            )

    def run(self, context: Context) -> Section:
        joint = context_joint(context)  # --design-from-identified: the H-inf design knows only the identified joint
        # a design refused for a case fails the claims computed on it (and says why); the rest go on
        dynamic, refused = dynamic_cases(context.durations, context.overrides, design_values(joint))
        context.done(self.steps[0])
        verdicts = {
            f"{load}/{case}": {
                "stable": c.result.metrics.stable,
                "rms_error_rad": c.result.metrics.rms_error_rad,
                "growth_rate_per_s": c.result.metrics.growth_rate_per_s,
                "dominant_mode": c.result.metrics.to_json()["dominant_mode"],
                "final_time_s": c.result.metrics.final_time_s,
                "diverged": bool(c.result.metrics.divergence),
            }
            for (load, case), c in dynamic.items()
        }
        # Theorem 1 assumes ||Lambda chi||_inf << 1; what the sampled loop's margins are instead
        premise = {
            f"{load}/{case}": {
                "load_perturbation": theorem1.load_perturbation_peak(c.scenario, c.q),
                "error_loop": theorem1.error_loop_margins(c.scenario, c.q),
            }
            for (load, case), c in dynamic.items()
            if case != "none"
        }
        summary = {
            "dynamic_load": {
                "cases": verdicts,
                "theorem1": premise,
                "pid_derivative_lag_rms_rad": derivative_lag_rms(dynamic[(LOADS[0], "none")].scenario),
                "hinf_designed_for": _designed_for(joint),
            }
        }
        if refused:
            summary["dynamic_load"]["refused_designs"] = refused
        return Section(self.name, dynamic, summary, claims.dynamic_claims(summary))

    def report_lines(self, summary: dict[str, Any]) -> list[str]:
        dyn = summary["dynamic_load"]
        lines = [
            "## Dynamic load (Fig. 8)",
            "",
            "| load / Q | verdict | RMS error | growth rate | dominant mode | ran for |",
            "|---|---|---|---|---|---|",
        ]
        for key, c in dyn["cases"].items():
            growth = "n/a" if c["growth_rate_per_s"] is None else f"{c['growth_rate_per_s']:+.2f} /s"
            mode = c["dominant_mode"]
            shown = (
                "n/a" if mode is None else f"{mode['frequency_hz']:.1f} Hz, {mode['growth_rate_per_s']:+.2f} /s"
            )
            lines.append(
                f"| {key} | {VERDICT_OF[c['stable']]} | {1e3 * c['rms_error_rad']:.2f} mrad | {growth} | {shown} | "
                f"{c['final_time_s']:g} s |"
            )
        for key, why in dyn.get("refused_designs", {}).items():
            lines.append(f"| {key} | not run: the H∞ design was refused ({why}) | | | | |")
        joint = dyn.get("hinf_designed_for")
        if joint is not None:
            lam = joint.get("lambda_fit") or {}
            lines += [
                "",
                f"The H∞ design here knows only the identification: τ_a = {1e3 * joint['time_constant_s']:.4f} ms, "
                f"T = {1e3 * joint['delay_s']:.4f} ms, J_r = {joint['rotor_inertia']:.4g} kg m², b = {joint['rotor_damping']:.3g} N m s"
                + (
                    f", and from Λ k_s = {joint['sensor_stiffness']:.4g} N m/rad, c_s = {joint['sensor_damping']:.3g} N m s "
                    f"(RMS log-magnitude residual {lam['rms_log_residual']:.3g} over {lam['bins']} bins)"
                    if "sensor_stiffness" in joint
                    else ""
                )
                + "; each run is judged on the stand-in.",
            ]
        lines += theorem1_lines(dyn.get("theorem1", {}))
        lag = dyn["pid_derivative_lag_rms_rad"]
        if lag > 0:
            lines += [
                "",
                f"Part of the PID's derivative acts on the measurement only (setpoint weight c < 1), so on this "
                f"sine the loop lags by about {1e3 * lag:.1f} mrad RMS whatever the load and whatever Q "
                "(kd (1 − c) ω A / |kp + ki/(jω)|, steady state): a floor under every RMS error above that no "
                "torque feedback removes.",
            ]
        return lines

    def figures(self, section: Section, sections: dict[str, Section]) -> dict:
        from jtfsim.plots import reproduction as plots

        verdicts = {key: c.result.metrics.verdict for key, c in section.cases.items()}
        return {
            "fig8_dynamic_errors": plots.fig8_dynamic_errors(
                {k: c.result.timeseries for k, c in section.cases.items()}, verdicts
            )
        }
