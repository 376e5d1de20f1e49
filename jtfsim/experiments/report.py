"""Write a reproduction to disk: figures, report.md, summary.json, S_t CSVs, resolved scenarios."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from jtfsim import plots, results
from jtfsim.experiments.reproduce import CASES, COHERENCE_MIN, Reproduction, true_actuator_response
from jtfsim.hinf import frequency
from jtfsim.hinf.weights import uncertainty_weight
from jtfsim.plant import transfer
from jtfsim.plots import reproduction as reproduceplots
from jtfsim.scenario import Uncertainty
from jtfsim.sim.result import VERDICT_OF


def write(
    rep: Reproduction, directory: Path, figures: plots.FigureOptions | None = None, video: str | None = None
) -> None:
    """All files of a reproduction inside `directory` (`video`: a video file there to link)."""
    options = figures or plots.FigureOptions()
    made = _figures(rep)
    plots.save_all(made, directory, options)
    for case in CASES:
        rep.ramp[case].estimates["st"].write_csv(directory / f"st_{case}.csv")
    scenarios = directory / "scenarios"
    scenarios.mkdir()
    for c in _all_cases(rep):
        results.write_yaml(scenarios / f"{c.scenario.name}.yaml", c.scenario.to_dict())
    results.write_json(directory / "summary.json", rep.summary)
    (directory / "report.md").write_text(
        markdown(rep.summary, [f"{n}.{options.preferred}" for n in made], video)
    )


def _all_cases(rep: Reproduction):
    yield from rep.ramp.values()
    yield from rep.dynamic.values()
    yield from rep.identification.values()


def _figures(rep: Reproduction) -> dict:
    none = rep.ramp["none"]
    actuator = none.estimates["actuator"]
    nominal = none.models["actuator"]  # the true actuator, sampled as the log is
    verdicts = {key: c.result.metrics.verdict for key, c in rep.dynamic.items()}
    # the paper's Fig. 4 (left): a conservative first-order bound over the estimated modelling error
    bound = uncertainty_weight(Uncertainty())
    bound_f = np.logspace(0, np.log10(0.8 / (2 * none.scenario.control_period_s)), 200)
    bound_mag = np.abs(frequency.response(bound, bound_f))
    # models on their own log grid: smooth below the estimates' first bins
    grid = _model_grid(none.scenario)
    # the logs measure theta/tau_s; with the rotor equation's signs (docs/model.md §1) that is
    # -S_d chi: the same magnitude as S_t, the phase 180° away
    st_models = {
        k: (grid, -transfer.sensitivities(c.scenario, grid, c.q).torque) for k, c in rep.ramp.items()
    }
    return {
        "fig3_identification": reproduceplots.fig3_identification(
            none.estimates["st"],
            st_models["none"],
            actuator,
            (grid, true_actuator_response(none.scenario, grid)),
            rep.actuator_fit,
            COHERENCE_MIN,
        ),
        "fig4_uncertainty_lambda": reproduceplots.fig4_uncertainty_and_load(
            actuator,
            nominal,
            bound_f,
            bound_mag,
            COHERENCE_MIN,
            {
                load: (c.estimates["lambda"], (grid, transfer.load_response(c.scenario, grid)))
                for load, c in rep.identification.items()
            },
        ),
        "fig5_ramp_errors": reproduceplots.fig5_ramp_errors(
            {k: c.result.timeseries for k, c in rep.ramp.items()}
        ),
        "fig6_sensitivity": reproduceplots.fig6_sensitivity(
            {k: c.estimates["st"] for k, c in rep.ramp.items()}, st_models, COHERENCE_MIN
        ),
        "fig8_dynamic_errors": reproduceplots.fig8_dynamic_errors(
            {k: c.result.timeseries for k, c in rep.dynamic.items()}, verdicts
        ),
    }


def _model_grid(scen) -> np.ndarray:
    """Log frequency grid for model curves: 0.2 Hz to just below Nyquist."""
    return np.geomspace(0.2, 0.499 * scen.controller.rate_hz, 600)


def _yes(flag: bool) -> str:
    return "yes" if flag else "**no**"


def failed_claims(summary: dict) -> list[dict]:
    """The claims of a reproduction that do not hold."""
    return [c for c in summary["claims"] if not c["holds"]]


def markdown(summary: dict, figures: list[str], video: str | None = None) -> str:
    """The report text: every number from `summary`, each claim of the paper checked against it."""
    ramp, act, dyn = summary["ramp"], summary["actuator_identification"], summary["dynamic_load"]
    claims = summary["claims"]
    held = sum(c["holds"] for c in claims)
    overrides = summary.get("overrides") or {}
    lines = [
        "# jtfsim reproduction of Aghili, Buehler & Hollerbach (H∞ positive joint torque feedback)",
        "",
        f"Mode: {'quick' if summary['quick'] else 'full'}; H∞ disturbance filter designed from the "
        + ("identified" if summary["design_from_identified_actuator"] else "true")
        + " actuator"
        + (f"; overrides in every scenario: `{overrides}`" if overrides else "")
        + ". Every number below was computed by this run; a claim holds only if its criterion,"
        " evaluated on those numbers, is met.",
        "",
        f"## The paper's claims: {held} of {len(claims)} hold",
        "",
        "| | the paper says | where | this run | criterion | holds |",
        "|---|---|---|---|---|---|",
    ]
    for c in claims:
        lines.append(
            f"| ({c['id']}) | {c['paper']} | {c['where']} | {c['quantity']} | {c['criterion']} | {_yes(c['holds'])} |"
        )
    coherence = ramp["coherence_min"]
    lines += [
        "",
        f"## Model against estimate: S_t (where coherence > {coherence:g})",
        "",
        f"| case | max abs difference | bins compared | within {ramp['agreement_db']:g} dB |",
        "|---|---|---|---|",
    ]
    for case, a in ramp["st_model_agreement"].items():
        diff = "n/a" if a["max_abs_difference_db"] is None else f"{a['max_abs_difference_db']:.2f} dB"
        lines.append(f"| {case} | {diff} | {a['bins_compared']} | {_yes(a['within_2db'])} |")
    lines += [
        "",
        "## Actuator identification (Fig. 3)",
        "",
        f"Fit over {act['fit_band_hz'][0]:g}–{act['fit_band_hz'][1]:g} Hz: τ_a = {1e3 * act['time_constant_s']:.4f} ms"
        f" (simulated hardware {1e3 * act['true_time_constant_s']:.4f} ms), T = {1e3 * act['delay_s']:.4f} ms"
        f" (hardware {1e3 * act['true_delay_s']:.4f} ms), gain {act['gain']:.4f}.",
        "",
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
        verdict = VERDICT_OF[c["stable"]]
        lines.append(
            f"| {key} | {verdict} | {1e3 * c['rms_error_rad']:.2f} mrad | {growth} | {shown} | {c['final_time_s']:g} s |"
        )
    lag = dyn["pid_derivative_lag_rms_rad"]
    if lag > 0:
        lines += [
            "",
            f"Part of the PID's derivative acts on the measurement only (setpoint weight c < 1), so on this "
            f"sine the loop lags by about {1e3 * lag:.1f} mrad RMS whatever the load and whatever Q "
            "(kd (1 − c) ω A / |kp + ki/(jω)|, steady state): a floor under every RMS error above that no "
            "torque feedback removes.",
        ]
    band = summary["lambda_flat_band_hz"]
    lines += [
        "",
        "## Λ identification (Fig. 4, right)",
        "",
        "τ_d rebuilt from u through the identified actuator, as in the paper.",
        "",
        f"| load | max abs difference {band[0]:g}–{band[1]:g} Hz (coherence > {coherence:g}) | bins | "
        "resonance: estimate / model |",
        "|---|---|---|---|",
    ]
    for load, v in summary["lambda_identification"].items():
        diff = v["max_abs_difference_db_flat_band"]
        shown = "n/a" if diff is None else f"{diff:.2f} dB"
        lines.append(
            f"| {load} kg m² | {shown} | {v['bins_compared']} | "
            f"{v['resonance_hz']:.2f} / {v['model_resonance_hz']:.2f} Hz "
            f"({100 * v['resonance_relative_difference']:+.1f} %) |"
        )
    lines += [
        "",
        "An estimated resonance below the model's is a sampled-data effect of estimating from logs at the "
        "control rate, where τ_d is not constant between ticks.",
        "",
        "## Figures",
        "",
    ]
    lines += [f"![{name.rsplit('.', 1)[0]}]({name})" for name in figures]
    if video:
        lines += [
            "",
            f"Video: [{video}]({video}), the 1.9 kg m² dynamic-load runs side by side (none | unity | H∞), "
            "slowed down, tracking errors drawn magnified about the reference (both factors on the overlay).",
        ]
    lines += [
        "",
        "Per-case S_t estimates: `st_none.csv`, `st_unity.csv`, `st_hinf.csv`; the resolved scenario of "
        "every run: `scenarios/`.",
        "",
    ]
    return "\n".join(lines)
