"""The `arm` section: a planar two-link direct-drive arm of two of this testbed's joints.

With `arm` set, the scenario describes the arm of `models/arm2.xml`: each joint is the
rotor, cruciform sensor and actuator of `plant.rotor`, `plant.sensor`, `actuator` and
`controller` (one law per joint at the common control rate); `plant.link` is not used (the
links are here). Joint 1 (shoulder) follows `reference`, joint 2 (elbow) `arm.elbow_reference`;
each is a rotor angle relative to its stator, and the arm starts on them. The geometry and
the load-inertia ranges each joint's torque filter is designed for are in docs/model.md §10.

The ranges are resolved here in closed form (everything outboard of a joint's sensor, the
other joint held rigid), so the resolved scenario records what the designs used; a test
checks them against MuJoCo's mass matrix.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, model_validator

from jtfsim.scenario import strict as q
from jtfsim.scenario.sections import Reference, SineRef
from jtfsim.scenario.strict import Strict

PAYLOAD_RADIUS_M = 0.03  # the tip payload is a solid sphere of this radius (its own inertia 2/5 m r^2)
RANGE_GRID = 721  # elbow angles the joint-1 range is taken over (cos q2 is monotone between them)


class ArmLink(Strict):
    length: q.between(0.01, 10.0) = Field(description="axis to the next axis (or the tip) [m]")
    mass: q.MASS = Field(description="the link's own mass [kg]")
    com: q.between(0.0, 10.0) = Field(description="axis to the link's centre of mass, along the link [m]")
    inertia: q.between(1e-9, 1e4) = Field(description="inertia about its centre of mass, normal to the plane [kg m^2]")


class Payload(Strict):
    mass: q.between(0.0, 1e3) = Field(0.0, description="point payload at the tip [kg]")
    pick_up_s: q.TIME | None = Field(
        None, description="the tip carries nothing until this time, then `mass` (a pick-up); None: from the start"
    )
    capacity: q.between(0.0, 1e3) = Field(
        2.0, description="largest payload the torque filters are designed for [kg]"
    )


# assumed (docs/model.md §10): aluminium links of a small direct-drive arm, 0.35 m and 0.30 m
UPPER = ArmLink(length=0.35, mass=2.0, com=0.175, inertia=0.0204)
FORE = ArmLink(length=0.30, mass=1.5, com=0.15, inertia=0.01125)


class Arm(Strict):
    plane: Literal["vertical", "horizontal"] = Field(
        "horizontal", description="vertical: gravity acts on both joints; horizontal: gravity along the axes"
    )
    upper: ArmLink = Field(UPPER, description="link 1; a key left out keeps its default")
    elbow_mass: q.MASS = Field(3.0, description="the elbow motor (stator and rotor) at the end of link 1 [kg]")
    fore: ArmLink = Field(FORE, description="link 2; a key left out keeps its default")
    payload: Payload = Payload()
    elbow_reference: Reference = Field(
        SineRef(type="sine", amplitude=0.0, offset=0.0), description="joint 2's rotor-angle reference [rad]"
    )
    elbow_range_rad: list[q.ANGLE] = Field(
        [-2.6, 2.6], min_length=2, max_length=2, description="the elbow's workspace: joint 1's design range is taken over it [rad]"
    )
    load_inertias: list[Annotated[list[q.INERTIA], Field(min_length=2, max_length=2)]] | None = Field(
        None,
        min_length=2,
        max_length=2,
        description="per joint, the [least, largest] load inertia behind its sensor that its H-infinity "
        "filter is designed for (None: from the geometry over the workspace and payload 0..capacity)",
    )

    @model_validator(mode="before")
    @classmethod
    def _links_from_defaults(cls, data: Any) -> Any:
        """A link given in part (`--set arm.upper.mass=2.5`) keeps its other defaults."""
        if not isinstance(data, dict):
            return data
        out = dict(data)
        for key, default in (("upper", UPPER), ("fore", FORE)):
            if isinstance(out.get(key), dict):
                out[key] = {**default.model_dump(), **out[key]}
        return out

    @model_validator(mode="after")
    def _consistent(self) -> Arm:
        low, high = self.elbow_range_rad
        if not low < high:
            raise ValueError(f"elbow_range_rad: the first bound {low:g} must be below the second {high:g}")
        for name, link in (("upper", self.upper), ("fore", self.fore)):
            if link.com > link.length:
                raise ValueError(f"{name}.com = {link.com:g} m lies beyond its length {link.length:g} m")
        if self.payload.mass > self.payload.capacity:
            raise ValueError(
                f"payload.mass = {self.payload.mass:g} kg is above payload.capacity = {self.payload.capacity:g} kg "
                "(the torque filters are designed up to the capacity)"
            )
        if self.load_inertias is not None:
            for i, (least, largest) in enumerate(self.load_inertias):
                if least > largest:
                    raise ValueError(f"load_inertias.{i}: {least:g} must not exceed {largest:g} kg m^2")
        return self

    def resolved(self, rotor_inertia: float) -> Arm:
        """This section with `load_inertias` filled in (as given, or from the geometry)."""
        if self.load_inertias is not None:
            return self
        return self.model_copy(update={"load_inertias": design_ranges(self, rotor_inertia)})


def payload_inertia(mass: float) -> float:
    """The payload sphere's own inertia [kg m^2]."""
    return 0.4 * mass * PAYLOAD_RADIUS_M**2


def shoulder_load(arm: Arm, rotor_inertia: float, elbow: float, payload: float) -> float:
    """Inertia about axis 1 of everything behind sensor 1 (link 1, the elbow motor with its
    rotor, link 2, the payload) with joint 2 rigid, at elbow angle `elbow` [kg m^2]."""
    up, fore = arm.upper, arm.fore
    l1, cos2 = up.length, math.cos(elbow)
    return (
        up.inertia
        + up.mass * up.com**2
        + arm.elbow_mass * l1**2
        + rotor_inertia  # the elbow rotor turns with link 1 while joint 2 holds
        + fore.inertia
        + fore.mass * (l1**2 + fore.com**2 + 2 * l1 * fore.com * cos2)
        + payload_inertia(payload)
        + payload * (l1**2 + fore.length**2 + 2 * l1 * fore.length * cos2)
    )


def elbow_load(arm: Arm, payload: float) -> float:
    """Inertia about axis 2 of everything behind sensor 2 (link 2 and the payload) [kg m^2]."""
    fore = arm.fore
    return fore.inertia + fore.mass * fore.com**2 + payload_inertia(payload) + payload * fore.length**2


def design_ranges(arm: Arm, rotor_inertia: float) -> list[list[float]]:
    """Per joint, the least and largest load inertia over the workspace and payload 0..capacity."""
    elbows = np.linspace(*arm.elbow_range_rad, RANGE_GRID)
    if arm.elbow_range_rad[0] < 0.0 < arm.elbow_range_rad[1]:
        elbows = np.append(elbows, 0.0)  # the arm stretched out: joint 1's largest load
    loads = [shoulder_load(arm, rotor_inertia, float(e), p) for e in elbows for p in (0.0, arm.payload.capacity)]
    return [[min(loads), max(loads)], [elbow_load(arm, 0.0), elbow_load(arm, arm.payload.capacity)]]
