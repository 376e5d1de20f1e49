"""Experiment 1 (§5.1, Figs. 3, 5, 6): the ramp with a random torque disturbance, and the actuator.

A ramp reference with a random torque disturbance on a light dynamometer load, Q = none /
unity / H-inf (disturbance design). From the logs: tracking errors, S_t = theta / tau_s (Welch
H1 with coherence) against the linear model, and the actuator H = tau_d / u with a
first-order-plus-delay fit (the paper's identification), which the Lambda identification uses.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from jtfsim.errors import JtfsimError
from jtfsim.estimation import spectral
from jtfsim.experiments import bands, claims
from jtfsim.experiments.cases import (
    COHERENCE_MIN,
    Case,
    finite,
    load_case,
    model_grid,
    run_case,
    run_designed,
    yes,
)
from jtfsim.experiments.identified_design import design_values, identified_joint
from jtfsim.experiments.section import Context, Section
from jtfsim.plant import actuator, transfer
from jtfsim.plant.discrete import delivered_torque_response
from jtfsim.plant.parameters import joint_parameters
from jtfsim.registry import EXPERIMENTS
from jtfsim.scenario import Scenario

CASES = ("none", "unity", "hinf")
IMPROVEMENT_BANDS_HZ = {
    "1-5": claims.LOW_BAND_HZ,
    "5-30": claims.ATTENUATION_BAND_HZ,
    "30-60": claims.HIGH_BAND_HZ,
}
AGREEMENT_DB = 2.0
# tau_d is rebuilt from the encoder by second differences: the rebuild is within about 1 %
# below 60 Hz and degrades towards the locked-link resonance (~160 Hz), where J theta'' and
# tau_s nearly cancel (measured: fits over 1-100 Hz come out T +3.5 to +5 %)
ACTUATOR_FIT_BAND_HZ = (1.0, 60.0)
ROTOR_ROUNDS = 6  # J, b and the actuator fit alternate: J settles to 1e-5 by the fourth round (measured)
# the identification run's sensors: a 20-bit encoder and 0.05 N m RMS torque-sensor noise
# (about 0.03 % of a 150 N m range), both assumed; seeded like every run
IDENTIFICATION_SENSORS = {
    "controller.encoder_resolution_rad": 2 * np.pi / 2**20,
    "controller.sensor_noise_rms": 0.05,
}
# excitation: the ramp plus a small band-limited reference noise, no torque disturbance (a
# disturbance drives theta and tau_s through the link, and the rebuild's residual with them)
IDENTIFICATION_REFERENCE = {
    "type": "sum",
    "terms": [{"type": "ramp", "rate": 1.0}, {"type": "noise", "rms": 0.002, "bandwidth_hz": 200.0}],
}


def ramp_case(case: str, durations, overrides: dict | None = None, values: dict | None = None) -> Case:
    """One ramp case with S_t estimated from its log and modelled; `values` set in its scenario (an
    H-inf design's nominal joint, `jtfsim.experiments.identified_design.design_values`)."""
    return estimated_case(load_case(f"ramp_disturbance_{case}", durations.ramp_s, overrides, **(values or {})))


def estimated_case(scen: Scenario) -> Case:
    """`scen` run, with S_t estimated from its log and modelled."""
    c = run_case(scen)
    ts = c.result.timeseries
    # S_t = theta / tau_s (eq. 8); the ramp part is removed with the reference
    est = _estimate(c, ts["tau_s"], ts["theta"] - ts["reference"])
    c.estimates["st"] = est
    c.models["st"] = transfer.sensitivities(scen, est.frequency_hz, c.q).torque
    return c


def _estimate(case: Case, x: np.ndarray, y: np.ndarray) -> spectral.FrequencyResponseEstimate:
    """y/x from one run's log, as soon as it has run; a run too short for it (one that ended early,
    or overrides that shorten it) is refused naming the run and where it ended."""
    try:
        return spectral.estimate_frequency_response(x, y, case.scenario.controller.rate_hz)
    except JtfsimError as err:
        m = case.result.metrics
        raise JtfsimError(
            f"run {case.scenario.name}: {m.verdict}"
            + (f" ({m.divergence})" if m.divergence else "")
            + f", ended at {m.final_time_s:g} s of {case.scenario.duration_s:g} s; its spectral estimate "
            f"cannot be made: {err}"
        ) from None


def true_actuator_response(scen: Scenario, frequency_hz) -> np.ndarray:
    """The simulated hardware's u_k -> delivered torque at t_k: exact for a command held over each tick
    (with `actuator.unmodelled`, through its current loop too)."""
    act, dt = scen.actuator, scen.control_period_s
    if act.unmodelled is not None:
        return delivered_torque_response(joint_parameters(scen), frequency_hz)
    return actuator.sampled_response(frequency_hz, 1.0, act.time_constant_s, act.delay_s, dt)


def identification_case(durations, overrides: dict | None = None) -> Case:
    """The actuator identification run: the no-JTF ramp joint with sensor noise and a quantised encoder."""
    scen = load_case(
        "ramp_disturbance_none",
        durations.ramp_s,
        overrides,
        name="actuator-identification",
        reference=IDENTIFICATION_REFERENCE,
        disturbance={"type": "none"},
        **IDENTIFICATION_SENSORS,
    )
    return run_case(scen)


def encoder_derivatives(case: Case) -> tuple[np.ndarray, np.ndarray]:
    """theta'' and theta' of the encoder's (quantised) angle: central differences at the ticks."""
    ts, scen = case.result.timeseries, case.scenario
    quantum, dt = scen.controller.encoder_resolution_rad, scen.control_period_s
    theta = quantum * np.round(ts["theta"] / quantum) if quantum > 0 else ts["theta"]
    acc, vel = np.empty_like(theta), np.empty_like(theta)
    acc[1:-1] = (theta[2:] - 2 * theta[1:-1] + theta[:-2]) / dt**2
    vel[1:-1] = (theta[2:] - theta[:-2]) / (2 * dt)
    acc[[0, -1]], vel[[0, -1]] = acc[[1, -2]], vel[[1, -2]]
    return acc, vel


def rebuilt_motor_torque(case: Case, inertia: float, damping: float) -> np.ndarray:
    """tau_d from what the hardware measures: J theta'' + b theta' + tau_s (the rotor equation),
    with the rotor's J and b as identified (`identify_actuator`); tau_s the sampled, noisy sensor."""
    acc, vel = encoder_derivatives(case)
    return inertia * acc + damping * vel + case.result.timeseries["tau_s_measured"]


def identify_actuator(case: Case) -> spectral.FirstOrderDelayFit:
    """H = tau_d / u from measurable signals (u, encoder, sensor) and its first-order-plus-delay fit (Fig. 3).

    The rotor's J and b are identified from the same logs, not taken from the simulated hardware:
    the rebuilt tau_d / u is linear in them (J A + b B + C, A, B, C the estimates from u to
    theta'', theta', tau_s), so rounds alternate a linear least-squares fit of J, b to the
    current actuator model with the actuator's fit to the rebuilt tau_d. The actuator's gain is
    taken as 1 in the J, b step (a calibrated torque constant: J and the gain trade otherwise);
    the first round assumes H = 1. `case.models["rotor"]` holds the identified J, b.
    """
    u, rate = case.result.timeseries["u"], case.scenario.controller.rate_hz
    acc, vel = encoder_derivatives(case)
    tau_s = case.result.timeseries["tau_s_measured"]
    parts = [_estimate(case, u, y) for y in (acc, vel, tau_s)]
    f = parts[0].frequency_hz
    band = (f >= ACTUATOR_FIT_BAND_HZ[0]) & (f <= ACTUATOR_FIT_BAND_HZ[1])
    model = np.ones(f.shape, complex)
    for _ in range(ROTOR_ROUNDS):
        a, b, c = (p.response[band] for p in parts)
        rhs = model[band] - c
        lhs = np.stack([a, b], axis=1)
        inertia, damping = np.linalg.lstsq(
            np.vstack([lhs.real, lhs.imag]), np.concatenate([rhs.real, rhs.imag]), rcond=None
        )[0]
        est = _estimate(case, u, inertia * acc + damping * vel + tau_s)
        fit = spectral.fit_first_order_delay(est, *ACTUATOR_FIT_BAND_HZ, coherence_min=COHERENCE_MIN, zoh_dt=1 / rate)
        model = actuator.sampled_response(f, 1.0, fit.time_constant_s, fit.delay_s, 1 / rate)
    case.estimates["actuator"] = est
    case.models["actuator"] = true_actuator_response(case.scenario, est.frequency_hz)
    case.models["rotor"] = np.array([inertia, damping])
    return fit


@EXPERIMENTS.add("ramp", paper=1)
class RampExperiment:
    """The ramp-disturbance runs, S_t against the model, and the actuator identification."""

    name = "ramp"
    steps = ("ramp, no JTF", "ramp, unity", "ramp, H-inf")
    scenario_files = ("ramp_disturbance_",)
    files_note = ("Per-case S_t estimates: `st_none.csv`, `st_unity.csv`, `st_hinf.csv`",)

    def run(self, context: Context) -> Section:
        durations, overrides = context.durations, context.overrides
        identification = identification_case(durations, overrides)
        fit = identify_actuator(identification)
        ramp = {"none": ramp_case("none", durations, overrides)}
        context.done(self.steps[0])
        ramp["unity"] = ramp_case("unity", durations, overrides)
        context.done(self.steps[1])
        # designed from the identified actuator and rotor if asked (jtfsim.experiments.identified_design)
        joint = identified_joint(fit, identification.models["rotor"]) if context.design_from_identified else None
        hinf = load_case("ramp_disturbance_hinf", durations.ramp_s, overrides, **design_values(joint))
        # a design refused for this case fails its claims (and says why); the reproduction goes on
        ran, refused = run_designed({"hinf": hinf}, estimated_case)
        ramp.update(ran)
        context.done(self.steps[2])
        summary = {
            "ramp": _ramp_summary(ramp, refused),
            "actuator_identification": _actuator_summary(identification, fit),
        }
        extra = {"actuator_fit": fit, "identification": identification}
        return Section(self.name, {**ramp, "identification": identification}, summary, claims.ramp_claims(summary), extra)

    def report_lines(self, summary: dict[str, Any]) -> list[str]:
        ramp, act = summary["ramp"], summary["actuator_identification"]
        lines = [
            f"## Model against estimate: S_t (where coherence > {ramp['coherence_min']:g})",
            "",
            f"| case | max abs difference | bins compared | within {ramp['agreement_db']:g} dB |",
            "|---|---|---|---|",
        ]
        for case, a in ramp["st_model_agreement"].items():
            diff = "n/a" if a["max_abs_difference_db"] is None else f"{a['max_abs_difference_db']:.2f} dB"
            lines.append(f"| {case} | {diff} | {a['bins_compared']} | {yes(a['within_2db'])} |")
        return lines + [
            "",
            "## Actuator identification (Fig. 3)",
            "",
            f"Fit over {act['fit_band_hz'][0]:g}–{act['fit_band_hz'][1]:g} Hz: τ_a = {1e3 * act['time_constant_s']:.4f} ms"
            f" (simulated hardware {1e3 * act['true_time_constant_s']:.4f} ms), T = {1e3 * act['delay_s']:.4f} ms"
            f" (hardware {1e3 * act['true_delay_s']:.4f} ms), gain {act['gain']:.4f}.",
        ]

    def figures(self, section: Section, sections: dict[str, Section]) -> dict:
        from jtfsim.plots import reproduction as plots

        ramp = {case: section.cases[case] for case in CASES if case in section.cases}
        none, identified = ramp["none"], section.extra["identification"]
        grid = model_grid(none.scenario)  # models on their own log grid: smooth below the estimates' first bins
        st_models = st_model_curves(ramp, grid)
        return {
            "fig3_identification": plots.fig3_identification(
                none.estimates["st"],
                st_models["none"],
                identified.estimates["actuator"],
                (grid, true_actuator_response(identified.scenario, grid)),
                section.extra["actuator_fit"],
                COHERENCE_MIN,
            ),
            "fig5_ramp_errors": plots.fig5_ramp_errors(*fig5_runs(ramp, sections.get("hardware_like"))),
            "fig6_sensitivity": plots.fig6_sensitivity(
                {k: c.estimates["st"] for k, c in ramp.items()}, st_models, COHERENCE_MIN
            ),
        }


    def write_files(self, section: Section, directory) -> None:
        """The S_t estimate of each case: st_none.csv, st_unity.csv, st_hinf.csv."""
        for case in CASES:
            if case in section.cases:  # not a case whose design was refused
                section.cases[case].estimates["st"].write_csv(directory / f"st_{case}.csv")


def fig5_runs(ramp: dict[str, Case], hardware_like: Section | None) -> tuple[dict, dict, dict]:
    """Fig. 5's runs, why each that ended early ended, and the names of runs beyond the three cases:
    with --hardware-like also the robust design's run, the point of that mode."""
    cases = dict(ramp)
    labels = {}
    if hardware_like is not None and "robust" in hardware_like.cases:
        cases["robust"] = hardware_like.cases["robust"]
        labels["robust"] = "H$_\\infty$ JTF, robust design (bound from $\\Delta$)"
    runs = {k: c.result.timeseries for k, c in cases.items()}
    return runs, {k: c.result.metrics.divergence for k, c in cases.items()}, labels


def st_model_curves(ramp: dict[str, Case], grid: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The model of what the logs measure, S_t = theta/tau_s, per case (docs/model.md §1)."""
    return {k: (grid, transfer.sensitivities(c.scenario, grid, c.q).torque) for k, c in ramp.items()}


def diverged(ramp: dict[str, Case]) -> dict[str, float]:
    """Where each run that diverged ended [s]: its log holds no stationary response, so no
    attenuation, band or crossing is computed from it (the claims say so)."""
    return {case: c.result.metrics.final_time_s for case, c in ramp.items() if c.result.metrics.divergence}


def _band_mean_db(st, case: str, band, absent: dict) -> dict[str, Any]:
    """`bands.band_mean_db` of `case` against no JTF; none for a run that diverged or was not made
    (`absent`), or against one."""
    if case in absent or "none" in absent:
        return {"mean_db": None, "bins": 0}
    return bands.band_mean_db(st[case], st["none"], band)


def _below(st, case: str, other: str, absent: dict) -> dict[str, Any]:
    if {case, other} & set(absent):
        return {"resolved_hz": None, "bands_hz": [], "crossings_hz": [], "fraction_below": None, "worst_excess_db": None}
    return bands.below(st[case], st[other])


def _ramp_summary(ramp: dict[str, Case], refused: dict[str, str]) -> dict[str, Any]:
    """The ramp's numbers; a case in `refused` (its design refused: no run) has none."""
    st = {case: c.estimates["st"] for case, c in ramp.items()}
    ended = diverged(ramp)
    absent = {**ended, **refused}  # no stationary response to estimate from
    # improvement on no JTF, averaged over the bins where both estimates are coherent
    means = {
        name: {case: _band_mean_db(st, case, band, absent) for case in ("unity", "hinf")}
        for name, band in IMPROVEMENT_BANDS_HZ.items()
    }
    improvement = {name: {case: v["mean_db"] for case, v in row.items()} for name, row in means.items()}
    coherent_bins = {name: {case: v["bins"] for case, v in row.items()} for name, row in means.items()}
    agreement = {}
    for case in ramp:
        cmp = spectral.compare_magnitude_db(ramp[case].estimates["st"], ramp[case].models["st"], COHERENCE_MIN)
        agreement[case] = {
            "max_abs_difference_db": finite(cmp.max_abs_difference_db),
            "bins_compared": cmp.n_points,
            "within_2db": cmp.within(AGREEMENT_DB),
        }
    return {
        "rms_error_rad": {case: ramp[case].result.metrics.rms_error_rad if case in ramp else None for case in CASES},
        "improvement_db": improvement,
        "improvement_coherent_bins": coherent_bins,
        "improvement_bands_hz": {name: list(band) for name, band in IMPROVEMENT_BANDS_HZ.items()},
        # claim (a)'s band is the testbed's: its attenuation with the band's upper edge moved
        "hinf_improvement_by_upper_edge_db": {
            f"{edge:g}": _band_mean_db(st, "hinf", (claims.ATTENUATION_BAND_HZ[0], edge), absent)["mean_db"]
            for edge in claims.UPPER_EDGES_HZ
        },
        # the whole band the experiment resolves: where H-inf lies below no JTF and below unity
        "hinf_below_none": _below(st, "hinf", "none", absent),
        "hinf_below_unity": _below(st, "hinf", "unity", absent),
        "diverged_at_s": ended,
        "refused_designs": refused,
        "st_model_agreement": agreement,
        "coherence_min": COHERENCE_MIN,
        "agreement_db": AGREEMENT_DB,
    }


def _actuator_summary(case: Case, fit: spectral.FirstOrderDelayFit) -> dict[str, Any]:
    scen = case.scenario
    true_tau, true_delay = scen.actuator.time_constant_s, scen.actuator.delay_s
    return {
        "signals": "u, the encoder angle, the sampled sensor torque (tau_d = J theta'' + b theta' + tau_s, "
        "J and b identified from the same logs)",
        "rotor_inertia": float(case.models["rotor"][0]),
        "rotor_damping": float(case.models["rotor"][1]),
        "true_rotor_inertia": scen.plant.reflected_rotor_inertia,  # on the joint axis, as identified
        "true_rotor_damping": scen.plant.reflected_rotor_damping,
        "encoder_resolution_rad": scen.controller.encoder_resolution_rad,
        "sensor_noise_rms": scen.controller.sensor_noise_rms,
        "time_constant_s": fit.time_constant_s,
        "delay_s": fit.delay_s,
        "gain": fit.gain,
        "true_time_constant_s": true_tau,
        "true_delay_s": true_delay,
        "time_constant_error": fit.time_constant_s / true_tau - 1,
        "delay_error": fit.delay_s / true_delay - 1 if true_delay else float(fit.delay_s),
        "fit_band_hz": list(ACTUATOR_FIT_BAND_HZ),
    }
