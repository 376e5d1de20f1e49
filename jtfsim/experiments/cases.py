"""The runs every experiment is made of: shipped scenarios with the reproduction's overrides."""

from __future__ import annotations

import functools
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

from jtfsim import assembly, scenario
from jtfsim.controller import DiscreteFilter
from jtfsim.errors import JtfsimError
from jtfsim.estimation import spectral
from jtfsim.files import resources
from jtfsim.limits import Limits, check_scenario
from jtfsim.scenario import Scenario
from jtfsim.sim import single
from jtfsim.sim.result import RunResult

COHERENCE_MIN = 0.9  # estimates are compared with models only where the coherence exceeds this
Key = TypeVar("Key", bound=Hashable)


@dataclass
class Durations:
    ramp_s: float
    dynamic_s: float
    identification_s: float


FULL = Durations(ramp_s=20.0, dynamic_s=6.0, identification_s=20.0)
QUICK = Durations(ramp_s=6.0, dynamic_s=6.0, identification_s=6.0)  # dynamic runs are cheap


@dataclass
class Case:
    """One simulated case with what was estimated from it."""

    scenario: Scenario
    q: DiscreteFilter
    result: RunResult
    estimates: dict[str, spectral.FrequencyResponseEstimate] = field(default_factory=dict)
    models: dict[str, np.ndarray] = field(default_factory=dict)


def load_case(stem: str, duration_s: float, overrides: dict | None = None, **values) -> Scenario:
    """A shipped scenario file with its duration, the reproduction's overrides and `values` set (dotted keys)."""
    # with_values copies the data it is given: the parsed file is shared, never changed
    return scenario.with_values(_shipped(stem), {"duration_s": duration_s, **(overrides or {}), **values})


@functools.lru_cache(maxsize=64)
def _shipped(stem: str) -> dict:
    """A shipped scenario file as plain data, parsed once per process (an experiment loads its
    files hundreds of times: a bisection's every probe, a map's every point)."""
    return scenario.read_yaml(resources.scenario_file(stem))


def check_limits(scenario_files: set[str], durations: Durations, overrides: dict, limits: Limits) -> None:
    """Refuse, before any run, overrides that take a scenario built from these shipped files over
    the run limits (`jtfsim.limits`). Each file is checked at the longest run an experiment
    makes of it unless the overrides set the duration: the durations' longest, or the 10 s of a
    boundary bisection probe (`jtfsim.sweep.spec.BISECTION_SET`)."""
    longest = max(durations.ramp_s, durations.dynamic_s, durations.identification_s, 10.0)
    for stem in resources.scenario_stems():
        if any(stem == f or (f.endswith("_") and stem.startswith(f)) for f in scenario_files):
            check_scenario(load_case(stem, longest, overrides), limits, where=f"{stem} with the overrides")


def run_case(scen: Scenario) -> Case:
    """Compile and simulate one scenario."""
    compiled = assembly.assemble(scen)
    return Case(scen, compiled.torque_filter, single.run(compiled))


def design_refusal(scen: Scenario) -> str | None:
    """Why `scen`'s torque filter cannot be had: its H-inf design refused (by the design's own check
    of its loads, or infeasible), the refusal's one line; None when it is designed or fixed."""
    try:
        assembly.torque_filter(scen)
    except JtfsimError as err:
        return str(err)
    return None


def run_designed(
    scenarios: dict[Key, Scenario], run: Callable[[Scenario], Case] = run_case
) -> tuple[dict[Key, Case], dict[Key, str]]:
    """Each scenario run (`run`) but those whose H-inf design is refused: the cases, and the
    refused ones' reasons (`design_refusal`). A refused design fails the claims computed on its
    case (`jtfsim.experiments.claims.with_refusals`) and the reproduction goes on."""
    cases, refused = {}, {}
    for key, scen in scenarios.items():
        if (why := design_refusal(scen)) is not None:
            refused[key] = why
        else:
            cases[key] = run(scen)
    return cases, refused


def finite(x: float) -> float | None:
    """JSON has no NaN: a comparison over no bins is reported as null."""
    return float(x) if np.isfinite(x) else None


def model_grid(scen: Scenario) -> np.ndarray:
    """Log frequency grid for model curves: 0.2 Hz to just below Nyquist."""
    return np.geomspace(0.2, 0.499 * scen.controller.rate_hz, 600)


def yes(flag: bool | None) -> str:
    """A claim's verdict in a report: yes, no, or not evaluated (None: no data for its criterion)."""
    return "not evaluated" if flag is None else "yes" if flag else "**no**"
