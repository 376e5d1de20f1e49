"""Scenario files: read YAML, apply ``--set key.path=value`` overrides, validate; the JSON Schema."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

from jtfsim.errors import JtfsimError
from jtfsim.scenario.paths import set_path
from jtfsim.scenario.schema import Scenario, from_dict

# libyaml's parser where PyYAML was built with it: the same documents, parsed ten times faster
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping from a file, as plain data."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise JtfsimError(f"{path}: cannot read scenario file ({err.strerror})") from None
    try:
        data = yaml.load(text, Loader=_LOADER)
    except yaml.YAMLError as err:
        raise JtfsimError(f"{path}: not valid YAML ({str(err).splitlines()[0]})") from None
    return {} if data is None else data


def parse_overrides(overrides: list[str]) -> dict[str, Any]:
    """``key.path=value`` strings as {dotted key: value} (values parsed as YAML)."""
    parsed = {}
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise JtfsimError(f"--set {item!r}: expected key.path=value")
        parsed[key] = yaml.safe_load(raw)
    return parsed


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Return a copy of `data` with `key.path=value` overrides applied (values parsed as YAML)."""
    data = copy.deepcopy(data)
    for key, value in parse_overrides(overrides).items():
        set_path(data, key, value)
    return data


def load(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Load, override and validate a scenario file."""
    return from_dict(apply_overrides(read_yaml(path), overrides or []))


def json_schema() -> dict[str, Any]:
    """JSON Schema of scenario files, for editors."""
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "jtfsim scenario"
    return schema
