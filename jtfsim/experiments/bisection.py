"""Stability boundaries bracketed in simulation and halved there.

A `Bracket` is one boundary the linear loop predicts in a swept value (the load inertia, the
wall's stiffness), the two ends of its bracket and the verdicts of the runs that decide it.
`halve` runs both ends of every bracket, then halves each geometrically (the swept values span
decades) until it is `tolerance` wide, relative; every round runs all open brackets together on
the lockstep engine. The experiments build the brackets and the runs (`boundary_refinement`,
`contact_cases`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from jtfsim import assembly
from jtfsim.scenario import Scenario
from jtfsim.sim import lockstep


@dataclass
class Bracket:
    """One linear boundary and its bracket in simulation."""

    law: str
    scenario: Scenario
    linear: float
    becomes: str
    frequency_hz: float
    lo: float
    hi: float
    below: bool | None = None  # the simulated verdict below the boundary, once both ends disagree
    note: str = ""  # why the search closed without a boundary
    runs: int = 0
    verdicts: dict[float, bool | None] = field(default_factory=dict)  # the runs' verdicts that decide
    run_verdicts: dict[float, str | None] = field(default_factory=dict)  # the runs' own verdicts, beside them

    @property
    def open(self) -> bool:
        return self.below is not None and not self.note

    @property
    def simulation(self) -> float | None:
        """The bracket's geometric middle, once both ends' verdicts differ."""
        return math.sqrt(self.lo * self.hi) if self.open else None

    def to_json(self, verdicts: bool = False) -> dict[str, Any]:
        """The boundary as a report writes it; `verdicts`: with every run's point and verdicts."""
        sim = self.simulation
        out = {
            "becomes": self.becomes,
            "linear": self.linear,
            "dominant_frequency_hz": self.frequency_hz,
            "simulation": sim,
            "bracket": [self.lo, self.hi],
            "relative_difference": None if sim is None else sim / self.linear - 1,
            "runs": self.runs,
            "note": self.note,
        }
        if verdicts:
            out["verdicts"] = [[k, v] for k, v in sorted(self.verdicts.items())]
            out["run_verdicts"] = [[k, v] for k, v in sorted(self.run_verdicts.items())]
        return out


def _run(brackets: list[Bracket], points: list[float], setup: Callable[[Bracket, float], assembly.Setup]) -> list[bool | None]:
    """Each bracket's run at its point, in one batch: the verdicts, recorded on the brackets."""
    results = lockstep.run_batch([setup(b, x) for b, x in zip(brackets, points, strict=True)], keep_timeseries=False)
    out = []
    for b, x, result in zip(brackets, points, results, strict=True):
        metrics = getattr(result, "metrics", None)
        b.runs += 1
        b.verdicts[x] = None if metrics is None else metrics.stable
        b.run_verdicts[x] = None if metrics is None else metrics.verdict
        out.append(b.verdicts[x])
    return out


def halve(
    brackets: list[Bracket],
    setup: Callable[[Bracket, float], assembly.Setup],
    tolerance: float,
    point: str,
    directed: bool = False,
) -> None:
    """Halve every bracket in simulation until it is `tolerance` wide (relative).

    `setup(bracket, x)` is the run at the swept value x. The first round runs both ends: a bracket
    whose ends' verdicts are not both determined and different is closed with a note; `directed`:
    they must also differ as the linear loop says (stable below a boundary where the loop
    `becomes` unstable). A run whose verdict is undetermined closes its bracket with a note naming
    its point (`point`, a format for the value, e.g. "{:.6g} kg m^2").
    """
    ends = [(b, x) for b in brackets for x in (b.lo, b.hi)]
    _run([b for b, _ in ends], [x for _, x in ends], setup)
    for b in brackets:
        a, z = b.verdicts[b.lo], b.verdicts[b.hi]
        expected = (True, False) if b.becomes == "unstable" else (False, True)
        if directed and (a, z) != expected:
            b.note = f"bracket ends in simulation {a}, {z}; the linear loop says {expected[0]}, {expected[1]}"
        elif a is None or z is None or a == z:
            b.note = f"bracket ends not told apart in simulation ({a}, {z})"
        else:
            b.below = a
    while True:
        active = [b for b in brackets if b.open and b.hi / b.lo - 1 > tolerance]
        if not active:
            return
        mids = [math.sqrt(b.lo * b.hi) for b in active]
        for b, x, stable in zip(active, mids, _run(active, mids, setup), strict=True):
            if stable is None:
                b.note = f"undetermined verdict at {point.format(x)}"
            elif stable == b.below:
                b.lo = x
            else:
                b.hi = x
