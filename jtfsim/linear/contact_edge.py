"""An operating point on a wall's edge: the loop is piecewise linear there, so each side is linearised on its own.

A unilateral wall (docs/contact.md) pushes only while the link is past it. With the link
exactly at the wall, no one linear model is right: a small motion one way is the free link's,
the other way the link on the spring k_e (and damper b_e). A centred difference across the edge
averages the two, a loop holding half the wall's stiffness that neither side has (MuJoCo's
`mjd_transitionFD` on `contact_wall`: k_e / 2 to 1e-5). So an operating point within
`wall_edge.REACH_RAD` of the wall is an edge: the MuJoCo loop (`jtfsim.linear.mechanism`) refuses it in
one line, and the analytic answers (`edge_sides`) give both sides, each linear: the free link
and the link with (k_e, b_e) on it (`jtfsim.linear.link_port.coupled_loop`). Stable only if
both sides are.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from jtfsim.controller import Realisation
from jtfsim.linear.link_port import coupled_loop
from jtfsim.linear.mechanism import start_angles
from jtfsim.linear.sampled import ClosedLoop
from jtfsim.linear.wall_edge import on_edge, refusal
from jtfsim.plant.parameters import joint_parameters
from jtfsim.scenario import Scenario


def start_angle(scenario: Scenario) -> float:
    """The link's angle at t = 0 in the analytic model: its reference then (the link undeflected)."""
    return start_angles(scenario)[0]


def starts_on_edge(scenario: Scenario) -> bool:
    """Whether the one-joint scenario's link starts on its wall's edge."""
    return scenario.chain is None and on_edge(scenario.environment, start_angle(scenario))


def refuse_edge(scenario: Scenario, entry: str) -> None:
    """Raise the one-line refusal where the scenario's link starts on its wall's edge."""
    from jtfsim.errors import JtfsimError

    if starts_on_edge(scenario):
        raise JtfsimError(refusal(entry, scenario.environment, start_angle(scenario)))


def _side(loop: ClosedLoop) -> dict[str, Any]:
    return {
        "stable": loop.stable,
        "max_pole_magnitude": loop.max_pole_magnitude,
        "dominant_frequency_hz": loop.dominant_frequency_hz,
        "growth_rate_per_s": loop.growth_rate_per_s,
    }


@dataclass(frozen=True)
class EdgeSides:
    """The two linear loops at a wall's edge: the free link and the link in contact (k_e, b_e on it)."""

    position_rad: float
    stiffness: float
    damping: float
    free: ClosedLoop
    in_contact: ClosedLoop

    @property
    def stable(self) -> bool:
        return self.free.stable and self.in_contact.stable

    @property
    def deciding(self) -> str:
        """The side whose largest pole is larger: the one a verdict of both rests on."""
        return "in_contact" if self.in_contact.max_pole_magnitude > self.free.max_pole_magnitude else "free"

    def loop(self) -> ClosedLoop:
        return self.in_contact if self.deciding == "in_contact" else self.free

    def to_json(self) -> dict[str, Any]:
        return {
            "position_rad": self.position_rad,
            "stiffness": self.stiffness,
            "damping": self.damping,
            "stable": self.stable,
            "deciding": self.deciding,
            "free": _side(self.free),
            "in_contact": _side(self.in_contact),
        }

    def message(self) -> str:
        def said(loop: ClosedLoop) -> str:
            mode = f"{loop.dominant_frequency_hz:.2f} Hz, {loop.growth_rate_per_s:+.4g} /s"
            return f"{'stable' if loop.stable else 'UNSTABLE'} ({mode})"

        return (
            f"the link starts on its wall's edge ({self.position_rad:g} rad), where the loop is piecewise linear: "
            f"free {said(self.free)}, in contact with k_e = {self.stiffness:g} N m/rad, b_e = {self.damping:g} "
            f"N m s/rad {said(self.in_contact)}; stable only if both are, the reported mode is the "
            f"{self.deciding.replace('_', '-')} side's; margins and load-inertia transitions are the free link's"
        )


def edge_sides(scenario: Scenario, realisation: Realisation) -> EdgeSides | None:
    """Both sides of the analytic loop where the scenario's link starts on its wall's edge (None elsewhere)."""
    if not starts_on_edge(scenario):
        return None
    wall = scenario.environment
    p = joint_parameters(scenario)
    return EdgeSides(
        wall.position_rad,
        wall.stiffness,
        wall.damping,
        free=coupled_loop(p, realisation, 0.0),
        in_contact=coupled_loop(p, realisation, wall.stiffness, wall.damping),
    )
