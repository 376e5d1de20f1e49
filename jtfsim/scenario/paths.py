"""Dotted key paths into plain scenario data: the one way to vary a scenario by name."""

from __future__ import annotations

from typing import Any

from jtfsim.errors import JtfsimError, one_line


def get_path(data: Any, dotted: str) -> Any:
    """The value at a dotted key path, or None where the path leads nowhere."""
    node = data
    for part in dotted.split("."):
        if not isinstance(node, dict):
            return None
        node = node.get(part)
    return node


# keys that are alternatives to each other: setting one to a value clears the other, so that
# `payload_radius: 0.3` over a file that gives `load_inertia` replaces it rather than clashing
ALTERNATIVES = {
    "plant.link.load_inertia": "plant.link.payload_radius",
    "plant.link.payload_radius": "plant.link.load_inertia",
}


def set_path(data: dict[str, Any], dotted: str, value: Any) -> None:
    """Set `value` at a dotted key path (``plant.link.load_inertia``), creating mappings on the way.

    A value for one of two alternatives (``ALTERNATIVES``: load_inertia or payload_radius)
    clears the other where it is set.
    """
    _set(data, dotted, value)
    other = ALTERNATIVES.get(dotted)
    if other is not None and value is not None:
        parent, _, last = other.rpartition(".")
        holder = get_path(data, parent)
        if isinstance(holder, dict) and holder.get(last) is not None:
            holder[last] = None


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    parts = dotted.split(".")
    node = data
    for part in parts[:-1]:
        child = node.get(part)
        if not isinstance(child, dict):
            child = {} if child is None or isinstance(child, str) else child
            if not isinstance(child, dict):
                raise JtfsimError(f"{one_line(dotted, 120)}: {one_line(part, 60)} is not a mapping")
            node[part] = child
        node = child
    node[parts[-1]] = value
