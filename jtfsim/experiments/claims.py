"""The paper's claims (§5, §6) as checks computed from a reproduction's numbers.

Each claim pairs the paper's words with a quantity the run computed and a criterion; whether
it holds is computed from them, never written in. The thresholds are the paper's where it
gives a number (25 dB) and otherwise a stated reading of its words.
"""

from __future__ import annotations

from typing import Any

from jtfsim.experiments.section import Claim
from jtfsim.sim.result import VERDICT_OF

ATTENUATION_BAND_HZ = (5.0, 30.0)
ATTENUATION_MIN_DB = 25.0  # abstract and §6: "25 dB"
LOW_BAND_HZ = (1.0, 5.0)  # "the slowly varying part of the torque disturbances"
HIGH_BAND_HZ = (30.0, 60.0)  # "the higher frequency components"
UNITY_LOW_MIN_DB = 20.0  # unity rejects the slow part: at least this much better than no JTF
UNITY_HIGH_MAX_DB = 5.0  # ... but not the fast part: at most this much better
HINF_HIGH_MIN_DB = 10.0  # H-inf "lowers the system sensitivity remarkably over the whole range"
REDUCTION_MIN_FACTOR = 3.0  # "the tracking error is reduced significantly"
DECOUPLING_MAX_RATIO = 1.5  # H-inf "still has satisfactory performance" at the heavier load
IDENTIFICATION_TOLERANCE = 0.05  # identified actuator within 5 % of the simulated hardware


def _stable(case: dict[str, Any]) -> str:
    return VERDICT_OF[case["stable"]]


def evaluate(summary: dict[str, Any]) -> list[Claim]:
    """Every claim, computed from a reproduction summary, in the order of their ids."""
    return sorted([*ramp_claims(summary), *dynamic_claims(summary)], key=lambda c: c.id)


def ramp_claims(summary: dict[str, Any]) -> list[Claim]:
    """The ramp experiment's claims (a, b, c, g), from its summary keys ``ramp`` and ``actuator_identification``."""
    ramp, act = summary["ramp"], summary["actuator_identification"]
    improvement = ramp["improvement_db"]
    att = improvement["5-30"]["hinf"]
    unity_low, unity_high, hinf_high = (
        improvement["1-5"]["unity"],
        improvement["30-60"]["unity"],
        improvement["30-60"]["hinf"],
    )
    rms = ramp["rms_error_rad"]
    tau_error, delay_error = act["time_constant_error"], act["delay_error"]
    mrad = {case: 1e3 * value for case, value in rms.items()}
    return [
        Claim(
            "a",
            "abstract, §6, Fig. 6",
            "the H∞ torque feedback improved disturbance attenuation by 25 dB",
            f"H∞ lowers the disturbance sensitivity S_t by {att:.1f} dB against no JTF (mean over {_band(ATTENUATION_BAND_HZ)})",
            f"≥ {ATTENUATION_MIN_DB:g} dB",
            att >= ATTENUATION_MIN_DB,
            {"attenuation_db": att, "band_hz": list(ATTENUATION_BAND_HZ), "min_db": ATTENUATION_MIN_DB},
        ),
        Claim(
            "b",
            "§5.1, Figs. 5, 6",
            "unity gain rejects the slowly varying part of the disturbance but not the higher "
            "frequency components; H∞ lowers the sensitivity over the whole range",
            f"improvement on no JTF: unity {unity_low:.1f} dB over {_band(LOW_BAND_HZ)}, "
            f"{unity_high:.1f} dB over {_band(HIGH_BAND_HZ)}; H∞ {hinf_high:.1f} dB over {_band(HIGH_BAND_HZ)}",
            f"unity ≥ {UNITY_LOW_MIN_DB:g} dB low and ≤ {UNITY_HIGH_MAX_DB:g} dB high; H∞ ≥ {HINF_HIGH_MIN_DB:g} dB high",
            unity_low >= UNITY_LOW_MIN_DB
            and unity_high <= UNITY_HIGH_MAX_DB
            and hinf_high >= HINF_HIGH_MIN_DB,
            {
                "unity_low_db": unity_low,
                "unity_high_db": unity_high,
                "hinf_high_db": hinf_high,
                "low_band_hz": list(LOW_BAND_HZ),
                "high_band_hz": list(HIGH_BAND_HZ),
                "unity_low_min_db": UNITY_LOW_MIN_DB,
                "unity_high_max_db": UNITY_HIGH_MAX_DB,
                "hinf_high_min_db": HINF_HIGH_MIN_DB,
            },
        ),
        Claim(
            "c",
            "§5.1, Fig. 5",
            "the tracking error on the ramp is largest without torque feedback and substantially "
            "reduced by H∞ torque feedback",
            f"ramp RMS error none {mrad['none']:.3f} / unity {mrad['unity']:.3f} / H∞ {mrad['hinf']:.3f} mrad",
            "none > unity > H∞",
            rms["none"] > rms["unity"] > rms["hinf"],
            {"rms_error_rad": dict(rms)},
        ),
        Claim(
            "g",
            "§5.1, Fig. 3",
            "the actuator dynamics is identified from the logs by spectral analysis and a parametric fit",
            f"identified τ_a {100 * tau_error:+.2f} %, T {100 * delay_error:+.2f} % from the simulated hardware",
            f"both within ±{100 * IDENTIFICATION_TOLERANCE:g} %",
            abs(tau_error) <= IDENTIFICATION_TOLERANCE and abs(delay_error) <= IDENTIFICATION_TOLERANCE,
            {
                "time_constant_error": tau_error,
                "delay_error": delay_error,
                "tolerance": IDENTIFICATION_TOLERANCE,
            },
        ),
    ]


def dynamic_claims(summary: dict[str, Any]) -> list[Claim]:
    """The dynamic-load experiment's claims (d, e, f, h), from its summary key ``dynamic_load``."""
    dyn = summary["dynamic_load"]["cases"]
    none07, unity07, hinf07 = (dyn[f"0.7/{c}"] for c in ("none", "unity", "hinf"))
    none19, unity19, hinf19 = (dyn[f"1.9/{c}"] for c in ("none", "unity", "hinf"))
    unity_factor = none07["rms_error_rad"] / unity07["rms_error_rad"]
    hinf_factor = none07["rms_error_rad"] / hinf07["rms_error_rad"]
    ratio = hinf19["rms_error_rad"] / hinf07["rms_error_rad"]
    return [
        Claim(
            "d",
            "§5.2, Fig. 8",
            "the tracking error is reduced significantly when either unity gain or H∞ joint torque feedback is applied",
            f"at 0.7 kg m², no JTF's RMS error is {unity_factor:.2f}× unity's and {hinf_factor:.2f}× H∞'s",
            f"both factors ≥ {REDUCTION_MIN_FACTOR:g}",
            unity_factor >= REDUCTION_MIN_FACTOR and hinf_factor >= REDUCTION_MIN_FACTOR,
            {"unity_factor": unity_factor, "hinf_factor": hinf_factor, "min_factor": REDUCTION_MIN_FACTOR},
        ),
        Claim(
            "e",
            "§5.2, Fig. 8, §6",
            "unity gain joint torque feedback exhibits unstable behaviour when the load inertia is changed to 1.9 kg m²",
            f"unity: {_stable(unity07)} at 0.7 kg m², {_stable(unity19)} at 1.9 kg m²",
            "stable at 0.7, unstable at 1.9",
            unity07["stable"] is True and unity19["stable"] is False,
            {"stable_0.7": unity07["stable"], "stable_1.9": unity19["stable"]},
        ),
        Claim(
            "f",
            "§5.2, Fig. 8, §6",
            "the H∞ joint torque feedback still has satisfactory performance at 1.9 kg m² (maintains stability and tracking accuracy)",
            f"H∞: {_stable(hinf07)} and {_stable(hinf19)}; RMS error at 1.9 kg m² is {ratio:.2f}× that at 0.7 kg m²",
            f"stable at both; ratio ≤ {DECOUPLING_MAX_RATIO:g}",
            hinf07["stable"] is True and hinf19["stable"] is True and ratio <= DECOUPLING_MAX_RATIO,
            {
                "stable_0.7": hinf07["stable"],
                "stable_1.9": hinf19["stable"],
                "ratio": ratio,
                "max_ratio": DECOUPLING_MAX_RATIO,
            },
        ),
        Claim(
            "h",
            "§5.2, Fig. 8",
            "without torque feedback the joint is stable, with large tracking errors",
            f"no JTF: {_stable(none07)} at 0.7 kg m², {_stable(none19)} at 1.9 kg m²",
            "stable at both",
            none07["stable"] is True and none19["stable"] is True,
            {"stable_0.7": none07["stable"], "stable_1.9": none19["stable"]},
        ),
    ]


def _band(band: tuple[float, float]) -> str:
    return f"{band[0]:g}–{band[1]:g} Hz"
