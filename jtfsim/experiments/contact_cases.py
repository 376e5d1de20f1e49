"""The runs of the contact experiment: the link pressed into its wall, and driven into it.

`pressed`: the rotor's reference rises at a constant rate over `RISE_S` from the wall's angle
and then holds, so the link presses into the wall with about `PRELOAD_NM` whatever k_e (the
penetration is chosen from the series stiffness k_e k_s / (k_e + k_s)); a step of 1 % of the
hold at `STEP_S` then excites the loop's modes while the contact stays loaded, and the run's
verdict (`growth_verdict`) says whether the loop in contact is stable.
`driven`: the link starts `approach_rad` off the wall, its rotor's reference a ramp at the
impact speed that stops at the wall's angle plus a hold depth, so the link strikes the wall at
that speed and is then held against it.
"""

from __future__ import annotations

from jtfsim import assembly
from jtfsim.experiments.bisection import Bracket, halve
from jtfsim.scenario import Scenario

PRELOAD_NM = 40.0  # the contact force the pressed run holds (well inside the 150 N m limit)
RISE_S = 0.3
STEP_S = 0.5
STEP_FRACTION = 0.01
GROWTH_TOLERANCE_PER_S = 0.02  # the verdict's tolerance in these runs (the sweeps' bisection uses the same)


def series_stiffness(scenario: Scenario, stiffness: float) -> float:
    """The wall and the torque sensor in series, as the rotor feels them [N m/rad]."""
    k_s = scenario.plant.sensor.stiffness
    return stiffness * k_s / (stiffness + k_s)


def pressed(base: Scenario, stiffness: float, duration_s: float) -> Scenario:
    """`base` (a wall scenario) with k_e = `stiffness`, its link pressed into the wall, then a step."""
    wall = base.environment
    sign = 1.0 if wall.side == "positive" else -1.0
    depth = sign * PRELOAD_NM / series_stiffness(base, stiffness)
    rate = depth / RISE_S
    return base.with_values({
        "duration_s": duration_s,
        "environment.stiffness": float(stiffness),
        "disturbance": {"type": "none"},
        "stability.growth_threshold_per_s": GROWTH_TOLERANCE_PER_S,
        "reference": {"type": "sum", "terms": [
            {"type": "ramp", "rate": rate, "start_s": 0.0},
            {"type": "ramp", "rate": -rate, "start_s": RISE_S},
            {"type": "step", "amplitude": STEP_FRACTION * depth, "time_s": STEP_S},
            {"type": "sine", "amplitude": 0.0, "offset": wall.position_rad},
        ]},
    })


def driven(base: Scenario, stiffness: float, speed_rad_s: float, approach_rad: float, hold_nm: float,
           duration_s: float) -> Scenario:
    """`base` with the link started `approach_rad` off the wall and driven into it at `speed_rad_s`."""
    wall = base.environment
    sign = 1.0 if wall.side == "positive" else -1.0
    start = wall.position_rad - sign * approach_rad
    travel = approach_rad + hold_nm / series_stiffness(base, stiffness)
    stop = travel / speed_rad_s
    return base.with_values({
        "duration_s": duration_s,
        "environment.stiffness": float(stiffness),
        "disturbance": {"type": "none"},
        "reference": {"type": "sum", "terms": [
            {"type": "ramp", "rate": sign * speed_rad_s, "start_s": 0.0},
            {"type": "ramp", "rate": -sign * speed_rad_s, "start_s": stop},
            {"type": "sine", "amplitude": 0.0, "offset": start},
        ]},
    })


def growth_verdict(metrics) -> bool | None:
    """Stable (True), unstable (False) or undetermined (None): the run's own verdict, whose worst
    estimate decides (the slowest mode of the free response after the step, the dominant free
    mode and the envelope, each with its interval; tolerance `GROWTH_TOLERANCE_PER_S`)."""
    return None if metrics is None else metrics.stable


def refine(searches: list[Bracket], resolution: float, duration_s: float) -> None:
    """Bisect every search's bracket in k_e on the pressed run until it is `resolution` wide
    (relative); a search whose ends do not disagree as the linear loop says is closed with a note."""
    halve(searches, lambda s, k: assembly.assemble(pressed(s.scenario, k, duration_s)), resolution,
          "k_e = {:.6g} N m/rad", directed=True)
