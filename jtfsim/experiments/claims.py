"""The paper's claims (§5, §6) as checks computed from a reproduction's numbers.

Each claim quotes the paper's sentence, names the quantity this run computed, the criterion,
the band and the coherence threshold it is computed over, and whether it follows from the
loop's structure ("structural") or holds because the assumed defaults were chosen for it
("calibrated", docs/model.md §2). Whether it holds is computed from the numbers, never written
in; a verdict that is undetermined never satisfies a claim. Thresholds are the paper's where it
gives a number (25 dB) and otherwise a stated reading of its words.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from jtfsim.experiments.cases import COHERENCE_MIN
from jtfsim.experiments.section import Claim
from jtfsim.sim.result import VERDICT_OF

ATTENUATION_BAND_HZ = (5.0, 30.0)
ATTENUATION_MIN_DB = 25.0  # abstract and §6: "25 dB"
LOW_BAND_HZ = (1.0, 5.0)  # "the slowly varying part of the torque disturbances"
HIGH_BAND_HZ = (30.0, 60.0)  # "the higher frequency components"
UNITY_LOW_MIN_DB = 20.0  # unity rejects the slow part: at least this much better than no JTF
UNITY_HIGH_MAX_DB = 5.0  # ... but not the fast part: at most this much better
SUBSTANTIAL_MAX_RATIO = 0.5  # "substantially reduced by H-inf": at most half of unity's RMS error
REDUCTION_MIN_FACTOR = 3.0  # "reduced significantly" / "large tracking errors": a factor of 3
DECOUPLING_MAX_RATIO = 1.5  # H-inf "still has satisfactory performance" at the heavier load
WIDEST_SHOWN = 3  # claim (b3) names the widest stretches where H-inf lies below, not every one-bin band
UPPER_EDGES_HZ = (15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 50.0, 60.0)  # claim (a)'s band, 5 Hz to each of these
IDENTIFICATION_TOLERANCE = 0.05  # identified actuator within 5 % of the simulated hardware
HINF_RAMP_CLAIMS = ("a", "b3", "c")  # the ramp claims computed on the H-inf run
# the dynamic-load claims and the runs each is computed on (a refused design fails those on its run)
DYNAMIC_CLAIM_CASES = {
    "d": ("0.7/none", "0.7/unity", "0.7/hinf"),
    "e": ("0.7/unity", "1.9/unity"),
    "f": ("0.7/hinf", "1.9/hinf"),
    "h": ("0.7/none", "1.9/none", "0.7/hinf"),
}
NOT_RUN = {"stable": None, "rms_error_rad": None, "diverged": False}  # a run its refused design kept from being made


def _stable(case: dict[str, Any]) -> str:
    return VERDICT_OF[case["stable"]]


def _band(band) -> str:
    return f"{band[0]:g}–{band[1]:g} Hz"


def _below(b: dict[str, Any], other: str, claimed: list[float]) -> str:
    """Where H-inf lies below `other`, in a few hundred characters: the share of the coherent bins,
    the widest stretches (at most WIDEST_SHOWN, one-bin ones never) inside the claim's band
    `claimed`, how many are left out, and the first crossings."""
    if b["resolved_hz"] is None:
        return f"against {other}: no coherent band"
    lo, hi = claimed
    inside = [[max(a, lo), min(z, hi)] for a, z in b["bands_hz"] if z >= lo and a <= hi]
    wide = [band for band in inside if band[1] > band[0]]
    widest = sorted(sorted(wide, key=lambda band: band[1] / band[0], reverse=True)[:WIDEST_SHOWN])
    rest = len(inside) - len(widest)
    crossings = b["crossings_hz"]
    shown = ", ".join(f"{c:.1f}" for c in crossings[:WIDEST_SHOWN])
    return (
        f"below {other} at {100 * b['fraction_below']:.0f} % of its coherent bins: "
        + (", ".join(_band(band) for band in widest) or "nowhere")
        + (f" and {rest} narrower stretches" if rest else "")
        + (f"; crossings at {shown}" + (f" and {len(crossings) - WIDEST_SHOWN} more" if len(crossings) > WIDEST_SHOWN else "") + " Hz"
           if crossings else "; no crossing")
        + f", up to {b['worst_excess_db']:.1f} dB above it elsewhere"
    )


def _by_upper_edge(means: dict[str, float | None] | None) -> str:
    if not means:
        return "other edges: not computed"
    return ", ".join(f"{edge} Hz: {_db(db)}" for edge, db in means.items())


def _db(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.1f} dB"


def _ratio(numerator: dict[str, Any], denominator: dict[str, Any]) -> float | None:
    """The ratio of two runs' RMS errors; none if either diverged (its error is of the divergence)
    or was not made."""
    if numerator.get("diverged") or denominator.get("diverged"):
        return None
    if numerator["rms_error_rad"] is None or denominator["rms_error_rad"] is None:
        return None
    return numerator["rms_error_rad"] / denominator["rms_error_rad"]


def _times(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.2f}×"


def _ended(cases: dict[str, dict[str, Any]]) -> str:
    """Which runs diverged (their errors are compared with nothing), for a claim's text."""
    ended = [f"{key} ended at {c['final_time_s']:.3g} s" for key, c in cases.items() if c.get("diverged")]
    return f" (diverged, no error compared: {', '.join(ended)})" if ended else ""


def _at_least(x: float | None, bound: float) -> bool:
    return x is not None and x >= bound


def _at_most(x: float | None, bound: float) -> bool:
    return x is not None and x <= bound


def with_refusals(found: list[Claim], computed_on: dict[str, tuple[str, ...]], designs: dict[str, str]) -> list[Claim]:
    """`found` with each claim computed on a run whose H-inf design was refused failed, saying why.

    `computed_on`: claim id -> the runs it is computed on; `designs`: run -> its refusal's line."""
    out = []
    for claim in found:
        why = list(dict.fromkeys(designs[run] for run in computed_on.get(claim.id, ()) if run in designs))
        out.append(replace(claim, quantity=f"the H∞ design was refused ({'; '.join(why)})", holds=False) if why else claim)
    return out


def evaluate(summary: dict[str, Any]) -> list[Claim]:
    """Every claim, computed from a reproduction summary, in the order of their ids."""
    return sorted([*ramp_claims(summary), *dynamic_claims(summary)], key=lambda c: c.id)


def ramp_claims(summary: dict[str, Any]) -> list[Claim]:
    """The ramp experiment's claims (a, b1–b3, c, g), from its summary keys ``ramp`` and ``actuator_identification``."""
    ramp, act = summary["ramp"], summary["actuator_identification"]
    improvement = ramp["improvement_db"]
    att = improvement["5-30"]["hinf"]
    unity_low, unity_high = improvement["1-5"]["unity"], improvement["30-60"]["unity"]
    rms = ramp["rms_error_rad"]
    refused = ramp.get("refused_designs", {}).get("hinf")  # no H-inf run: its claims fail, saying why
    tau_error, delay_error = act["time_constant_error"], act["delay_error"]
    none_, unity_ = ramp["hinf_below_none"], ramp["hinf_below_unity"]
    resolved = none_["resolved_hz"]
    whole = bool(
        resolved is not None
        and none_["fraction_below"] == 1.0
        and unity_["fraction_below"] == 1.0
    )
    ratio = None if refused else rms["hinf"] / rms["unity"]
    ended = ramp.get("diverged_at_s", {})
    attenuation = (
        f"no attenuation: the H∞ run diverged (ended at {ended['hinf']:.3g} s), and a diverged run's log "
        "gives no sensitivity"
        if "hinf" in ended
        else f"H∞ lowers S_t by {_db(att)} against no JTF (mean over the coherent bins of {_band(ATTENUATION_BAND_HZ)}, "
        "the testbed's band: the paper names no band); with the band's upper edge at "
        + _by_upper_edge(ramp.get("hinf_improvement_by_upper_edge_db"))
    )
    found = [
        Claim(
            "a",
            "abstract, §6, Fig. 6",
            "a significant improvement, 25 dB, in sensitivity reduction was achieved",
            attenuation,
            f"≥ {ATTENUATION_MIN_DB:g} dB",
            _at_least(att, ATTENUATION_MIN_DB),
            {"attenuation_db": att, "min_db": ATTENUATION_MIN_DB,
             "by_upper_edge_db": ramp.get("hinf_improvement_by_upper_edge_db"), "diverged_at_s": ended.get("hinf")},
            list(ATTENUATION_BAND_HZ),
            COHERENCE_MIN,
            "calibrated",
        ),
        Claim(
            "b1",
            "§5.1, Figs. 5, 6",
            "the conventional unity gain torque feedback is able to reject the slowly varying part of the torque disturbances",
            f"unity lowers S_t by {_db(unity_low)} against no JTF over {_band(LOW_BAND_HZ)}",
            f"≥ {UNITY_LOW_MIN_DB:g} dB",
            _at_least(unity_low, UNITY_LOW_MIN_DB),
            {"unity_low_db": unity_low, "min_db": UNITY_LOW_MIN_DB},
            list(LOW_BAND_HZ),
            COHERENCE_MIN,
            # chi = H Q - 1 -> 0 at low frequency, but how far below 5 Hz unity's rejection reaches 20 dB
            # depends on the assumed actuator: at actuator.time_constant_s = 0.004 it is 18.2 dB
            "calibrated",
        ),
        Claim(
            "b2",
            "§5.1, Figs. 5, 6",
            "but not the higher frequency components",
            f"unity lowers S_t by {_db(unity_high)} against no JTF over {_band(HIGH_BAND_HZ)}",
            f"≤ {UNITY_HIGH_MAX_DB:g} dB",
            _at_most(unity_high, UNITY_HIGH_MAX_DB),
            {"unity_high_db": unity_high, "max_db": UNITY_HIGH_MAX_DB},
            list(HIGH_BAND_HZ),
            COHERENCE_MIN,
            "calibrated",  # where the actuator's lag bites depends on its assumed time constant and delay
        ),
        Claim(
            "b3",
            "§5.1, Fig. 6",
            "the optimal feedback lowers the system sensitivity to disturbance remarkably over the whole frequency range",
            (
                f"no band: a run diverged ({', '.join(f'{c} ended at {t:.3g} s' for c, t in ended.items())})"
                if ended
                else "no coherent band"
                if resolved is None
                else f"over the resolved {_band(resolved)}, H∞ {_below(none_, 'no JTF', resolved)}; "
                f"{_below(unity_, 'unity', resolved)}"
            ),
            "below both at every coherent bin of the resolved band",
            whole,
            {"below_none": none_, "below_unity": unity_},
            resolved,
            COHERENCE_MIN,
            "calibrated",
        ),
        Claim(
            "c",
            "§5.1, Fig. 5",
            "the tracking error is substantially reduced by H∞ torque feedback",
            "" if refused else f"ramp RMS error none {1e3 * rms['none']:.3f} / unity {1e3 * rms['unity']:.3f} / "
            f"H∞ {1e3 * rms['hinf']:.3f} mrad (H∞ / unity = {ratio:.2f})",
            f"none > unity > H∞ and H∞ ≤ {SUBSTANTIAL_MAX_RATIO:g} × unity",
            not refused and rms["none"] > rms["unity"] > rms["hinf"] and ratio <= SUBSTANTIAL_MAX_RATIO,
            {"rms_error_rad": dict(rms), "hinf_over_unity": ratio, "max_ratio": SUBSTANTIAL_MAX_RATIO},
            basis="calibrated",
        ),
        Claim(
            "g",
            "§5.1, Fig. 3",
            "the actuator dynamics is identified from the logs by spectral analysis and a parametric fit",
            f"from u, the encoder and the noisy sensor torque: τ_a {100 * tau_error:+.2f} %, T {100 * delay_error:+.2f} % "
            "from the simulated hardware"
            + (
                f" (τ_d rebuilt with the identified J_r {act['rotor_inertia']:.4g} kg m², b {act['rotor_damping']:.3g} N m s)"
                if "rotor_inertia" in act
                else ""
            ),
            f"both within ±{100 * IDENTIFICATION_TOLERANCE:g} %",
            abs(tau_error) <= IDENTIFICATION_TOLERANCE and abs(delay_error) <= IDENTIFICATION_TOLERANCE,
            {"time_constant_error": tau_error, "delay_error": delay_error, "tolerance": IDENTIFICATION_TOLERANCE},
            list(act["fit_band_hz"]),
            COHERENCE_MIN,
            "structural",  # the stand-in actuator has the fitted model's structure (first order plus delay)
        ),
    ]
    return with_refusals(found, dict.fromkeys(HINF_RAMP_CLAIMS, ("hinf",)), ramp.get("refused_designs", {}))


def dynamic_claims(summary: dict[str, Any]) -> list[Claim]:
    """The dynamic-load experiment's claims (d, e, f, h), from its summary key ``dynamic_load``."""
    designs = summary["dynamic_load"].get("refused_designs", {})  # runs not made: their claims fail, saying why
    dyn = {**dict.fromkeys(designs, NOT_RUN), **summary["dynamic_load"]["cases"]}
    none07, unity07, hinf07 = (dyn[f"0.7/{c}"] for c in ("none", "unity", "hinf"))
    none19, unity19, hinf19 = (dyn[f"1.9/{c}"] for c in ("none", "unity", "hinf"))
    # a run that diverged has no tracking error to compare: its ratios are none (the claims fail and say why)
    unity_factor = _ratio(none07, unity07)
    hinf_factor = _ratio(none07, hinf07)
    ratio = _ratio(hinf19, hinf07)
    # "large": no JTF's error at each load against the errors torque feedback reaches at 0.7 kg m^2
    large = [_ratio(none, hinf07) for none in (none07, none19)]

    def ended(*keys: str) -> str:
        return _ended({key: dyn[key] for key in keys})
    found = [
        Claim(
            "d",
            "§5.2, Fig. 8",
            "the tracking error is reduced significantly when either unity gain or H∞ joint torque feedbacks are applied",
            f"at 0.7 kg m², no JTF's RMS error is {_times(unity_factor)} unity's and {_times(hinf_factor)} H∞'s{ended('0.7/none', '0.7/unity', '0.7/hinf')}",
            f"both factors ≥ {REDUCTION_MIN_FACTOR:g}",
            _at_least(unity_factor, REDUCTION_MIN_FACTOR) and _at_least(hinf_factor, REDUCTION_MIN_FACTOR),
            {"unity_factor": unity_factor, "hinf_factor": hinf_factor, "min_factor": REDUCTION_MIN_FACTOR},
            basis="calibrated",
        ),
        Claim(
            "e",
            "§5.2, Fig. 8, §6",
            "the unity gain joint torque feedback exhibits unstable behaviour when the load inertia is changed to 1.9 kg m²",
            f"unity: {_stable(unity07)} at 0.7 kg m², {_stable(unity19)} at 1.9 kg m²",
            "stable at 0.7, unstable at 1.9 (an undetermined verdict does not count)",
            unity07["stable"] is True and unity19["stable"] is False,
            {"stable_0.7": unity07["stable"], "stable_1.9": unity19["stable"]},
            basis="calibrated",  # the boundary (about 1.04 kg m²) sits between the loads by the assumed defaults
        ),
        Claim(
            "f",
            "§5.2, Fig. 8, §6",
            "the H∞ joint torque feedback still has satisfactory performance (maintains stability and tracking accuracy)",
            f"H∞: {_stable(hinf07)} and {_stable(hinf19)}; RMS error at 1.9 kg m² is {_times(ratio)} that at 0.7 kg m²{ended('0.7/hinf', '1.9/hinf')}",
            f"stable at both; ratio ≤ {DECOUPLING_MAX_RATIO:g}",
            hinf07["stable"] is True and hinf19["stable"] is True and _at_most(ratio, DECOUPLING_MAX_RATIO),
            {"stable_0.7": hinf07["stable"], "stable_1.9": hinf19["stable"], "ratio": ratio, "max_ratio": DECOUPLING_MAX_RATIO},
            basis="calibrated",
        ),
        Claim(
            "h",
            "§5.2, Fig. 8",
            "first, no torque feedback is applied and large tracking errors result",
            f"no JTF: {_stable(none07)} at 0.7 kg m², {_stable(none19)} at 1.9 kg m²; its RMS error is "
            f"{_times(large[0])} and {_times(large[1])} H∞'s at 0.7 kg m²{ended('0.7/none', '1.9/none', '0.7/hinf')}",
            f"stable at both (an undetermined verdict does not count); both factors ≥ {REDUCTION_MIN_FACTOR:g}",
            none07["stable"] is True and none19["stable"] is True
            and all(_at_least(x, REDUCTION_MIN_FACTOR) for x in large),
            {"stable_0.7": none07["stable"], "stable_1.9": none19["stable"], "factors": large, "min_factor": REDUCTION_MIN_FACTOR},
            basis="calibrated",
        ),
    ]
    return with_refusals(found, DYNAMIC_CLAIM_CASES, designs)
