"""Dotted key paths into plain scenario data: the one way to vary a scenario by name."""

from __future__ import annotations

from typing import Any

from jtfsim.errors import JtfsimError, one_line


def get_path(data: Any, dotted: str) -> Any:
    """The value at a dotted key path (a number indexes a list: ``joints.1.reference``), or None
    where the path leads nowhere."""
    node = data
    for part in dotted.split("."):
        if isinstance(node, list) and part.isdigit():
            node = node[int(part)] if int(part) < len(node) else None
        elif isinstance(node, dict):
            node = node.get(part)
        else:
            return None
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
        if isinstance(node, list):  # a list entry by its index (mechanism.links.0, joints.1)
            node = _entry(node, part, dotted)
            continue
        child = node.get(part)
        if isinstance(child, list):
            node = child
            continue
        if not isinstance(child, dict):
            child = {} if child is None or isinstance(child, str) else child
            if not isinstance(child, dict):
                raise JtfsimError(f"{one_line(dotted, 120)}: {one_line(part, 60)} is not a mapping")
            node[part] = child
        node = child
    if isinstance(node, list):
        _entry(node, parts[-1], dotted)
        node[int(parts[-1])] = value
    else:
        node[parts[-1]] = value


def _entry(items: list, part: str, dotted: str) -> Any:
    """The list entry `part` names (a mapping made of an empty slot), or a one-line JtfsimError."""
    if not part.isdigit() or int(part) >= len(items):
        raise JtfsimError(f"{one_line(dotted, 120)}: {one_line(part, 60)} is not an index below {len(items)}")
    if items[int(part)] is None:
        items[int(part)] = {}
    return items[int(part)]
