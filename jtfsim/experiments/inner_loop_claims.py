"""The inner-loop comparison's findings as claims computed from its summary (`inner_loops` key).

Each is the testbed's own proposition (the paper compares no observer laws), one a reader of the
comparison would ask about ("why not a disturbance observer, which needs no sensor?"), and whether
this run's numbers bear it out; the thresholds are stated readings, evaluated on the numbers,
never written in.
"""

from __future__ import annotations

from typing import Any

from jtfsim.experiments.section import Claim

WITHIN_DB = 3.0  # "about as good as": band-mean attenuation within this of unity JTF's
OBSERVERS = ("dob", "kalman")
NAMES = {"none": "no JTF", "unity": "unity JTF", "hinf": "H∞ JTF", "dob": "DOB", "kalman": "Kalman"}


def inner_loop_claims(summary: dict[str, Any]) -> list[Claim]:
    """The comparison's claims i1..i5."""
    s = summary["inner_loops"]
    ramp, att = s["ramp"], s["ramp"]["attenuation_db"]
    agreement = ramp["st_model_agreement"]
    band = "–".join(f"{x:g}" for x in ramp["st_band_hz"])
    out = [
        Claim(
            "i1",
            "inner-loop experiment; basis: the sampled linear loop of each law",
            "each observer law's S_t estimated from the ramp logs agrees with its sampled-loop S_t",
            "; ".join(
                f"{NAMES[law]} max {_db(agreement[law]['max_abs_difference_db'])} over "
                f"{agreement[law]['bins_compared']} bins" for law in OBSERVERS
            ),
            f"≤ {ramp['agreement_db']:g} dB over {band} Hz where coherence ≥ {ramp['coherence_min']:g}",
            all(agreement[law]["within"] for law in OBSERVERS),
            {law: agreement[law] for law in OBSERVERS},
            band_hz=list(ramp["st_band_hz"]),
            coherence_min=ramp["coherence_min"],
            basis="structural",  # the sampled loop is exact for the linear plant, whatever its parameters
            source="testbed",
        ),
        _boundary_claim(s),
    ]
    for i, law in enumerate(OBSERVERS):
        mine, unity = att["5-30"][law], att["5-30"]["unity"]
        gap = None if mine is None or unity is None else mine - unity  # None: no coherent bins
        out.append(
            Claim(
                f"i{3 + i}",
                "inner-loop ramp experiment; basis: the band-mean attenuation over 5–30 Hz (the testbed's band)",
                f"the {NAMES[law]}'s disturbance attenuation at 5–30 Hz is within {WITHIN_DB:g} dB of unity JTF's",
                f"{NAMES[law]} {_db(mine, 1)}, unity {_db(unity, 1)}, H∞ {_db(att['5-30']['hinf'], 1)} below no JTF "
                f"(difference {'n/a' if gap is None else f'{gap:+.1f} dB'})",
                f"|difference| ≤ {WITHIN_DB:g} dB",
                gap is not None and abs(gap) <= WITHIN_DB,
                {"attenuation_db": mine, "unity_db": unity, "difference_db": gap},
                band_hz=list(s["ramp"]["bands_hz"]["5-30"]),
                coherence_min=ramp["coherence_min"],
                basis="calibrated",  # the gap depends on the assumed actuator, loads and DOB bandwidth
                source="testbed",
            )
        )
    dyn = s["dynamic_load"]
    stable = {law: [load for load in ("0.7", "1.9") if dyn[f"{load}/{law}"]["stable"]] for law in s["laws"]}
    both = [law for law in s["laws"] if len(stable[law]) == 2]
    out.append(
        Claim(
            "i5",
            "inner-loop dynamic-load experiment at Fig. 8's loads; basis: the runs' verdicts",
            "an observer law keeps both the 0.7 and the 1.9 kg m² link stable, as H∞ JTF does",
            "stable at both loads: " + (", ".join(NAMES[law] for law in both) or "none of the laws"),
            "DOB or Kalman among them",
            any(law in both for law in OBSERVERS),
            {"stable_loads": stable},
            source="testbed",
        )
    )
    return out


def _boundary_claim(s: dict[str, Any]) -> Claim:
    limit = s["boundary_agreement"]
    # a bracket wider than a tenth of the limit could pass by its middle alone: it does not count
    resolution = limit / 10
    parts, values, holds = [], {}, True
    for law in OBSERVERS:
        found = s["boundaries"][law]
        diffs = [t["relative_difference"] for t in found]
        widths = [t["bracket"][1] / t["bracket"][0] - 1 for t in found]
        values[law] = {"relative_differences": diffs, "bracket_widths": widths}
        holds = holds and bool(found) and all(d is not None and abs(d) <= limit for d in diffs)
        holds = holds and all(w <= resolution for w in widths)
        parts.append(
            f"{NAMES[law]}: "
            + (
                ", ".join(
                    f"{t['linear']:.3g} → {_pct(t['relative_difference'])} (bracket {100 * w:.2f} % wide)"
                    for t, w in zip(found, widths, strict=True)
                )
                or "no transition"
            )
        )
    return Claim(
        "i2",
        "inner-loop experiment; basis: the sampled linear loop against bisection in simulation",
        "each observer law's linear load-inertia stability boundary agrees with the boundary bisected in simulation",
        "; ".join(parts) + " (linear kg m² → simulation's difference)",
        f"every transition within ±{100 * limit:g} %, bisected to a bracket at most {100 * resolution:g} % wide",
        holds,
        values,
        basis="structural",  # exact sampling against simulation, whatever the parameters
        source="testbed",
    )


def _db(x: float | None, digits: int = 2) -> str:
    return "n/a" if x is None else f"{x:.{digits}f} dB"


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:+.2f} %"
