"""Do the claims survive other plausible joints? Redraw every parameter the paper does not publish.

`RobustnessExperiment(n)` draws `n` seeded parameter sets, each parameter uniformly within
`RANGES` of its default (rotor inertia and damping, sensor stiffness and damping, actuator lag
and delay: ±30 %; the delay rounded to the physics step, which it must be a whole number of),
redesigns Q for each set (the H∞ designs through the design cache), runs the ramp and
dynamic-load experiments on it in worker processes, and reports, per claim, the fraction of
sets where it holds; ``robustness.csv`` has one row per set. The paper publishes the 7.2 kg
link and the two loads only, so those stay.
"""

from __future__ import annotations

import csv
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from jtfsim.experiments.section import Context, Section
from jtfsim.limits import Limits
from jtfsim.scenario import from_dict

# dotted key -> (low, high) factor on the default; docs/model.md §6 says why these
RANGES: dict[str, tuple[float, float]] = {
    "plant.rotor.inertia": (0.7, 1.3),
    "plant.rotor.damping": (0.7, 1.3),
    "plant.sensor.stiffness": (0.7, 1.3),
    "plant.sensor.damping": (0.7, 1.3),
    "actuator.time_constant_s": (0.7, 1.3),
    "actuator.delay_s": (0.7, 1.3),
}
SEED = 2024
DIGITS = 6  # significant digits of every drawn value: what robustness.csv shows reads back to what was run


def _rounded(value: float) -> float:
    """`value` to DIGITS significant digits (a delay of 6 steps is 0.0006, not 0.0006000000000000001)."""
    return float(f"{value:.{DIGITS}g}")


def _default(key: str) -> float:
    node: Any = from_dict({})
    for part in key.split("."):
        node = getattr(node, part)
    return float(node)


def draw(n: int, seed: int = SEED) -> list[dict[str, float]]:
    """`n` parameter sets, seeded; each delay on the physics-step grid (0.1 ms by default), every value
    to DIGITS significant digits."""
    rng = np.random.default_rng(seed)
    step = from_dict({}).simulation.timestep_s
    sets = []
    for _ in range(n):
        values = {key: _default(key) * float(rng.uniform(lo, hi)) for key, (lo, hi) in RANGES.items()}
        values["actuator.delay_s"] = round(values["actuator.delay_s"] / step) * step
        sets.append({key: _rounded(value) for key, value in values.items()})
    return sets


def claims_for(values: dict[str, float], quick: bool, limits: Limits) -> dict[str, bool]:
    """Which claims hold on one parameter set (the ramp and dynamic-load experiments)."""
    from jtfsim.experiments.dynamic import DynamicLoadExperiment
    from jtfsim.experiments.ramp import RampExperiment
    from jtfsim.experiments.reproduce import run_experiments

    rep = run_experiments((RampExperiment(), DynamicLoadExperiment()), quick=quick, overrides=values, limits=limits)
    return {c["id"]: c["holds"] is True for c in rep.summary["claims"]}


def _context():
    # fork: workers start at once, with everything imported; spawn where there is no fork
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    return multiprocessing.get_context(method)


class RobustnessExperiment:
    """The claims over `n` redrawn joints."""

    name = "robustness"
    scenario_files = ("ramp_disturbance_", "dynamic_load_")  # the ramp and dynamic-load experiments'

    def __init__(self, n: int, workers: int | None = None):
        self.n = n
        self.workers = workers or min(n, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)
        self.steps = (f"robustness, {n} parameter sets",)

    def run(self, context: Context) -> Section:
        sets = draw(self.n)
        # each set on top of the reproduction's own overrides
        jobs = [{**context.overrides, **values} for values in sets]
        quick = context.durations.ramp_s < 20.0
        with ProcessPoolExecutor(max_workers=max(1, self.workers), mp_context=_context()) as pool:
            outcomes = list(pool.map(claims_for, jobs, [quick] * len(jobs), [context.limits] * len(jobs)))
        context.done(self.steps[0])
        ids = sorted({claim for outcome in outcomes for claim in outcome})
        fractions = {claim: float(np.mean([o.get(claim, False) for o in outcomes])) for claim in ids}
        summary = {
            "robustness": {
                "sets": self.n,
                "seed": SEED,
                "ranges": {key: list(factors) for key, factors in RANGES.items()},
                "fraction_holding": fractions,
            }
        }
        return Section(self.name, {}, summary, [], {"sets": sets, "outcomes": outcomes})

    def report_lines(self, summary: dict[str, Any]) -> list[str]:
        rob = summary["robustness"]
        ranges = ", ".join(f"`{k}` ×{lo:g}–{hi:g}" for k, (lo, hi) in rob["ranges"].items())
        lines = [
            "## Robustness of the claims to the assumed parameters",
            "",
            f"{rob['sets']} parameter sets drawn (seed {rob['seed']}) uniformly over {ranges} of the defaults; "
            "Q redesigned for each, the ramp and dynamic-load experiments run on each. Fraction of the sets "
            "in which each claim holds (`robustness.csv`: one row per set):",
            "",
            "| claim | holds in |",
            "|---|---|",
        ]
        lines += [f"| ({claim}) | {100 * f:.0f} % |" for claim, f in rob["fraction_holding"].items()]
        return lines

    def figures(self, section: Section, sections: dict[str, Section]) -> dict:
        from jtfsim.plots import robustness as plots

        return {"fig_robustness": plots.claim_fractions(section.summary["robustness"]["fraction_holding"])}

    def write_files(self, section: Section, directory: Path) -> None:
        sets, outcomes = section.extra["sets"], section.extra["outcomes"]
        ids = sorted({claim for outcome in outcomes for claim in outcome})
        with open(directory / "robustness.csv", "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["set", *RANGES, *(f"holds_{c}" for c in ids)])
            for i, (values, outcome) in enumerate(zip(sets, outcomes, strict=True)):
                # the drawn values have DIGITS significant digits: written so, they read back exactly
                writer.writerow([i, *(f"{values[k]:.{DIGITS}g}" for k in RANGES), *(int(outcome.get(c, False)) for c in ids)])

    files_note = ("the claims over redrawn parameters: `robustness.csv`",)
