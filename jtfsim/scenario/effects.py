"""The scenario sections of plant effects (``plant.effects``), each built by jtfsim.plant.effects.

Physics beyond the nominal joint; every effect is off unless listed, so a scenario without
``plant.effects`` is the nominal joint.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from jtfsim.scenario.strict import INERTIA, Strict
from jtfsim.scenario.unions import by_type


class Armature(Strict):
    """Reflected inertia on the rotor joint (MuJoCo's native joint armature: exact, linear)."""

    type: Literal["armature"]
    inertia: INERTIA = Field(description="added to the rotor's inertia about its axis [kg m^2]")


# a new effect adds its model to this union (and its builder to jtfsim.plant.effects.BUILDERS)
PlantEffect = by_type(Armature)
