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


def between(low: float, high: float, unit: str = "") -> type:
    """A float from `low` to `high` inclusive: the physically meaningful range of one quantity
    (docs/model.md §7, "Bounds"), so that no value that passes validation overflows a later stage."""
    return Annotated[float, Field(ge=low, le=high)]


# the ranges the quantities share (docs/model.md §7): far beyond any joint jtfsim models, far
# inside what float arithmetic, MuJoCo and the filter designs take
INERTIA_RANGE = (1e-6, 1e4)  # kg m^2
INERTIA = between(*INERTIA_RANGE)
MASS = between(1e-3, 1e4)  # kg
FREQUENCY = between(1e-3, 1e6)  # Hz
TIME = between(0.0, 1e6)  # s, an instant or span of a run's signals
ANGLE = between(-1e3, 1e3)  # rad
TORQUE = between(-1e6, 1e6)  # N m
GAIN = between(-1e6, 1e6)  # a dimensionless gain
WEIGHT_GAIN = between(1e-6, 1e6)  # a positive gain of an H-infinity weight
