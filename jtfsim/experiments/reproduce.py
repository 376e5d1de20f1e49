"""The paper's experiments (§5) in simulation: runs, spectral estimates and headline numbers.

Experiment 1 (§5.1, Figs. 3, 5, 6): ramp with random torque disturbance on a light
dynamometer load, Q = none / unity / H-inf (disturbance design). From the logs: tracking
errors, S_t = theta / tau_s (Welch H1 with coherence) against the linear model, and the
actuator H = tau_d / u with a first-order-plus-delay fit (the paper's identification).

Experiment 2 (§5.2, Figs. 4, 8): 7.2 kg link under gravity at 0.7 and 1.9 kg m^2,
sinusoidal reference, Q = none / unity / H-inf (load-decoupling design). Verdicts and
errors, and |Lambda| = |tau_s / tau_n| estimated from a run with a small noise added to
the reference, tau_d reconstructed from u through the identified actuator (as the paper does).

Every number in the summary is computed here from the simulation; the paper's claims sit
beside them for comparison only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from jtfsim import resources, scenario, setup
from jtfsim.controller import DiscreteFilter
from jtfsim.experiments import claims, spectral
from jtfsim.plant import actuator, transfer
from jtfsim.scenario import Scenario
from jtfsim.sim import single
from jtfsim.sim.result import RunResult

CASES = ("none", "unity", "hinf")
LOADS = (0.7, 1.9)
IMPROVEMENT_BANDS_HZ = {
    "1-5": claims.LOW_BAND_HZ,
    "5-30": claims.ATTENUATION_BAND_HZ,
    "30-60": claims.HIGH_BAND_HZ,
}
COHERENCE_MIN = 0.9
AGREEMENT_DB = 2.0
ACTUATOR_FIT_BAND_HZ = (1.0, 300.0)
LAMBDA_FLAT_BAND_HZ = (5.0, 30.0)  # between the gravity pendulum mode and the sensor resonance


@dataclass
class Durations:
    ramp_s: float
    dynamic_s: float
    identification_s: float


FULL = Durations(ramp_s=20.0, dynamic_s=6.0, identification_s=20.0)
QUICK = Durations(ramp_s=6.0, dynamic_s=6.0, identification_s=6.0)  # dynamic runs are cheap


@dataclass
class Case:
    """One simulated case with what was estimated from it."""

    scenario: Scenario
    q: DiscreteFilter
    result: RunResult
    estimates: dict[str, spectral.FrequencyResponseEstimate] = field(default_factory=dict)
    models: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class Reproduction:
    ramp: dict[str, Case]
    dynamic: dict[tuple[float, str], Case]
    identification: dict[float, Case]
    actuator_fit: spectral.FirstOrderDelayFit
    summary: dict


def load_case(stem: str, duration_s: float, overrides: dict | None = None, **values) -> Scenario:
    """A shipped scenario file with its duration, the reproduction's overrides and `values` set (dotted keys)."""
    data = scenario.read_yaml(resources.scenario_file(stem))
    return scenario.with_values(data, {"duration_s": duration_s, **(overrides or {}), **values})


def _run(scen: Scenario) -> Case:
    compiled = setup.compile(scen)
    return Case(scen, compiled.torque_filter, single.run(compiled))


def _band_mean(estimate_db: np.ndarray, f: np.ndarray, band: tuple[float, float]) -> float:
    mask = (f >= band[0]) & (f <= band[1])
    return float(np.mean(estimate_db[mask]))


def ramp_case(
    case: str, durations: Durations, overrides: dict | None = None, nominal_actuator: dict | None = None
) -> Case:
    """One ramp case with S_t estimated from its log and modelled; an H-inf Q is designed for
    `nominal_actuator` ({time_constant_s, delay_s}) if given, else for the true actuator."""
    values = (
        {"controller.torque_feedback.hinf.nominal_actuator": nominal_actuator} if nominal_actuator else {}
    )
    scen = load_case(f"ramp_disturbance_{case}", durations.ramp_s, overrides, **values)
    c = _run(scen)
    ts = c.result.timeseries
    # S_t = theta / tau_s (eq. 8); the ramp part is removed with the reference
    est = spectral.estimate_frequency_response(
        ts["tau_s"], ts["theta"] - ts["reference"], scen.controller.rate_hz
    )
    c.estimates["st"] = est
    c.models["st"] = transfer.sensitivities(scen, est.frequency_hz, c.q).torque
    return c


def identify_actuator(case: Case) -> spectral.FirstOrderDelayFit:
    """H = tau_d / u from a ramp log and its first-order-plus-delay fit (Fig. 3, right)."""
    ts = case.result.timeseries
    rate = case.scenario.controller.rate_hz
    est = spectral.estimate_frequency_response(ts["u"], ts["tau_d"], rate)
    case.estimates["actuator"] = est
    case.models["actuator"] = true_actuator_response(case.scenario, est.frequency_hz)
    return spectral.fit_first_order_delay(
        est, *ACTUATOR_FIT_BAND_HZ, coherence_min=COHERENCE_MIN, zoh_dt=1 / rate
    )


def true_actuator_response(scen: Scenario, frequency_hz) -> np.ndarray:
    """The simulated hardware's u_k -> tau_d(t_k): exact for a command held over each tick."""
    act, dt = scen.actuator, scen.control_period_s
    return actuator.sampled_response(frequency_hz, 1.0, act.time_constant_s, act.delay_s, dt)


def dynamic_experiment(durations: Durations, overrides: dict | None = None) -> dict[tuple[float, str], Case]:
    """Experiment 2: the 0.7 / 1.9 kg m^2 loads with each torque feedback."""
    return {
        (load, case): _run(load_case(f"dynamic_load_{load}_{case}", durations.dynamic_s, overrides))
        for load in LOADS
        for case in CASES
    }


def identify_load(
    durations: Durations, fit: spectral.FirstOrderDelayFit, overrides: dict | None = None
) -> dict[float, Case]:
    """|Lambda| = |tau_s / tau_n| per load from a no-JTF run with noise on the reference (Fig. 4)."""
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
        c = _run(scen)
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


# what `reproduce` reports to its `progress` callback, in order
STEPS = ("ramp, no JTF", "ramp, unity", "ramp, H-inf", "dynamic loads", "Lambda identification")


def reproduce(
    quick: bool = False,
    design_from_identified: bool = False,
    overrides: dict | None = None,
    progress: Callable[[str], None] | None = None,
) -> Reproduction:
    """Run every experiment and compute the summary numbers and the claims; `progress(step)` after each of STEPS.

    `overrides`: dotted-key values set in every scenario of the reproduction (for example
    ``{"controller.pid.setpoint_weight.d": 0.0}``), recorded in the summary.
    """
    durations = QUICK if quick else FULL
    done = progress or (lambda step: None)
    # the no-JTF ramp run is also the actuator identification run (Fig. 3)
    ramp = {"none": ramp_case("none", durations, overrides)}
    fit = identify_actuator(ramp["none"])
    done(STEPS[0])
    identified = (
        {"time_constant_s": fit.time_constant_s, "delay_s": fit.delay_s} if design_from_identified else None
    )
    ramp["unity"] = ramp_case("unity", durations, overrides)
    done(STEPS[1])
    ramp["hinf"] = ramp_case("hinf", durations, overrides, identified)
    done(STEPS[2])
    dynamic = dynamic_experiment(durations, overrides)
    done(STEPS[3])
    loads = identify_load(durations, fit, overrides)
    done(STEPS[4])
    summary = summarise(ramp, dynamic, loads, fit, quick, design_from_identified)
    summary["overrides"] = dict(overrides or {})
    summary["claims"] = [c.to_json() for c in claims.evaluate(summary)]
    return Reproduction(ramp, dynamic, loads, fit, summary)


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


def _finite(x: float) -> float | None:
    """JSON has no NaN: a comparison over no bins is reported as null."""
    return float(x) if np.isfinite(x) else None


def summarise(ramp, dynamic, loads, fit, quick: bool, design_from_identified: bool) -> dict:
    """Headline numbers, each computed from the runs above."""
    f = ramp["none"].estimates["st"].frequency_hz
    db = {case: ramp[case].estimates["st"].magnitude_db for case in CASES}
    improvement = {
        name: {case: _band_mean(db["none"] - db[case], f, band) for case in ("unity", "hinf")}
        for name, band in IMPROVEMENT_BANDS_HZ.items()
    }
    agreement = {}
    for case in CASES:
        cmp = spectral.compare_magnitude_db(
            ramp[case].estimates["st"], ramp[case].models["st"], COHERENCE_MIN
        )
        agreement[case] = {
            "max_abs_difference_db": _finite(cmp.max_abs_difference_db),
            "bins_compared": cmp.n_points,
            "within_2db": cmp.within(AGREEMENT_DB),
        }
    rms = {case: ramp[case].result.metrics.rms_error_rad for case in CASES}
    true_tau = ramp["none"].scenario.actuator.time_constant_s
    true_delay = ramp["none"].scenario.actuator.delay_s
    verdicts = {
        f"{load}/{case}": {
            "stable": c.result.metrics.stable,
            "rms_error_rad": c.result.metrics.rms_error_rad,
            "growth_rate_per_s": c.result.metrics.growth_rate_per_s,
            "dominant_mode": c.result.metrics.to_json()["dominant_mode"],
            "final_time_s": c.result.metrics.final_time_s,
        }
        for (load, case), c in dynamic.items()
    }
    lam = {}
    for load, c in loads.items():
        est, model = c.estimates["lambda"], c.models["lambda"]
        cmp = spectral.compare_magnitude_db(est, model, COHERENCE_MIN, *LAMBDA_FLAT_BAND_HZ)
        f = est.frequency_hz
        lam[str(load)] = {
            "max_abs_difference_db_flat_band": _finite(cmp.max_abs_difference_db),
            "bins_compared": cmp.n_points,
            "resonance_hz": float(f[np.argmax(np.abs(est.response))]),
            "model_resonance_hz": float(f[np.argmax(np.abs(model))]),
        }
        lam[str(load)]["resonance_relative_difference"] = (
            lam[str(load)]["resonance_hz"] / lam[str(load)]["model_resonance_hz"] - 1
        )
    return {
        "quick": quick,
        "design_from_identified_actuator": design_from_identified,
        "ramp": {
            "rms_error_rad": rms,
            "improvement_db": improvement,
            "improvement_bands_hz": {name: list(band) for name, band in IMPROVEMENT_BANDS_HZ.items()},
            "st_model_agreement": agreement,
            "coherence_min": COHERENCE_MIN,
            "agreement_db": AGREEMENT_DB,
        },
        "actuator_identification": {
            "time_constant_s": fit.time_constant_s,
            "delay_s": fit.delay_s,
            "gain": fit.gain,
            "true_time_constant_s": true_tau,
            "true_delay_s": true_delay,
            "time_constant_error": fit.time_constant_s / true_tau - 1,
            "delay_error": fit.delay_s / true_delay - 1 if true_delay else float(fit.delay_s),
            "fit_band_hz": list(ACTUATOR_FIT_BAND_HZ),
        },
        "dynamic_load": {
            "cases": verdicts,
            "pid_derivative_lag_rms_rad": derivative_lag_rms(dynamic[(LOADS[0], "none")].scenario),
        },
        "lambda_identification": lam,
        "lambda_flat_band_hz": list(LAMBDA_FLAT_BAND_HZ),
    }
