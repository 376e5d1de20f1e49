"""The cases of a sweep: every grid point and Monte Carlo draw, each validated once into a Scenario."""

from __future__ import annotations

import hashlib
import itertools
import math
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from jtfsim import scenario as sc
from jtfsim.errors import JtfsimError
from jtfsim.sweep.spec import Range, SweepFile, canonical, with_overrides

Item = tuple[str, sc.Scenario]  # (case key, validated scenario): what executors run


@dataclass(frozen=True)
class Case:
    """One scenario of a sweep: where it sits in the grid, its scenario and its key."""

    index: int
    values: dict[str, Any]  # swept key -> value
    scenario: sc.Scenario | None  # None: the case's data does not validate (see `invalid`)
    key: str  # hash of the resolved scenario (of the raw data if it does not validate)
    invalid: str | None = None  # why the scenario does not validate

    @property
    def item(self) -> Item:
        """What an executor runs."""
        assert self.scenario is not None, self.invalid
        return self.key, self.scenario


def make_case(index: int, values: dict[str, Any], data: dict[str, Any]) -> Case:
    """Validate a case's scenario; an invalid one is kept, with its error, as a failed case.

    A misspelt key is a mistake in the sweep file, not a bad case: JtfsimError.
    """
    try:
        scenario = sc.Scenario.model_validate(data)
    except ValidationError as err:
        if err.errors()[0]["type"] == "extra_forbidden":
            raise JtfsimError(sc.describe_validation_error(err)) from None
        digest = hashlib.sha256(canonical(data).encode()).hexdigest()[:16]
        return Case(index, values, None, f"invalid-{digest}", sc.describe_validation_error(err))
    return Case(index, values, scenario, scenario.digest())


def varied(scenario: sc.Scenario, values: dict[str, Any]) -> Case:
    """A case of `scenario` with dotted-key values set (bisection and probe runs)."""
    return make_case(-1, {}, with_overrides(scenario.to_dict(), values))


def count(spec: SweepFile) -> int:
    """The number of cases `expand` makes, counted without making them."""
    sizes = [values.num if isinstance(values, Range) else len(values) for values in spec.grid.values()]
    return math.prod(sizes) * (spec.monte_carlo.samples if spec.monte_carlo else 1)


def expand(spec: SweepFile, base: dict[str, Any]) -> list[Case]:
    """Every case of the sweep, grid order (first key slowest), Monte Carlo samples innermost."""
    axes = [
        (key, values.values() if isinstance(values, Range) else values) for key, values in spec.grid.items()
    ]
    draws = spec.monte_carlo.draws() if spec.monte_carlo else [{}]
    cases = []
    for point in itertools.product(*(values for _, values in axes)):
        grid_values = dict(zip((key for key, _ in axes), point, strict=True))
        for draw in draws:
            values = {**grid_values, **draw}
            try:
                cases.append(make_case(len(cases), values, with_overrides(base, values)))
            except JtfsimError as err:
                raise JtfsimError(f"grid: case {values}: {err}") from None
    if cases and all(c.invalid for c in cases):
        raise JtfsimError(f"grid: no case is a valid scenario; case 0 {cases[0].values}: {cases[0].invalid}")
    return cases
