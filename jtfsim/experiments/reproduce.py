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
from jtfsim.experiments import spectral
from jtfsim.plant import actuator, transfer
from jtfsim.scenario import Scenario
from jtfsim.sim import single
from jtfsim.sim.result import RunResult

CASES = ("none", "unity", "hinf")
LOADS = (0.7, 1.9)
ATTENUATION_BAND_HZ = (5.0, 30.0)  # the paper's headline: 25 dB
HIGH_BAND_HZ = (10.0, 50.0)  # "at higher frequencies there is little improvement" (unity, Fig. 6)
COHERENCE_MIN = 0.9
AGREEMENT_DB = 2.0
ACTUATOR_FIT_BAND_HZ = (1.0, 300.0)
LAMBDA_FLAT_BAND_HZ = (5.0, 30.0)  # between the gravity pendulum mode and the sensor resonance

# the paper's claims, for the report's comparison column (§5, Figs. 5, 6, 8)
PAPER = {
    "attenuation_hinf_db": "25 dB (abstract, §6)",
    "attenuation_unity_db": "better than none at low frequency, little improvement above (Fig. 6)",
    "ramp_rms_order": "none > unity > H∞ (Fig. 5)",
    "dynamic_verdicts": "none stable (large error); unity stable at 0.7, unstable at 1.9; H∞ stable at both (Fig. 8)",
}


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


def load_case(stem: str, duration_s: float, **overrides) -> Scenario:
    """A shipped scenario file with its duration (and any dotted overrides) replaced."""
    return scenario.with_values(
        scenario.read_yaml(resources.scenario_file(stem)), {"duration_s": duration_s, **overrides}
    )


def _run(scen: Scenario) -> Case:
    compiled = setup.compile(scen)
    return Case(scen, compiled.torque_filter, single.run(compiled))


def _band_mean(estimate_db: np.ndarray, f: np.ndarray, band: tuple[float, float]) -> float:
    mask = (f >= band[0]) & (f <= band[1])
    return float(np.mean(estimate_db[mask]))


def ramp_case(case: str, durations: Durations, nominal_actuator: dict | None = None) -> Case:
    """One ramp case with S_t estimated from its log and modelled; an H-inf Q is designed for
    `nominal_actuator` ({time_constant_s, delay_s}) if given, else for the true actuator."""
    overrides = (
        {"controller.torque_feedback.hinf.nominal_actuator": nominal_actuator} if nominal_actuator else {}
    )
    scen = load_case(f"ramp_disturbance_{case}", durations.ramp_s, **overrides)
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


def dynamic_experiment(durations: Durations) -> dict[tuple[float, str], Case]:
    """Experiment 2: the 0.7 / 1.9 kg m^2 loads with each torque feedback."""
    return {
        (load, case): _run(load_case(f"dynamic_load_{load}_{case}", durations.dynamic_s))
        for load in LOADS
        for case in CASES
    }


def identify_load(durations: Durations, fit: spectral.FirstOrderDelayFit) -> dict[float, Case]:
    """|Lambda| = |tau_s / tau_n| per load from a no-JTF run with noise on the reference (Fig. 4)."""
    cases = {}
    for load in LOADS:
        scen = load_case(
            f"dynamic_load_{load}_none",
            durations.identification_s,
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
    quick: bool = False, design_from_identified: bool = False, progress: Callable[[str], None] | None = None
) -> Reproduction:
    """Run every experiment and compute the summary numbers; `progress(step)` after each of STEPS."""
    durations = QUICK if quick else FULL
    done = progress or (lambda step: None)
    # the no-JTF ramp run is also the actuator identification run (Fig. 3)
    ramp = {"none": ramp_case("none", durations)}
    fit = identify_actuator(ramp["none"])
    done(STEPS[0])
    identified = (
        {"time_constant_s": fit.time_constant_s, "delay_s": fit.delay_s} if design_from_identified else None
    )
    ramp["unity"] = ramp_case("unity", durations)
    done(STEPS[1])
    ramp["hinf"] = ramp_case("hinf", durations, identified)
    done(STEPS[2])
    dynamic = dynamic_experiment(durations)
    done(STEPS[3])
    loads = identify_load(durations, fit)
    done(STEPS[4])
    summary = summarise(ramp, dynamic, loads, fit, quick, design_from_identified)
    return Reproduction(ramp, dynamic, loads, fit, summary)


def derivative_lag_rms(scen: Scenario) -> float:
    """RMS tracking error the PID's derivative-on-measurement alone causes on a sine reference.

    With D on the measurement the command carries -kd * theta', which the P and I terms
    must cancel with an error of kd w A / |kp + ki/(j w)|: a floor that no torque feedback
    removes (it does not come from the load). Steady state, sine amplitude A at w.
    """
    ref, pid = scen.reference, scen.controller.pid
    w = 2 * np.pi * ref.frequency_hz
    return float(pid.kd * w * ref.amplitude / abs(pid.kp + pid.ki / (1j * w)) / np.sqrt(2))


def _finite(x: float) -> float | None:
    """JSON has no NaN: a comparison over no bins is reported as null."""
    return float(x) if np.isfinite(x) else None


def summarise(ramp, dynamic, loads, fit, quick: bool, design_from_identified: bool) -> dict:
    """Headline numbers, each computed from the runs above."""
    f = ramp["none"].estimates["st"].frequency_hz
    db = {case: ramp[case].estimates["st"].magnitude_db for case in CASES}
    attenuation = {
        case: _band_mean(db["none"] - db[case], f, ATTENUATION_BAND_HZ) for case in ("unity", "hinf")
    }
    high = {case: _band_mean(db["none"] - db[case], f, HIGH_BAND_HZ) for case in ("unity", "hinf")}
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
            "final_time_s": c.result.metrics.final_time_s,
        }
        for (load, case), c in dynamic.items()
    }
    expected_stable = {"none": (True, True), "unity": (True, False), "hinf": (True, True)}
    verdicts_match = all(
        dynamic[(load, case)].result.metrics.stable == expected_stable[case][i]
        for case in CASES
        for i, load in enumerate(LOADS)
    )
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
    return {
        "quick": quick,
        "design_from_identified_actuator": design_from_identified,
        "ramp": {
            "rms_error_rad": rms,
            "rms_order_none_unity_hinf": bool(rms["none"] > rms["unity"] > rms["hinf"]),
            "attenuation_db_5_30hz": attenuation,
            "attenuation_db_10_50hz": high,
            "hinf_at_least_25db": bool(attenuation["hinf"] >= 25.0),
            "unity_improves_less_above_10hz": bool(high["unity"] < high["hinf"]),
            "st_model_agreement": agreement,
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
            "verdicts_match_fig8": bool(verdicts_match),
            "pid_derivative_lag_rms_rad": derivative_lag_rms(dynamic[(LOADS[0], "none")].scenario),
        },
        "lambda_identification": lam,
        "paper": PAPER,
    }
