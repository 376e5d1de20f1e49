"""Fig. 4: the actuator's modelling error, and |Lambda| = |tau_s / tau_n| identified per load.

From a no-JTF run per load with a small noise added to the reference; tau_d is rebuilt from u
through the actuator the ramp experiment identified (as the paper does: tau_d is not measured).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import signal

from jtfsim.experiments import spectral
from jtfsim.experiments.cases import COHERENCE_MIN, Case, finite, load_case, model_grid, run_case
from jtfsim.experiments.dynamic import LOADS
from jtfsim.experiments.ramp import true_actuator_response
from jtfsim.experiments.section import Context, Section
from jtfsim.plant import actuator, transfer

LAMBDA_FLAT_BAND_HZ = (5.0, 30.0)  # between the gravity pendulum mode and the sensor resonance


def identify_load(durations, fit: spectral.FirstOrderDelayFit, overrides: dict | None = None) -> dict[float, Case]:
    """|Lambda| per load from a no-JTF run with noise on the reference (Fig. 4)."""
    cases = {}
    for load in LOADS:
        scen = load_case(
            f"dynamic_load_{load}_none",
            durations.identification_s,
            overrides,
            name=f"lambda-identification-{load}",
            reference={
                "type": "sum",
                "terms": [
                    {"type": "sine", "amplitude": 0.3, "frequency_hz": 0.5, "fade_in_s": 1.0},
                    {"type": "noise", "rms": 0.002, "bandwidth_hz": 200.0},
                ],
            },
        )
        c = run_case(scen)
        ts = c.result.timeseries
        rate = scen.controller.rate_hz
        # the paper cannot measure tau_d: it is rebuilt from u through the identified actuator
        b, a = actuator.sampled_filter(fit.gain, fit.time_constant_s, fit.delay_s, 1 / rate)
        tau_d = signal.lfilter(b, a, ts["u"])
        # longer segments than for S_t: the sensor resonance is sharp (c_s small)
        est = spectral.estimate_frequency_response(
            tau_d - ts["tau_s"], ts["tau_s"], rate, segment_s=durations.identification_s / 5
        )
        c.estimates["lambda"] = est
        c.models["lambda"] = transfer.load_response(scen, est.frequency_hz)
        cases[load] = c
    return cases


class LoadIdentificationExperiment:
    """Lambda per load, from logs and the identified actuator (needs the ramp experiment's fit)."""

    name = "lambda_identification"
    steps = ("Lambda identification",)

    def run(self, context: Context) -> Section:
        fit = context.sections["ramp"].extra["actuator_fit"]
        loads = identify_load(context.durations, fit, context.overrides)
        context.done(self.steps[0])
        lam = {}
        for load, c in loads.items():
            est, model = c.estimates["lambda"], c.models["lambda"]
            cmp = spectral.compare_magnitude_db(est, model, COHERENCE_MIN, *LAMBDA_FLAT_BAND_HZ)
            f = est.frequency_hz
            entry = {
                "max_abs_difference_db_flat_band": finite(cmp.max_abs_difference_db),
                "bins_compared": cmp.n_points,
                "resonance_hz": float(f[np.argmax(np.abs(est.response))]),
                "model_resonance_hz": float(f[np.argmax(np.abs(model))]),
            }
            entry["resonance_relative_difference"] = entry["resonance_hz"] / entry["model_resonance_hz"] - 1
            lam[str(load)] = entry
        summary = {"lambda_identification": lam, "lambda_flat_band_hz": list(LAMBDA_FLAT_BAND_HZ)}
        return Section(self.name, loads, summary, [])

    def report_lines(self, summary: dict[str, Any]) -> list[str]:
        band, coherence = summary["lambda_flat_band_hz"], COHERENCE_MIN
        lines = [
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
        return lines + [
            "",
            "An estimated resonance below the model's is a sampled-data effect of estimating from logs at the "
            "control rate, where τ_d is not constant between ticks.",
        ]

    def figures(self, section: Section, sections: dict[str, Section]) -> dict:
        from jtfsim.experiments.hardware_like import rebuilt_actuator_model
        from jtfsim.hinf import frequency
        from jtfsim.hinf.weights import uncertainty_weight
        from jtfsim.plots import reproduction as plots
        from jtfsim.scenario import Uncertainty

        none = sections["ramp"].extra["identification"]
        bound_f = np.logspace(0, np.log10(0.8 / (2 * none.scenario.control_period_s)), 200)
        grid = model_grid(none.scenario)
        hardware = sections.get("hardware_like")
        if hardware is None:
            # a conservative first-order bound over the estimated error of the true actuator's model
            nominal, bound, true_delta, seen = none.models["actuator"], Uncertainty(), None, None
        else:  # the paper's §4: the identified nominal actuator's error, and the bound fitted to it
            fit = hardware.extra["fit"]
            nominal, bound = fit.sampled_response(none.estimates["actuator"].frequency_hz), hardware.extra["bound"]
            true_delta = (grid, true_actuator_response(none.scenario, grid) / fit.sampled_response(grid) - 1)
            seen = rebuilt_actuator_model(none.scenario, grid) / fit.sampled_response(grid) - 1
        return {
            "fig4_uncertainty_lambda": plots.fig4_uncertainty_and_load(
                none.estimates["actuator"],
                nominal,
                bound_f,
                np.abs(frequency.response(uncertainty_weight(bound), bound_f)),
                COHERENCE_MIN,
                {
                    load: (c.estimates["lambda"], (grid, transfer.load_response(c.scenario, grid)))
                    for load, c in section.cases.items()
                },
                true_delta,
                None if seen is None else (grid, seen),
            )
        }
