"""Typed, validated scenario files (DESIGN.md §5 key names).

Pydantic models with strict checking: unknown keys are errors, numbers are
range-checked, cross-field rules are checked at load. Every failure becomes one
`JtfsimError` line naming the field, the value and the rule.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import operator
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    model_validator,
)

from jtfsim.errors import JtfsimError

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class Strict(BaseModel):
    """Base for every scenario section: unknown keys are errors, no silent coercion of strings."""

    model_config = ConfigDict(extra="forbid", frozen=True)


# --- plant -------------------------------------------------------------------------------


class Rotor(Strict):
    inertia: Positive = Field(0.2, description="rotor inertia J_r about the axis [kg m^2]")
    damping: NonNegative = Field(0.5, description="viscous friction b [N m s/rad]")


class Sensor(Strict):
    stiffness: Positive = Field(2.0e5, description="torque-sensor stiffness k_s [N m/rad]")
    damping: NonNegative = Field(8.0, description="torque-sensor damping c_s [N m s/rad]")


class Link(Strict):
    mass: Positive = Field(7.2, description="payload mass [kg]")
    payload_inertia: Positive = Field(
        1.0e-3, description="payload's own inertia about its centre of mass [kg m^2]"
    )
    load_inertia: Positive | None = Field(
        None, description="link inertia about the joint axis [kg m^2]; or give payload_radius"
    )
    payload_radius: NonNegative | None = Field(
        None, description="distance of the payload from the axis [m]; or give load_inertia"
    )

    @model_validator(mode="after")
    def _one_placement(self) -> Link:
        if self.load_inertia is not None and self.payload_radius is not None:
            raise ValueError("give load_inertia or payload_radius, not both")
        if self.load_inertia is not None and self.load_inertia < self.payload_inertia:
            raise ValueError(
                f"load_inertia = {self.load_inertia} kg m^2 is below the payload's own inertia "
                f"payload_inertia = {self.payload_inertia} kg m^2"
            )
        return self

    @property
    def radius(self) -> float:
        """Payload radius [m] that gives the requested inertia (default 0.7 kg m^2)."""
        if self.payload_radius is not None:
            return self.payload_radius
        inertia = 0.7 if self.load_inertia is None else self.load_inertia
        return ((inertia - self.payload_inertia) / self.mass) ** 0.5

    @property
    def inertia(self) -> float:
        """Link inertia about the joint axis [kg m^2] (parallel-axis theorem)."""
        return self.payload_inertia + self.mass * self.radius**2


class Plant(Strict):
    rotor: Rotor = Rotor()
    sensor: Sensor = Sensor()
    link: Link = Link()
    gravity: bool = Field(True, description="gravity acts on the payload (axis horizontal)")


class Actuator(Strict):
    time_constant_s: Positive = Field(0.0015, description="first-order lag tau_a [s]")
    delay_s: NonNegative = Field(0.0005, description="pure delay T [s]")
    torque_limit: Positive = Field(150.0, description="symmetric torque limit [N m]")


# --- controller ----------------------------------------------------------------------------


class Pid(Strict):
    kp: NonNegative = 789.6
    ki: NonNegative = 4961.0
    kd: NonNegative = 25.13
    derivative_filter_hz: Positive = Field(50.0, description="first-order derivative filter pole")


class Gain(Strict):
    gain: float = Field(description="constant positive torque feedback gain")


class TransferFunction(Strict):
    num: list[float] = Field(min_length=1, description="continuous numerator, highest power first")
    den: list[float] = Field(min_length=1, description="continuous denominator, highest power first")

    @model_validator(mode="after")
    def _proper(self) -> TransferFunction:
        if all(c == 0 for c in self.den):
            raise ValueError("den must not be all zeros")
        if _degree(self.num) > _degree(self.den):
            raise ValueError(
                f"num has degree {_degree(self.num)} > den degree {_degree(self.den)}: not proper"
            )
        return self


def _degree(coefficients: list[float]) -> int:
    stripped = list(coefficients)
    while len(stripped) > 1 and stripped[0] == 0:
        stripped.pop(0)
    return len(stripped) - 1


class RollOff(Strict):
    """Biproper W2 = low_gain (s/w_c + 1)/(s/(w_c high_gain/low_gain) + 1), w_c = 2 pi crossover_hz.

    Defaults (a small, nearly flat W2: low 0.005, high 0.0075, 400 Hz) keep the sampled loop
    stable for load inertias 0.02-10 kg m^2 with the default disturbance design and about
    0.06-11 kg m^2 with the default load design (see jtfsim.design).
    """

    low_gain: Positive = Field(0.005, description="|W2| at low frequency")
    high_gain: Positive = Field(0.0075, description="|W2| at high frequency")
    crossover_hz: Positive = Field(400.0, description="frequency where |W2| starts to rise")


class Uncertainty(Strict):
    """First-order multiplicative bound Delta_H(s) = (s/w + low)/(s/(w high) + 1), w = 2 pi crossover_hz (§4)."""

    low: Positive = Field(0.05, description="|Delta_H| at low frequency")
    high: Positive = Field(2.0, description="|Delta_H| at high frequency")
    crossover_hz: Positive = Field(100.0, description="frequency where |Delta_H| reaches about 1")


class HinfSpec(Strict):
    w1: Literal["disturbance", "load"] | TransferFunction = "disturbance"
    w2: TransferFunction | RollOff | None = RollOff()
    robust: Uncertainty | None = Field(None, description="add W1*H*Delta_H to the second block")
    load_inertias: list[Positive] = Field(
        [0.7, 1.9], min_length=1, description="load inertias whose Lambda envelope makes W1=load"
    )
    pade_order: Annotated[int, Field(ge=1, le=10)] = 3
    order: Annotated[int, Field(ge=1)] | None = Field(None, description="reduce Q to this order")
    timeout_s: Positive = Field(30.0, description="time bound for hinfsyn")


class Hinf(Strict):
    hinf: HinfSpec = HinfSpec()


def _feedback_form(value: Any) -> str | None:
    if isinstance(value, BaseModel):
        return type(value).__name__
    if isinstance(value, str):
        return "Named"
    if isinstance(value, dict):
        for key, form in (
            ("gain", "Gain"),
            ("num", "TransferFunction"),
            ("den", "TransferFunction"),
            ("hinf", "Hinf"),
        ):
            if key in value:
                return form
    return None  # pydantic then reports that no form matched


TorqueFeedback = Annotated[
    Annotated[Literal["none", "unity"], Tag("Named")]
    | Annotated[Gain, Tag("Gain")]
    | Annotated[TransferFunction, Tag("TransferFunction")]
    | Annotated[Hinf, Tag("Hinf")],
    Discriminator(
        _feedback_form,
        custom_error_type="torque_feedback_form",
        custom_error_message="expected none, unity, {gain: g}, {num: [...], den: [...]} or {hinf: {...}}",
    ),
]


class Controller(Strict):
    rate_hz: Positive = Field(1000.0, description="control rate")
    pid: Pid = Pid()
    torque_feedback: TorqueFeedback = "none"
    sensor_noise_rms: NonNegative = Field(0.0, description="torque-sensor noise added at sampling [N m]")
    encoder_resolution_rad: NonNegative = Field(0.0, description="encoder quantum; 0 = ideal")

    @model_validator(mode="after")
    def _below_nyquist(self) -> Controller:
        nyquist = self.rate_hz / 2
        if self.pid.derivative_filter_hz >= nyquist:
            raise ValueError(
                f"pid.derivative_filter_hz = {self.pid.derivative_filter_hz} must be below the "
                f"Nyquist frequency rate_hz/2 = {nyquist}"
            )
        return self


# --- reference and disturbance -----------------------------------------------------------


def _by_type(*models: type[Strict]) -> Any:
    """Union of models told apart by their `type` key; tags are class names (dropped from errors)."""
    names = {m.model_fields["type"].annotation.__args__[0]: m.__name__ for m in models}

    def pick(value: Any) -> str | None:
        if isinstance(value, BaseModel):
            return type(value).__name__
        return names.get(value.get("type")) if isinstance(value, dict) else None

    members = functools.reduce(operator.or_, (Annotated[m, Tag(m.__name__)] for m in models))
    return Annotated[
        members,
        Discriminator(
            pick,
            custom_error_type="unknown_type",
            custom_error_message=f"type must be one of {sorted(names)}",
        ),
    ]


class SineRef(Strict):
    type: Literal["sine"]
    amplitude: float = 0.3
    frequency_hz: Positive = 0.5
    phase_rad: float = 0.0
    offset: float = 0.0
    fade_in_s: NonNegative = Field(0.0, description="amplitude eased in over this time (raised cosine)")


class RampRef(Strict):
    type: Literal["ramp"]
    rate: float = Field(1.0, description="rad/s")
    start_s: NonNegative = 0.0


class StepRef(Strict):
    type: Literal["step"]
    amplitude: float = 0.1
    time_s: NonNegative = 0.0


class NoiseRef(Strict):
    """Seeded band-limited noise on the reference: excites every mode for identification (§5.2)."""

    type: Literal["noise"]
    rms: NonNegative = Field(0.002, description="rad")
    bandwidth_hz: Positive = 200.0


class SumRef(Strict):
    type: Literal["sum"]
    terms: list[_by_type(SineRef, RampRef, StepRef, NoiseRef)] = Field(min_length=1)


Reference = _by_type(SineRef, RampRef, StepRef, NoiseRef, SumRef)


class NoDisturbance(Strict):
    type: Literal["none"]


class NoiseDisturbance(Strict):
    type: Literal["noise"]
    rms: NonNegative = Field(5.0, description="N m")
    bandwidth_hz: Positive = 100.0
    start_s: NonNegative = 0.0


class SineDisturbance(Strict):
    type: Literal["sine"]
    amplitude: float = 1.0
    frequency_hz: Positive = 5.0


class StepDisturbance(Strict):
    type: Literal["step"]
    amplitude: float = 1.0
    time_s: NonNegative = 0.0


Disturbance = _by_type(NoDisturbance, NoiseDisturbance, SineDisturbance, StepDisturbance)


class Stability(Strict):
    max_error_rad: Positive = Field(
        0.5, description="tracking-error envelope beyond which the run is declared diverged"
    )
    growth_threshold_per_s: Positive = Field(
        0.5, description="fitted envelope growth rate above which a run is called unstable"
    )
    max_saturated_s: Positive = Field(
        1.0,
        description="a torque limit cycle: the command hits the limit in every 0.1 s block "
        "for this long, and the run is declared diverged",
    )


class Scenario(Strict):
    name: str = "scenario"
    duration_s: Positive = 6.0
    seed: Annotated[int, Field(ge=0)] = 0
    plant: Plant = Plant()
    actuator: Actuator = Actuator()
    controller: Controller = Controller()
    reference: Reference = SineRef(type="sine")
    disturbance: Disturbance = NoDisturbance(type="none")
    stability: Stability = Stability()
    start_on_reference: bool = Field(
        True,
        description="joint starts at the reference's angle and rate (no start-up jolt); "
        "false: starts at rest, hanging straight down",
    )

    @model_validator(mode="after")
    def _bandwidth_below_nyquist(self) -> Scenario:
        nyquist = self.controller.rate_hz / 2
        terms = self.reference.terms if isinstance(self.reference, SumRef) else [self.reference]
        noises = [("disturbance", self.disturbance)] + [("reference", t) for t in terms]
        for where, item in noises:
            if isinstance(item, NoiseDisturbance | NoiseRef) and item.bandwidth_hz >= nyquist:
                raise ValueError(
                    f"{where}.bandwidth_hz = {item.bandwidth_hz} must be below the "
                    f"Nyquist frequency controller.rate_hz/2 = {nyquist}"
                )
        return self

    @property
    def control_period_s(self) -> float:
        return 1.0 / self.controller.rate_hz

    def to_dict(self) -> dict[str, Any]:
        """Fully resolved scenario as plain data (every default written out)."""
        return self.model_dump(mode="json")

    def digest(self) -> str:
        """Stable hash of the resolved scenario, for caches and file names."""
        text = json.dumps(self.to_dict(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# --- loading -------------------------------------------------------------------------------


def _format_error(err: ValidationError) -> str:
    first = err.errors()[0]
    location = ".".join(str(p) for p in first["loc"] if not _is_union_tag(p))
    kind = first["type"]
    value = first.get("input")
    if kind == "extra_forbidden":
        return f"{location}: unknown key (allowed keys are listed by `jtfsim schema`)"
    message = first["msg"].removeprefix("Value error, ")
    shown = "" if isinstance(value, dict) else f" (found {value!r})"
    return f"{location or 'scenario'}: {message}{shown}"


def _is_union_tag(part: Any) -> bool:
    # pydantic inserts union member names ("Gain", "function-after[...]") into locations
    return isinstance(part, str) and (part[:1].isupper() or "[" in part)


def from_dict(data: dict[str, Any]) -> Scenario:
    """Validate plain data into a Scenario, or raise one-line JtfsimError."""
    if not isinstance(data, dict):
        raise JtfsimError(f"scenario: expected a mapping at the top level, found {type(data).__name__}")
    try:
        return Scenario.model_validate(data)
    except ValidationError as err:
        raise JtfsimError(_format_error(err)) from None


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping from a file, as plain data."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise JtfsimError(f"{path}: cannot read scenario file ({err.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise JtfsimError(f"{path}: not valid YAML ({str(err).splitlines()[0]})") from None
    return {} if data is None else data


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Return a copy of `data` with `key.path=value` overrides applied (values parsed as YAML)."""
    data = copy.deepcopy(data)
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise JtfsimError(f"--set {item!r}: expected key.path=value")
        set_path(data, key, yaml.safe_load(raw))
    return data


def set_path(data: dict[str, Any], dotted: str, value: Any) -> None:
    """Set `value` at a dotted key path, creating intermediate mappings."""
    parts = dotted.split(".")
    node = data
    for part in parts[:-1]:
        child = node.get(part)
        if not isinstance(child, dict):
            child = {} if child is None or isinstance(child, str) else child
            if not isinstance(child, dict):
                raise JtfsimError(f"{dotted}: {part} is not a mapping")
            node[part] = child
        node = child
    node[parts[-1]] = value


def with_values(base: Scenario | dict[str, Any], values: dict[str, Any]) -> Scenario:
    """A scenario (or plain scenario data) with dotted-key values set, validated."""
    data = copy.deepcopy(base) if isinstance(base, dict) else base.to_dict()
    for key, value in values.items():
        set_path(data, key, value)
    return from_dict(data)


def load(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Load, override and validate a scenario file."""
    return from_dict(apply_overrides(read_yaml(path), overrides or []))


def json_schema() -> dict[str, Any]:
    """JSON Schema of scenario files, for editors."""
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "jtfsim scenario"
    return schema
