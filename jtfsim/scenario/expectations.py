"""The `expect` section: what a scenario is expected to show, checked by `jtfsim check`.

Any subset of: the run's verdict, the sampled linear loop's stability, bounds on the run's
metrics, on the linear analysis and on the H-infinity design (docs/checking.md lists each
key and what it is compared with). An arm's expectations may be given per joint
(`joint_1`, `joint_2`). The section states expectations, not physics: it is left out of the
scenario's digest, so adding one changes no cache key and no default output directory.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from jtfsim.scenario.strict import Strict


class Bound(Strict):
    """A closed interval ``{min: LO, max: HI}``; either end may be left out, not both."""

    min: float | None = Field(None, description="the measured value must be at least this")
    max: float | None = Field(None, description="the measured value must be at most this")

    @model_validator(mode="after")
    def _an_interval(self) -> Bound:
        if self.min is None and self.max is None:
            raise ValueError("give min, max or both")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"min = {self.min:g} must not exceed max = {self.max:g}")
        return self

    def holds(self, value: float) -> bool:
        return (self.min is None or value >= self.min) and (self.max is None or value <= self.max)

    def text(self) -> str:
        if self.min is None:
            return f"<= {self.max:g}"
        if self.max is None:
            return f">= {self.min:g}"
        return f"in [{self.min:g}, {self.max:g}]"


class ModeBounds(Strict):
    frequency_hz: Bound | None = Field(None, description="the dominant mode's frequency [Hz]")
    growth_rate_per_s: Bound | None = Field(None, description="the dominant mode's growth rate [1/s]")


class BoundaryBounds(Strict):
    load_inertia: Bound = Field(description="the lowest load inertia where the linear loop changes stability [kg m^2]")


class DesignBounds(Strict):
    gamma: Bound = Field(description="the H-infinity design's gamma")


class JointExpect(Strict):
    """The expectations on one joint (or on the whole run of a one-joint scenario)."""

    verdict: Literal["stable", "unstable", "non_finite"] | None = Field(None, description="the run's verdict")
    linear: Literal["stable", "unstable"] | None = Field(None, description="the sampled linear loop's stability")
    rms_error_rad: Bound | None = Field(None, description="RMS tracking error [rad]")
    max_abs_error_rad: Bound | None = Field(None, description="largest tracking error [rad]")
    growth_rate_per_s: Bound | None = Field(None, description="the run's envelope growth rate [1/s]")
    dominant_mode: ModeBounds | None = None
    gain_margin_db: Bound | None = Field(None, description="gain margin [dB], as `jtfsim analyze` reports it")
    phase_margin_deg: Bound | None = Field(None, description="phase margin [deg], as `jtfsim analyze` reports it")
    design: DesignBounds | None = None

    @model_validator(mode="after")
    def _states_something(self) -> JointExpect:
        if not self.given():
            raise ValueError("states no expectation (give at least one key, `jtfsim schema` lists them)")
        return self

    def given(self) -> list[str]:
        """The keys set in this section (not the per-joint ones)."""
        return [name for name in JointExpect.model_fields if getattr(self, name) is not None]


class Expect(JointExpect):
    """The whole `expect` section: a one-joint scenario's, or an arm's whole run and its joints."""

    stability_boundary: BoundaryBounds | None = None
    joint_1: JointExpect | None = Field(None, description="an arm's joint 1 (shoulder)")
    joint_2: JointExpect | None = Field(None, description="an arm's joint 2 (elbow)")

    def given(self) -> list[str]:
        own = super().given()
        return own + (["stability_boundary"] if self.stability_boundary is not None else [])

    @model_validator(mode="after")
    def _states_something(self) -> Expect:
        if not self.given() and self.joint_1 is None and self.joint_2 is None:
            raise ValueError("states no expectation (give at least one key, `jtfsim schema` lists them)")
        return self

    def subjects(self) -> list[tuple[str, JointExpect]]:
        """("", the whole run's) if it states any, then ("joint_N", that joint's) for each given."""
        out: list[tuple[str, JointExpect]] = [("", self)] if self.given() else []
        return out + [(name, getattr(self, name)) for name in ("joint_1", "joint_2") if getattr(self, name) is not None]


PER_JOINT_ON_AN_ARM = ("gain_margin_db", "phase_margin_deg", "design")  # an arm has one of each per joint


def check_against(expect: Expect, is_arm: bool, is_hinf: bool) -> None:
    """The rules across sections: joint sections only on an arm, margins and the design per joint
    there, the load boundary only on one joint, gamma only with H-infinity torque feedback."""
    if not is_arm:
        for name in ("joint_1", "joint_2"):
            if getattr(expect, name) is not None:
                raise ValueError(f"expect.{name}: only an arm scenario has joints (give these keys in expect itself)")
    else:
        for name in PER_JOINT_ON_AN_ARM:
            if getattr(expect, name) is not None:
                raise ValueError(f"expect.{name}: an arm has one per joint (give it under expect.joint_1 or joint_2)")
        if expect.stability_boundary is not None:
            raise ValueError("expect.stability_boundary: the load-inertia boundary is a one-joint analysis")
    for where, section in expect.subjects():
        if section.design is not None and not is_hinf:
            prefix = f"expect.{where}." if where else "expect."
            raise ValueError(f"{prefix}design.gamma: the torque feedback is not an H-infinity design")
