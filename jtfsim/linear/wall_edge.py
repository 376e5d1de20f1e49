"""Where a link stands against its wall: past it, clear of it, or on its edge (within `REACH_RAD`).

The geometry `jtfsim.linear.mechanism` refuses an edge by and `jtfsim.linear.contact_edge`
answers it by (docs/contact.md, "At the wall's edge"). No imports: both sides use it.
"""

from __future__ import annotations

REACH_RAD = 1e-6  # a point this close to the wall is its edge: mechanism.FD_EPSILON's difference crosses it


def penetration(environment, link_angle: float) -> float | None:
    """How far the link at `link_angle` is past its wall [rad] (negative: clear of it); None without a wall."""
    if environment.type != "wall":
        return None
    past = link_angle - environment.position_rad
    return past if environment.side == "positive" else -past


def on_edge(environment, link_angle: float, reach: float = REACH_RAD) -> bool:
    """Whether the link at `link_angle` is within `reach` of its wall, where the loop is two loops."""
    depth = penetration(environment, link_angle)
    return depth is not None and abs(depth) <= reach


def refusal(entry: str, environment, link_angle: float, instead: str = "`jtfsim analyze` reports both sides") -> str:
    """The one-line reason `entry` gives no linear model at the wall's edge, and what does (`instead`)."""
    return (
        f"{entry}: the link starts on its wall's edge (link angle {link_angle:.6g} rad, environment.position_rad "
        f"{environment.position_rad:g} rad), where the loop is piecewise linear (free one way, k_e = "
        f"{environment.stiffness:g} N m/rad the other) and no one linear model holds; {instead}, "
        "or start the link off the wall (reference) or into it"
    )
