"""Scenarios: the typed, validated description of one simulation, and the one way to vary it.

Everything downstream takes a `Scenario` (frozen, fully resolved); plain data becomes one
only through `from_dict` / `load` / `with_values`, which raise a one-line `JtfsimError`.
"""

from jtfsim.scenario.effects import *  # noqa: F403 - the effect sections too
from jtfsim.scenario.effects import __all__ as _effects
from jtfsim.scenario.loading import (
    apply_overrides,
    json_schema,
    load,
    parse_mapping,
    parse_overrides,
    read_yaml,
)
from jtfsim.scenario.paths import set_path
from jtfsim.scenario.schema import Scenario, describe_validation_error, from_dict, with_values
from jtfsim.scenario.sections import *  # noqa: F403 - the section models are part of the schema's API
from jtfsim.scenario.sections import __all__ as _sections

__all__ = [
    "Scenario",
    "apply_overrides",
    "describe_validation_error",
    "from_dict",
    "json_schema",
    "load",
    "parse_mapping",
    "parse_overrides",
    "read_yaml",
    "set_path",
    "with_values",
    *_sections,
    *(name for name in _effects if name not in _sections),
]
