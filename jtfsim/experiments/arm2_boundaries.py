"""Where unity gain loses stability on the arm: the linear map and bisection in simulation.

Both joints run unity gain, the elbow held. Along the elbow angle (at `PAYLOAD_KG`) and along
the payload mass (arm stretched out, q2 = 0) the sampled linear loop's largest pole is
bisected to the unit circle; independently, simulations are bisected on the sign of joint
1's measured dominant-mode growth (a run that ends early counts as growing), starting from a
bracket one grid step either side of the linear transition, whose ends are checked first.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from jtfsim import assembly
from jtfsim.experiments.cases import load_case
from jtfsim.linear import mechanism as linear_mechanism
from jtfsim.sim import single

TOLERANCE = 0.03  # the testbed's reading: linear and simulated boundaries within 3 %
PAYLOAD_KG = 2.0  # the elbow boundary's payload
CAPACITY_KG = 3.0  # payloads up to this are searched (unity has no design range)
ELBOWS = np.linspace(0.0, 2.6, 27)
PAYLOADS = np.linspace(0.0, CAPACITY_KG, 31)
PROBE_S = 3.0
STEP = {"type": "step", "amplitude": 0.001, "time_s": 0.05}  # excites the loop's modes


# the torque feedback of each mapped form, set on the shipped H-infinity arm (None: as shipped)
FORMS = {"unity": "unity", "hinf": None, "hinf_disturbance": {"hinf": {"w1": "disturbance"}}}


def _scenario(overrides: dict, payload: float, elbow: float, duration: float, law: str = "unity"):
    values = {
        # unity has no design range; H-infinity keeps the shipped design range (capacity)
        "mechanism.payload": {"mass": payload, "capacity": CAPACITY_KG} if law == "unity" else {"mass": payload},
        "joints.1.reference": {"type": "sine", "amplitude": 0.0, "offset": elbow},
        "reference": STEP,
    }
    if FORMS[law] is not None:
        values["controller.torque_feedback"] = FORMS[law]
    stem = "arm2_horizontal_unity" if law == "unity" else "arm2_horizontal_hinf"
    return load_case(stem, duration, overrides, **values)


def linear_growth(overrides: dict, payload: float, elbow: float, law: str = "unity") -> float:
    """Growth rate [1/s] of the arm's dominant linear mode at (payload, elbow)."""
    arm_key = (repr(overrides), float(payload), law)
    key = (*arm_key, float(elbow))
    if key not in _GROWTH:
        if arm_key not in _ARMS:
            _ARMS.clear()  # the last payload's arm only: the callers sweep the elbow at one payload
            _ARMS[arm_key] = assembly.assemble(_scenario(overrides, payload, 0.0, 0.1, law))
        _GROWTH[key] = linear_mechanism.closed_loop(_ARMS[arm_key], (0.0, elbow)).growth_rate_per_s
    return _GROWTH[key]


# Within one `unity_boundaries` the maps, the axes and the bisections ask for the same points
# again, and for many elbow angles at one payload: the loop is linearised at the elbow it is
# given, and the elbow enters the scenario only through the reference, which the linearisation
# does not read, so the arm assembled for a payload serves every elbow at it (the same numbers,
# bit for bit, at a quarter less CPU). Emptied when the boundaries are found.
_ARMS: dict[tuple, assembly.Setup] = {}
_GROWTH: dict[tuple, float] = {}


def simulated_growth(overrides: dict, payload: float, elbow: float, duration: float) -> float:
    """Joint 1's measured dominant-mode growth [1/s] (inf: the run ended early)."""
    result = single.run(assembly.assemble(_scenario(overrides, payload, elbow, duration)))
    metrics = result.joint_metrics[0]
    if metrics.diverged:
        return math.inf
    if metrics.dominant_mode is not None:
        return metrics.dominant_mode.growth_rate_per_s
    return metrics.growth_rate_per_s if metrics.growth_rate_per_s is not None else -math.inf


def _bisect(grows, lo: float, hi: float, iterations: int) -> float | None:
    """The point between lo and hi where grows() changes sign (None if the ends agree)."""
    g_lo, g_hi = grows(lo) > 0, grows(hi) > 0
    if g_lo == g_hi:
        return None
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if (grows(mid) > 0) == g_lo:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _along(name: str, grid: np.ndarray, linear, simulated, iterations: int) -> dict[str, Any]:
    growth = [linear(x) for x in grid]
    crossing = next((i for i in range(len(grid) - 1) if (growth[i] > 0) != (growth[i + 1] > 0)), None)
    out: dict[str, Any] = {"axis": name, "grid": grid.tolist(), "linear_growth_per_s": growth}
    if crossing is None:
        return out | {"linear": None, "simulated": None}
    lo, hi = float(grid[crossing]), float(grid[crossing + 1])
    out["linear"] = _bisect(linear, lo, hi, 30)
    out["becomes"] = "unstable" if growth[crossing + 1] > 0 else "stable"
    out["simulated"] = _bisect(simulated, lo, hi, iterations)
    if out["simulated"] is not None:
        out["relative_difference"] = abs(out["simulated"] - out["linear"]) / abs(out["linear"])
    return out


def unity_boundaries(overrides: dict, quick: bool) -> dict[str, Any]:
    """Unity's boundaries along the elbow angle and the payload: linear, simulated, and the map."""
    try:
        return _unity_boundaries(overrides, quick)
    finally:
        _ARMS.clear()
        _GROWTH.clear()


def _unity_boundaries(overrides: dict, quick: bool) -> dict[str, Any]:
    duration = 2.0 if quick else PROBE_S
    iterations = 6 if quick else 9
    elbow = _along(
        "elbow_rad",
        ELBOWS,
        lambda q2: linear_growth(overrides, PAYLOAD_KG, q2),
        lambda q2: simulated_growth(overrides, PAYLOAD_KG, q2, duration),
        iterations,
    )
    payload = _along(
        "payload_kg",
        PAYLOADS,
        lambda p: linear_growth(overrides, p, 0.0),
        lambda p: simulated_growth(overrides, p, 0.0, duration),
        iterations,
    )
    elbows, payloads = ELBOWS[::2], PAYLOADS[::5]
    grid = [[linear_growth(overrides, float(p), float(q2)) for q2 in elbows] for p in payloads]
    # H-infinity over its design range (payload up to the shipped scenario's capacity)
    capacity = _scenario(overrides, 0.0, 0.0, 0.1, "hinf").chain.payload.capacity
    hinf_payloads = np.linspace(0.0, capacity, 5)
    maps = {}
    for law in ("hinf", "hinf_disturbance"):
        grown = [[linear_growth(overrides, float(p), float(q2), law) for q2 in elbows] for p in hinf_payloads]
        maps[f"{law}_map"] = {
            "elbow_rad": elbows.tolist(),
            "payload_kg": hinf_payloads.tolist(),
            "linear_growth_per_s": grown,
            "stable_fraction": float(np.mean(np.asarray(grown) < 0)),
        }
    return {
        **maps,
        "step": STEP,
        "payload_for_elbow_kg": PAYLOAD_KG,
        "elbow": elbow,
        "payload": payload,
        "map": {"elbow_rad": elbows.tolist(), "payload_kg": payloads.tolist(), "linear_growth_per_s": grid},
        "tolerance": TOLERANCE,
        "probe_s": duration,
    }


def agree(bounds: dict[str, Any]) -> bool:
    """Both boundaries found, linear and simulated within TOLERANCE."""
    return all(bounds[k].get("relative_difference", math.inf) <= TOLERANCE for k in ("elbow", "payload"))


def claim_text(bounds: dict[str, Any]) -> str:
    parts = []
    for key, unit, what in (("elbow", "rad", f"elbow angle at {bounds['payload_for_elbow_kg']:g} kg"), ("payload", "kg", "payload at q2 = 0")):
        b = bounds[key]
        if b.get("linear") is None or b.get("simulated") is None:
            parts.append(f"{what}: no boundary found")
        else:
            parts.append(
                f"{what}: linear {b['linear']:.4g} {unit}, simulated {b['simulated']:.4g} {unit} "
                f"({100 * b['relative_difference']:.2f} % apart)"
            )
    return "; ".join(parts)
