"""Tagged unions of scenario models, told apart by the value's form so that errors name one member.

pydantic tries every member of a plain union and reports them all; a discriminator picks
the one member the value's form asks for (a name, the keys it has, its `type`), and errors
name that member's field. Tags are "Named" and the class names, which
`describe_validation_error` drops from locations.
"""

from __future__ import annotations

import functools
import operator
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Discriminator, Tag

# the literal names of a union -> the message listing all its forms (names and mappings), so that
# an error on a mistyped name can list the mapping forms too
FORMS: dict[frozenset[str], str] = {}


def one_of(message: str, names: tuple[str, ...], *models: type[BaseModel], keys: dict[str, str], other=None):
    """A union of literal names and models, told apart by the value's form: a name, or the keys it has.

    Tags are "Named" and the class names (dropped from error locations); `other` is the form
    of a mapping with none of `keys`.
    """

    def pick(value: Any) -> str | None:
        if isinstance(value, BaseModel):
            return type(value).__name__
        if isinstance(value, str):
            return "Named" if names else None
        if isinstance(value, dict):
            return next((form for key, form in keys.items() if key in value), other)
        return None  # pydantic then reports that no form matched

    tagged = [Annotated[m, Tag(m.__name__)] for m in models]
    if names:
        FORMS[frozenset(names)] = message
        tagged.insert(0, Annotated[Literal[names], Tag("Named")])
    members = functools.reduce(operator.or_, tagged)
    return Annotated[members, Discriminator(pick, custom_error_type="form", custom_error_message=message)]


def by_type(*models: type[BaseModel]) -> Any:
    """Union of models told apart by their `type` key; tags are class names (dropped from errors)."""
    names = {m.model_fields["type"].annotation.__args__[0]: m.__name__ for m in models}

    def pick(value: Any) -> str | None:
        if isinstance(value, BaseModel):
            return type(value).__name__
        kind = value.get("type") if isinstance(value, dict) else None
        return names.get(kind) if isinstance(kind, str) else None

    members = functools.reduce(operator.or_, (Annotated[m, Tag(m.__name__)] for m in models))
    return Annotated[
        members,
        Discriminator(
            pick,
            custom_error_type="unknown_type",
            custom_error_message=f"type must be one of {sorted(names)}",
        ),
    ]
