"""The scenario: the whole file as one validated, frozen model, and its one-line errors.

`Scenario.model_validate` is pydantic's; `from_dict` and `Scenario.with_values` wrap it so
that every failure is a `JtfsimError` naming the field, the value and the rule.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
import reprlib
import unicodedata
from typing import Annotated, Any

import numpy as np
from pydantic import Field, PrivateAttr, ValidationError, field_validator, model_validator

from jtfsim.errors import JtfsimError, expect, one_line
from jtfsim.scenario import effects, sections, suggest, unions
from jtfsim.scenario import environment as env
from jtfsim.scenario import mechanism as mech
from jtfsim.scenario.effects import Friction
from jtfsim.scenario.expectations import Expect, check_against
from jtfsim.scenario.joints import JOINT_KEYS, joint_value, joint_view, start_angle
from jtfsim.scenario.paths import set_path
from jtfsim.scenario.sections import (
    Actuator,
    Controller,
    Disturbance,
    Hinf,
    NoDisturbance,
    NoiseDisturbance,
    NoiseRef,
    Plant,
    Positive,
    Reference,
    Simulation,
    SineRef,
    Stability,
    Strict,
    SumRef,
)
from jtfsim.scenario.timing import check_time_grid, check_whole_ticks

MAX_NAME_LENGTH = 200  # characters; the default output directory uses a shorter slug of it


class Scenario(Strict):
    """One simulation, validated and frozen: plant, actuator, controller, signals, run rules.

    Sections and keys are those of docs/model.md §7 (``jtfsim schema`` lists every key with
    its default and rule); every value is resolved, so ``to_dict()`` re-runs to the same
    result. Make one with `jtfsim.load_scenario`, vary it with `with_values`.

    Examples
    --------
    >>> s = Scenario()
    >>> s.plant.link.load_inertia, s.controller.rate_hz, s.control_period_s
    (0.7, 1000.0, 0.001)
    """

    name: str = Field("scenario", description="a label; the default output directory is runs/<slug of name>")
    duration_s: Positive = 6.0
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    plant: Plant = Plant()
    actuator: Actuator = Actuator()
    controller: Controller = Controller()
    reference: Reference = SineRef(type="sine")
    disturbance: Disturbance = NoDisturbance(type="none")
    stability: Stability = Stability()
    simulation: Simulation = Simulation()
    mechanism: mech.Mechanism = Field(
        mech.LINK, description="what the joints are mounted on: the one-joint link, or a planar chain (scenario/mechanism.py)"
    )
    joints: list[dict[str, Any]] = Field(
        default_factory=list,
        max_length=mech.MAX_ROBOT_JOINTS,
        description="per joint, in order, a partial mapping of plant, actuator, controller and reference "
        "overriding the shared sections for that joint ({}: the shared ones); [] : every joint shares them",
    )
    environment: env.Environment = Field(env.NONE, description="what the link touches (docs/contact.md)")
    expect: Expect | None = Field(
        None, description="what the run and its linear loop are expected to show (`jtfsim check`); not in the digest"
    )
    start_on_reference: bool = Field(
        True,
        description="joint starts at the reference's angle and rate (no start-up jolt); "
        "false: starts at rest, hanging straight down",
    )

    _views: tuple = PrivateAttr(())  # each joint's own scenario (`joint`), made once at validation; (): itself

    @model_validator(mode="before")
    @classmethod
    def _arm_as_chain(cls, data: Any) -> Any:
        """A file of the two-link `arm:` section loads as a two-link chain (the same model and results)."""
        return mech.migrated_arm(data) if isinstance(data, dict) and "arm" in data else data

    @field_validator("name")
    @classmethod
    def _printable_name(cls, name: str) -> str:
        if not 1 <= len(name) <= MAX_NAME_LENGTH:
            raise ValueError(f"must have 1 to {MAX_NAME_LENGTH} characters, not {len(name)}")
        bad = next((c for c in name if unicodedata.category(c) in ("Cc", "Cs")), None)
        if bad is not None:
            raise ValueError("must not contain control characters or lone surrogates")
        return name

    @model_validator(mode="after")
    def _at_least_one_tick(self) -> Scenario:
        ticks = self.duration_s * self.controller.rate_hz
        if not math.isfinite(ticks):
            raise ValueError(
                f"duration_s = {self.duration_s:g} s at controller.rate_hz = {self.controller.rate_hz:g} Hz "
                "is not a finite number of control ticks"
            )
        if round(ticks) < 1:
            raise ValueError(
                f"duration_s = {self.duration_s:g} s is shorter than one control period "
                f"1/controller.rate_hz = {1 / self.controller.rate_hz:g} s"
            )
        return self

    @model_validator(mode="after")
    def _design_loads_above_the_payload(self) -> Scenario:
        feedback = self.controller.torque_feedback
        own = self.plant.link.payload_inertia
        if isinstance(feedback, Hinf) and any(j < own for j in feedback.hinf.load_inertias):
            low = min(feedback.hinf.load_inertias)
            raise ValueError(
                f"controller.torque_feedback.hinf.load_inertias: {low:g} kg m^2 is below the payload's own "
                f"inertia plant.link.payload_inertia = {own:g} kg m^2"
            )
        return self

    @model_validator(mode="after")
    def _bandwidth_below_nyquist(self) -> Scenario:
        nyquist = self.controller.rate_hz / 2
        if isinstance(self.reference, SumRef):
            terms = [(f"reference.terms.{i}", t) for i, t in enumerate(self.reference.terms)]
        else:
            terms = [("reference", self.reference)]
        noises = [("disturbance", self.disturbance), *terms]
        for where, item in noises:
            if isinstance(item, sections.MultisineRef) and item.f_max_hz >= nyquist:
                raise ValueError(
                    f"{where}.f_max_hz = {item.f_max_hz} must be below the "
                    f"Nyquist frequency controller.rate_hz/2 = {nyquist}"
                )
            if isinstance(item, sections.MultisineRef):
                check_whole_ticks(item.period_s, self.controller.rate_hz, f"{where}.period_s")
            if isinstance(item, NoiseDisturbance | NoiseRef) and item.bandwidth_hz >= nyquist:
                raise ValueError(
                    f"{where}.bandwidth_hz = {item.bandwidth_hz} must be below the "
                    f"Nyquist frequency controller.rate_hz/2 = {nyquist}"
                )
        return self

    @model_validator(mode="after")
    def _friction_band_resolved(self) -> Scenario:
        # the friction torque is held over each physics step h (explicit): inside its band it is
        # a viscous slope F_s/omega_r on the rotor, which a step resolves without overshooting
        # zero speed while h F_s / (omega_r J_r) <= 1 (explicit Euler on J w' = -F_s w / omega_r)
        h, inertia = self.simulation.timestep_s, self.plant.reflected_rotor_inertia
        for i, effect in enumerate(self.plant.effects):
            if isinstance(effect, Friction) and h * effect.static > effect.regularisation_velocity * inertia:
                least = h * effect.static / inertia
                raise ValueError(
                    f"plant.effects.{i}.regularisation_velocity = {effect.regularisation_velocity:g} rad/s must be at "
                    f"least simulation.timestep_s x static / (plant.rotor.inertia x plant.gear_ratio^2) = {least:g} rad/s"
                )
        return self

    @model_validator(mode="after")
    def _joints_resolved(self) -> Scenario:
        chain = self.chain
        n = 1 if chain is None else chain.n_joints
        if self.joints and len(self.joints) != n:
            raise ValueError(f"joints: {len(self.joints)} entries for a mechanism of {n} joints (one per joint, or none)")
        target = self.disturbance.joint
        if target != "all" and target > n:
            raise ValueError(f"disturbance.joint = {target} names no joint of a mechanism of {n} joints")
        for i, override in enumerate(self.joints):
            bad = next((key for key in override if key not in JOINT_KEYS), None)
            if bad is not None:
                raise ValueError(f"joints.{i}.{bad}: not a per-joint section (one of {', '.join(JOINT_KEYS)})")
            if chain is not None and isinstance(override.get("plant"), dict) and "link" in override["plant"]:
                raise ValueError(f"joints.{i}.plant.link: a chain's links are mechanism.links")
        if chain is not None:
            env.refuse_on_chain(self.environment)
            pick_up = chain.payload.pick_up_s
            if pick_up is not None and not 0.0 < pick_up < self.duration_s:
                raise ValueError(
                    f"mechanism.payload.pick_up_s = {pick_up:g} s must lie inside the run (0, duration_s = {self.duration_s:g} s)"
                )
            rotors = [joint_value(self, o, ("plant", "rotor", "inertia")) for o in self.joints or [{}] * n]
            starts = [start_angle(self, i) for i in range(1, n + 1)]  # a robot's ranges hold its start
            resolved = chain.resolved(rotors, starts, self.disturbance.type)
            object.__setattr__(self, "mechanism", resolved)  # frozen: resolved once, here
        if chain is not None or self.joints:  # else the one joint is this scenario (no view kept: no cycle)
            self._views = tuple(joint_view(self, i, describe_validation_error) for i in range(1, n + 1))
        return self

    @model_validator(mode="after")
    def _expectations_fit(self) -> Scenario:
        if self.expect is not None:
            check_against(self.expect, self.chain is not None, isinstance(self.controller.torque_feedback, Hinf))
        return self

    @model_validator(mode="after")
    def _time_grid_nests(self) -> Scenario:
        check_time_grid(self.simulation.timestep_s, self.control_period_s, self.actuator.delay_s)
        return self

    @property
    def chain(self) -> mech.Chain | mech.Robot | None:
        """The mechanism of several joint units (a chain or a robot), or None for the one-joint link."""
        return None if isinstance(self.mechanism, mech.LinkMechanism) else self.mechanism

    @property
    def robot(self) -> mech.Robot | None:  # the robot the joints are on, or None
        return self.mechanism if isinstance(self.mechanism, mech.Robot) else None

    @property
    def n_joints(self) -> int:
        """The joint units of the mechanism (1 for the link)."""
        return len(self._views) or 1

    def joint(self, i: int) -> Scenario:
        """One joint's own scenario: what its law, filters, plant effects, sensor errors and design are built from.

        Parameters
        ----------
        i : int
            The joint, from 1 (the mechanism's root) to `n_joints`.

        Returns
        -------
        Scenario
            The shared sections with the joint's `joints` entry over them, as the one joint of
            a link whose load is what the mechanism puts behind its sensor (a chain's: at its
            start configuration, gravity off; an H-infinity Q designed over the chain's
            resolved range for the joint). For the link without `joints`, this scenario itself.

        Examples
        --------
        >>> s = Scenario.model_validate({"mechanism": {"type": "chain"}, "joints": [{}, {"controller": {"law": "pid_dob"}}]})
        >>> s.n_joints, s.joint(2).controller.law
        (2, 'pid_dob')
        """
        if not self._views and i == 1:
            return self
        return self._views[i - 1]

    @property
    def joint_torque_limit(self) -> float:
        """The torque limit on the joint axis, where u is [N m]: the motor's `actuator.torque_limit` times N."""
        return self.actuator.torque_limit * self.plant.gear_ratio

    @property
    def control_period_s(self) -> float:
        """The controller's sample period [s]."""
        return 1.0 / self.controller.rate_hz

    @property
    def n_ticks(self) -> int:
        """Control ticks in `duration_s` (validation makes it at least one)."""
        return round(self.duration_s * self.controller.rate_hz)

    def to_dict(self) -> dict[str, Any]:
        """Fully resolved scenario as plain data (every default written out; a one-joint
        scenario has no `mechanism` or `joints` key, a disturbance on joint 1 no `joint`, an ideal actuator
        no `unmodelled` key, a direct drive no `gear_ratio`, an H-infinity design on the scenario's own plant no
        `nominal_plant` and a scenario without expectations no `expect` key, so their files and
        digests are those from before these keys)."""
        absent: dict[str, Any] = {}
        if self.chain is None:  # the link: the resolved file and digest from before `mechanism`
            absent["mechanism"] = True
        if not self.joints:
            absent["joints"] = True
        if self.disturbance.joint == 1:
            absent["disturbance"] = {"joint"}
        if self.expect is None:
            absent["expect"] = True
        if self.environment.type == "none":  # free: the resolved file and digest from before the key
            absent["environment"] = True
        if self.actuator.unmodelled is None:  # off: the resolved file and digest from before the key
            absent["actuator"] = {"unmodelled"}
        if self.plant.gear_ratio == 1.0:  # direct drive: the resolved file and digest from before the key
            absent["plant"] = {"gear_ratio"}
        controller: dict[str, Any] = {}
        if self.controller.impedance is None:  # no impedance law: the resolved file and digest from before the key
            controller["impedance"] = True
        feedback = self.controller.torque_feedback
        if isinstance(feedback, Hinf) and feedback.hinf.nominal_plant is None:  # the scenario's plant: as before the key
            controller["torque_feedback"] = {"hinf": {"nominal_plant"}}
        if controller:
            absent["controller"] = controller
        data = self.model_dump(mode="json", exclude=absent or None)
        if self.expect is not None:  # only the keys given: a resolved file states what its author expected
            data["expect"] = self.expect.model_dump(mode="json", exclude_none=True)
        return data

    def digest(self) -> str:
        """Stable hash of the resolved scenario, for caches and file names: its physics, so
        without `expect` (a stated expectation changes no result)."""
        physics = {key: value for key, value in self.to_dict().items() if key != "expect"}
        return hashlib.sha256(json.dumps(physics, sort_keys=True).encode()).hexdigest()[:16]

    def with_values(self, values: dict[str, Any]) -> Scenario:
        """This scenario with dotted-key values set, validated (the scenario itself is unchanged).

        Parameters
        ----------
        values : dict
            Dotted keys to values, e.g. ``{"plant.link.load_inertia": 1.9}`` [kg m^2] or
            ``{"controller.torque_feedback": "unity"}``; a value may be a whole section. numpy
            integer and float scalars are taken as Python numbers; bools (numpy's too) are not numbers.

        Returns
        -------
        Scenario
            A new, fully resolved scenario.

        Raises
        ------
        JtfsimError
            An unknown key or a value that breaks a rule (the message names the field).

        Examples
        --------
        >>> Scenario().with_values({"plant.link.load_inertia": 1.9}).plant.link.load_inertia
        1.9
        """
        return with_values(self, values)


_SHOWN = reprlib.Repr()  # a bounded repr of the value found: a huge input stays a short message
_SHOWN.maxstring, _SHOWN.maxother, _SHOWN.maxlist, _SHOWN.maxdict, _SHOWN.maxlevel = 60, 60, 6, 4, 2


def describe_validation_error(err: ValidationError) -> str:
    """The first error of a pydantic validation as one line: ``field: rule (found value)``."""
    first = err.errors(include_url=False)[0]
    location = ".".join(str(p) for i, p in enumerate(first["loc"]) if not _is_union_tag(p, first["loc"][:i]))
    kind = first["type"]
    value = first.get("input")
    if kind == "extra_forbidden":
        return one_line(suggest.unknown_key(Scenario, first["loc"], location))
    message = first["msg"].removeprefix("Value error, ")
    if kind == "literal_error":
        names = re.findall(r"'([^']*)'", str(first.get("ctx", {}).get("expected", "")))
        forms = unions.FORMS.get(frozenset(names))
        hint = suggest.did_you_mean(value, names, quote=True)
        return one_line(
            f"{location}: {_SHOWN.repr(value)} is not an accepted form{hint} ({forms or message})"
        )
    if kind == "unknown_type" and isinstance(value, dict):
        message += suggest.did_you_mean(value.get("type"), re.findall(r"'([^']*)'", message), quote=True)
    shown = "" if isinstance(value, dict) else f" (found {_SHOWN.repr(value)})"
    if not location:  # a rule across sections: its message names the fields
        return one_line(f"{message}{shown}")
    return one_line(f"{location}: {message}{shown}")


# the tags jtfsim gives union members (class names), which pydantic puts into locations
_UNION_TAGS = frozenset(sections.__all__) | frozenset(effects.__all__) | frozenset(env.__all__) | {"Named"}


# the mechanism's members are told apart by their `type`, which pydantic puts after "mechanism"
_MECHANISM_TAGS = frozenset(m.model_fields["type"].annotation.__args__[0] for m in (mech.LinkMechanism, mech.Chain, mech.Robot))


def _is_union_tag(part: Any, before: tuple = ()) -> bool:
    # and pydantic's own member names ("function-after[...]", "literal['none','unity']")
    if before == ("mechanism",) and part in _MECHANISM_TAGS:
        return True
    registered = isinstance(part, str) and part in {m.__name__ for m in effects.SECTIONS.models()}
    return isinstance(part, str) and (part in _UNION_TAGS or registered or "[" in part)


def from_dict(data: dict[str, Any]) -> Scenario:
    """Validate plain data into a Scenario, or raise a one-line JtfsimError."""
    if not isinstance(data, dict):
        raise JtfsimError(f"scenario: expected a mapping at the top level, found {type(data).__name__}")
    try:
        return Scenario.model_validate(data)
    except ValidationError as err:
        raise JtfsimError(describe_validation_error(err)) from None


def with_values(base: Scenario | dict[str, Any], values: dict[str, Any]) -> Scenario:
    """A scenario (or plain scenario data) with dotted-key values set, validated."""
    expect(values, dict, "values", "a mapping of dotted keys to values")
    data = copy.deepcopy(base) if isinstance(base, dict) else base.to_dict()
    for key, value in values.items():
        expect(
            key, str, f"values key {one_line(repr(key), 60)}", "a dotted key such as plant.link.load_inertia"
        )
        set_path(data, key, plain_numbers(value))
    return from_dict(data)


def plain_numbers(value: Any) -> Any:
    """`value` with numpy integer and float scalars (``np.int64(3)``, ``np.float32(0.5)``) as Python
    ints and floats, inside mappings and lists too, so a value computed with numpy is taken where a
    Python number is. numpy bools stay bools: a field that wants a number refuses them, as it does True."""
    if isinstance(value, dict):
        return {k: plain_numbers(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain_numbers(v) for v in value]
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value
