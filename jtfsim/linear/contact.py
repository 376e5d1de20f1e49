"""The link in sustained contact with its wall: the sampled loop there, and its stability boundaries in k_e.

The loop is the one-joint mechanism's sampled loop from MuJoCo's linearised step
(`jtfsim.linear.mechanism`), linearised with the link pressed `PRESS_RAD` into the wall: the
wall's row is active, so the step's Jacobian holds it as the spring k_e and damper b_e it
renders (jtfsim.plant.environment), with the added inertia, exactly as the simulation steps
it. The boundaries are where the largest pole magnitude crosses 1 along log k_e: a grid,
then Brent's method on each sign change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from jtfsim.errors import JtfsimError
from jtfsim.linear.mechanism import MechanismLoop, closed_loop, start_angles
from jtfsim.plant.mjcf import build

PRESS_RAD = 1e-3  # how far the linearisation presses the link into the wall (any depth: the row is linear)
AXIS = "environment.stiffness"


def _with_values(setup, values: dict):
    """The compiled setup with scenario `values` set and its model rebuilt (the law, filters and start state kept)."""
    scenario = setup.scenario.with_values(values)
    return replace(setup, scenario=scenario, mechanism=build(scenario))


def with_stiffness(setup, stiffness: float):
    """The compiled setup with its wall's k_e replaced."""
    return _with_values(setup, {AXIS: float(stiffness)})


def in_contact(setup) -> tuple[float, ...]:
    """The rotor angle that puts the undeflected link `PRESS_RAD` into the wall."""
    wall = setup.scenario.environment
    if wall.type != "wall":
        raise JtfsimError(f"environment.type: the contact loop needs a wall, not {wall.type!r}")
    sign = 1.0 if wall.side == "positive" else -1.0
    return (wall.position_rad + sign * PRESS_RAD,)


def contact_loop(setup) -> MechanismLoop:
    """Poles and dominant mode of the sampled loop with the link in sustained contact."""
    return closed_loop(setup, in_contact(setup))


def without_wall(setup):
    """The compiled setup with its environment removed."""
    return _with_values(setup, {"environment": {"type": "none"}})


def free_loop(setup) -> MechanismLoop:
    """The same loop off the wall: the link at its start angle with the wall taken away, exactly the
    free side even where the link starts on the wall's edge (which the N-joint loop refuses)."""
    return closed_loop(without_wall(setup), start_angles(setup.scenario))


@dataclass(frozen=True)
class StiffnessTransition:
    """A wall stiffness where the loop in contact changes stability."""

    stiffness: float  # k_e [N m/rad]
    becomes: str  # "unstable" or "stable" above it
    dominant_frequency_hz: float


def stiffness_boundaries(
    setup, lo: float = 1e2, hi: float = 1e9, n: int = 57, rtol: float = 1e-5
) -> list[StiffnessTransition]:
    """Every stability transition of the loop in contact for k_e in [lo, hi] (a log grid of `n` points).

    Transitions closer than one grid step that cancel are missed (a finer grid finds them).
    """
    from scipy import optimize

    if not 0 < lo < hi:
        raise JtfsimError(f"stiffness range [{lo:g}, {hi:g}] must satisfy 0 < lo < hi")

    def margin(log_k: float) -> float:
        return contact_loop(with_stiffness(setup, math.exp(log_k))).max_pole_magnitude - 1.0

    grid = np.geomspace(lo, hi, n)
    values = [margin(math.log(k)) for k in grid]
    out = []
    for a, b, va, vb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
        if (va < 0) == (vb < 0):
            continue
        k = math.exp(optimize.brentq(margin, math.log(a), math.log(b), xtol=rtol))
        mode = contact_loop(with_stiffness(setup, k * (1 + 10 * rtol) if va < 0 else k * (1 - 10 * rtol)))
        out.append(StiffnessTransition(float(k), "unstable" if va < 0 else "stable", mode.dominant_frequency_hz))
    return out
