"""Load-inertia stability boundaries of a law: the sampled loop's, each refined by bisection in simulation.

The linear transitions come from `jtfsim.linear.sampled.critical_load_inertias`; each is bracketed
at +-`bracket` around the prediction and halved in simulation (the sweeps' bisection scenario,
`jtfsim.sweep.spec.BISECTION_SET`: a small step excites the mode once and the fitted growth rate
decides) until the bracket is `tolerance` wide (`bisection.halve`).
"""

from __future__ import annotations

from jtfsim import assembly
from jtfsim.experiments.bisection import Bracket, halve
from jtfsim.linear.sampled import critical_load_inertias
from jtfsim.scenario import Scenario
from jtfsim.sweep.spec import BISECTION_SET

AXIS = "plant.link.load_inertia"


def _probe(search: Bracket, inertia: float) -> assembly.Setup:
    return assembly.assemble(search.scenario.with_values({**BISECTION_SET, AXIS: inertia}))


def refine(
    laws: dict[str, Scenario],
    lo: float = 0.05,
    hi: float = 5.0,
    bracket: float = 0.08,
    tolerance: float = 0.005,
) -> dict[str, list[Bracket]]:
    """Every law's linear transitions in [lo, hi], each refined in simulation."""
    searches: dict[str, list[Bracket]] = {}
    for name, scen in laws.items():
        compiled = assembly.assemble(scen)
        found = critical_load_inertias(scen, None, lo, hi, 60, law=compiled.law)
        searches[name] = [
            Bracket(name, scen, t.load_inertia, t.becomes, t.dominant_frequency_hz,
                    t.load_inertia * (1 - bracket), t.load_inertia * (1 + bracket))
            for t in found
        ]
    halve([s for group in searches.values() for s in group], _probe, tolerance, "{:.6g} kg m^2")
    return searches
