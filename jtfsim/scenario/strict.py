"""The base of every scenario section, and the number types the sections share."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class Strict(BaseModel):
    """Base for every scenario section: unknown keys are errors, numbers are finite numbers.

    Strict types: no string, bool or float-to-int coercion (an int is still a float).
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)
