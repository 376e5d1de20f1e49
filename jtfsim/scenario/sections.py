"""The sections of a scenario file, as strict pydantic models (key names in docs/model.md).

Unknown keys are errors, numbers are range-checked, cross-field rules within a
section are checked here; rules across sections are the `Scenario`'s (schema.py).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from jtfsim.registry import LAWS
from jtfsim.scenario import strict as q  # the quantities and their bounds
from jtfsim.scenario.effects import Armature, PlantEffect, UnmodelledActuator
from jtfsim.scenario.gearing import Geared
from jtfsim.scenario.impedance import ImpedanceKeys
from jtfsim.scenario.multisine import MultisineRef
from jtfsim.scenario.nominal import NominalActuator, NominalPlant
from jtfsim.scenario.observers import ObserverKeys
from jtfsim.scenario.registered import RegisteredName
from jtfsim.scenario.strict import NonNegative, Positive, Strict
from jtfsim.scenario.timing import DEFAULT_TIMESTEP_S
from jtfsim.scenario.unions import by_type as _by_type
from jtfsim.scenario.unions import one_of as _one_of

__all__ = [
    "Actuator", "Armature", "Controller", "DEFAULT_LOAD_INERTIA", "Disturbance", "Gain", "Hinf", "HinfSpec",
    "LawName", "Link", "MultisineRef", "NoDisturbance", "NoiseDisturbance", "NoiseRef", "NominalActuator",
    "NonNegative", "Pid", "Plant", "PlantEffect", "Positive", "RampRef", "Reference", "RollOff", "Rotor",
    "Sensor", "SetpointWeight", "Simulation", "SineDisturbance", "SineRef", "Stability", "StepDisturbance",
    "StepRef", "Strict", "SumRef", "TorqueFeedback", "TransferFunction", "Uncertainty", "UnmodelledActuator",
    "W1", "W2",
]

DEFAULT_LOAD_INERTIA = 0.7  # kg m^2: the paper's lighter load

# --- plant -------------------------------------------------------------------------------

class Rotor(Strict):
    inertia: q.INERTIA = Field(0.2, description="rotor inertia J_r about its axis [kg m^2] (the motor's: J_r N^2 on the joint)")
    damping: q.between(0.0, 1e5) = Field(0.5, description="viscous friction b [N m s/rad] (the motor's: b N^2 on the joint)")


class Sensor(Strict):
    stiffness: q.between(1.0, 1e9) = Field(2.0e5, description="torque-sensor stiffness k_s [N m/rad]")
    damping: q.between(0.0, 1e6) = Field(8.0, description="torque-sensor damping c_s [N m s/rad]")


class Link(Strict):
    mass: q.MASS = Field(7.2, description="payload mass [kg]")
    payload_inertia: q.between(1e-9, 1e4) = Field(
        1.0e-3, description="payload's own inertia about its centre of mass [kg m^2]"
    )
    load_inertia: q.INERTIA | None = Field(
        None,
        description="link inertia about the joint axis [kg m^2]; or give payload_radius "
        "(neither: 0.7 kg m^2, written out in the resolved scenario)",
    )
    payload_radius: q.between(0.0, 100.0) | None = Field(
        None, description="distance of the payload from the axis [m]; or give load_inertia"
    )

    @model_validator(mode="before")
    @classmethod
    def _default_placement(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("load_inertia") is None and data.get("payload_radius") is None:
            return {**data, "load_inertia": DEFAULT_LOAD_INERTIA}
        return data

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

    def radius_for_inertia(self, inertia: float) -> float:
        """Payload radius [m] that gives `inertia` about the axis (parallel-axis theorem)."""
        return (max(inertia - self.payload_inertia, 0.0) / self.mass) ** 0.5

    @property
    def radius(self) -> float:
        """Payload radius [m]: as given, or the one that gives `load_inertia`."""
        if self.payload_radius is not None:
            return self.payload_radius
        return self.radius_for_inertia(self.load_inertia)

    @property
    def inertia(self) -> float:
        """Link inertia about the joint axis [kg m^2]: as given, or from the radius (parallel-axis theorem)."""
        if self.load_inertia is not None:
            return self.load_inertia  # exactly as given, not through the radius and back
        return self.payload_inertia + self.mass * self.radius**2


class Plant(Geared):  # gear_ratio and the rotor reflected through it: scenario/gearing.py
    rotor: Rotor = Rotor()
    sensor: Sensor = Sensor()
    link: Link = Link()
    gravity: bool = Field(True, description="gravity acts on the payload (axis horizontal)")
    effects: list[PlantEffect] = Field(
        default_factory=list, max_length=32, description="plant effects, applied in order (off: [])"
    )

    @field_validator("effects")
    @classmethod
    def _each_logged_effect_once(cls, effects: list[PlantEffect]) -> list[PlantEffect]:
        # a cogging, ripple or friction effect logs its torque under its type's name: a second
        # one would make that channel ambiguous (armature, which logs nothing, may repeat)
        seen: dict[str, int] = {}
        for i, effect in enumerate(effects):
            if effect.type in seen and effect.type != "armature":
                merge = "combine them" if effect.type == "friction" else "list every harmonic"
                raise ValueError(
                    f"items {seen[effect.type]} and {i} are both {effect.type!r} effects: {merge} in one"
                )
            seen[effect.type] = i
        return effects


class Actuator(Strict):
    time_constant_s: q.between(1e-6, 10.0) = Field(0.0015, description="first-order lag tau_a [s]")
    delay_s: q.between(0.0, 1.0) = Field(0.0005, description="pure delay T [s]")
    torque_limit: q.between(1e-3, 1e7) = Field(150.0, description="symmetric torque limit [N m] (the motor's: N times it on the joint)")
    unmodelled: UnmodelledActuator | None = Field(
        None, description="a current loop the nominal model lacks, in series (null: none; docs/model.md §4)"
    )


# --- controller ----------------------------------------------------------------------------


class SetpointWeight(Strict):
    """Two-degree-of-freedom PID setpoint weights (Åström-Hägglund; MATLAB's pid2)."""

    p: q.between(0.0, 100.0) = Field(1.0, description="b: the proportional term acts on b r - y")
    d: q.between(0.0, 100.0) = Field(
        1.0, description="c: the derivative acts on c r - y (1: on the error; 0: on the measurement only)"
    )


class Pid(Strict):
    """u = kp (b r - y) + ki integral(r - y) + kd D(c r - y), D a first-order filtered derivative."""

    kp: q.between(0.0, 1e9) = 789.6
    ki: q.between(0.0, 1e9) = 4961.0
    kd: q.between(0.0, 1e9) = 25.13
    derivative_filter_hz: q.FREQUENCY = Field(50.0, description="first-order derivative filter pole")
    setpoint_weight: SetpointWeight = SetpointWeight()


class Gain(Strict):
    gain: q.GAIN = Field(description="constant torque feedback gain")


MAX_COEFFICIENTS = 21  # of a transfer function's num or den: order 20
# a coefficient is 0 or of magnitude 1e-15 to 1e15: s^20 at 2 pi 1 MHz is 1e136, within floats
COEFFICIENT_RANGE = 1e15
COEFFICIENT = q.between(-COEFFICIENT_RANGE, COEFFICIENT_RANGE)


class TransferFunction(Strict):
    num: list[COEFFICIENT] = Field(
        min_length=1, max_length=MAX_COEFFICIENTS, description="continuous numerator, highest power first"
    )
    den: list[COEFFICIENT] = Field(
        min_length=1, max_length=MAX_COEFFICIENTS, description="continuous denominator, highest power first"
    )

    @model_validator(mode="after")
    def _proper(self) -> TransferFunction:
        if all(c == 0 for c in self.den):
            raise ValueError("den must not be all zeros")
        if any(0 < abs(c) < 1 / COEFFICIENT_RANGE for c in [*self.num, *self.den]):
            raise ValueError(f"a nonzero coefficient must be at least {1 / COEFFICIENT_RANGE:g} in magnitude")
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

    The defaults are a small, nearly flat W2: a light penalty on |Q| that keeps both default
    designs stable well beyond the paper's loads (`jtfsim analyze` reports the range).
    """

    low_gain: q.WEIGHT_GAIN = Field(0.005, description="|W2| at low frequency")
    high_gain: q.WEIGHT_GAIN = Field(0.0075, description="|W2| at high frequency")
    crossover_hz: q.FREQUENCY = Field(400.0, description="frequency where |W2| starts to rise")


class Uncertainty(Strict):
    """First-order multiplicative bound Delta_H(s) = (s/w + low)/(s/(w high) + 1), w = 2 pi crossover_hz (§4)."""

    low: q.WEIGHT_GAIN = Field(0.05, description="|Delta_H| at low frequency")
    high: q.WEIGHT_GAIN = Field(2.0, description="|Delta_H| at high frequency")
    crossover_hz: q.FREQUENCY = Field(100.0, description="frequency where |Delta_H| reaches about 1")


_TF_KEYS = {"num": "TransferFunction", "den": "TransferFunction"}
W1 = _one_of(
    "expected disturbance, load or {num: [...], den: [...]}",
    ("disturbance", "load"),
    TransferFunction,
    keys=_TF_KEYS,
)
W2 = _one_of(
    "expected {low_gain, high_gain, crossover_hz}, {num: [...], den: [...]} or null",
    (),
    TransferFunction,
    RollOff,
    keys=_TF_KEYS,
    other="RollOff",
)
MAX_LOAD_INERTIAS = 20  # rows of the stacked load weight


class HinfSpec(Strict):
    w1: W1 = "disturbance"
    w2: W2 | None = RollOff()
    robust: Uncertainty | None = Field(None, description="add W1*H*Delta_H to the second block")
    load_inertias: list[q.INERTIA] = Field(
        [0.7, 1.9],
        min_length=1,
        max_length=MAX_LOAD_INERTIAS,
        description="load inertias whose Lambda envelope makes W1=load",
    )
    pade_order: Annotated[int, Field(ge=1, le=10)] = 3
    order: Annotated[int, Field(ge=1, le=1000)] | None = Field(
        None, description="reduce Q to this order (at most the design-order limit, see docs/usage.md)"
    )
    timeout_s: Annotated[float, Field(gt=0, le=86400)] = Field(
        30.0, description="time bound for the design (weights, hinfsyn, reduction: in a child process)"
    )
    nominal_actuator: NominalActuator | None = Field(
        None, description="actuator model the design assumes; null: the scenario's actuator"
    )
    nominal_plant: NominalPlant | None = Field(
        None, description="rotor and sensor the design assumes; null: the scenario's"
    )


class Hinf(Strict):
    hinf: HinfSpec = HinfSpec()


TorqueFeedback = _one_of(
    "expected none, unity, {gain: g}, {num: [...], den: [...]} or {hinf: {...}}",
    ("none", "unity"),
    Gain,
    TransferFunction,
    Hinf,
    keys={"gain": "Gain", **_TF_KEYS, "hinf": "Hinf"},
)


# a registered control law's name (`@LAWS.add(name)` at its builder, jtfsim.registry), checked when validated
LawName = Annotated[str, RegisteredName(LAWS)]


class Controller(ObserverKeys, ImpedanceKeys):  # dob, kalman, model_inertia_scale: scenario/observers.py; impedance
    law: LawName = Field(
        "pid_jtf", description="pid_jtf: PID + torque feedback Q; pid_dob, pid_kalman: + observer; impedance: K, B + inner loop"
    )
    rate_hz: q.between(1.0, 1e6) = Field(1000.0, description="control rate [Hz]")
    pid: Pid = Pid()
    torque_feedback: TorqueFeedback = "none"
    sensor_noise_rms: q.between(0.0, 1e6) = Field(0.0, description="torque-sensor noise added at sampling [N m]")
    encoder_resolution_rad: q.between(0.0, 1.0) = Field(0.0, description="encoder quantum; 0 = ideal")
    sensor_resolution_nm: q.between(0.0, 1e6) = Field(0.0, description="torque-sensor quantum [N m]; 0 = ideal")
    sensor_offset_nm: q.TORQUE = Field(0.0, description="torque-sensor offset at t = 0 [N m]")
    sensor_drift_nm_per_s: q.TORQUE = Field(0.0, description="torque-sensor offset drift [N m/s]")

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


class SineRef(Strict):
    type: Literal["sine"]
    amplitude: q.ANGLE = 0.3
    frequency_hz: q.FREQUENCY = 0.5
    phase_rad: q.ANGLE = 0.0
    offset: q.ANGLE = 0.0
    fade_in_s: q.TIME = Field(0.0, description="amplitude eased in over this time (raised cosine)")


class RampRef(Strict):
    type: Literal["ramp"]
    rate: q.ANGLE = Field(1.0, description="rad/s")
    start_s: q.TIME = 0.0


class StepRef(Strict):
    type: Literal["step"]
    amplitude: q.ANGLE = 0.1
    time_s: q.TIME = 0.0


class NoiseRef(Strict):
    """Seeded band-limited noise on the reference: excites every mode for identification (§5.2)."""

    type: Literal["noise"]
    rms: q.between(0.0, 1e3) = Field(0.002, description="rad")
    bandwidth_hz: q.FREQUENCY = 200.0


class SumRef(Strict):
    type: Literal["sum"]
    terms: list[_by_type(SineRef, RampRef, StepRef, NoiseRef, MultisineRef)] = Field(min_length=1, max_length=20)


Reference = _by_type(SineRef, RampRef, StepRef, NoiseRef, MultisineRef, SumRef)


class OnJoint(Strict):
    joint: Annotated[int, Field(ge=1, le=6)] | Literal["all"] = Field(
        1, description="the joint whose link the torque acts on (1: the first), or all"
    )


class NoDisturbance(OnJoint):
    type: Literal["none"]


class NoiseDisturbance(OnJoint):
    type: Literal["noise"]
    rms: q.between(0.0, 1e6) = Field(5.0, description="N m")
    bandwidth_hz: q.FREQUENCY = 100.0
    start_s: q.TIME = 0.0


class SineDisturbance(OnJoint):
    type: Literal["sine"]
    amplitude: q.TORQUE = 1.0
    frequency_hz: q.FREQUENCY = 5.0


class StepDisturbance(OnJoint):
    type: Literal["step"]
    amplitude: q.TORQUE = 1.0
    time_s: q.TIME = 0.0


Disturbance = _by_type(NoDisturbance, NoiseDisturbance, SineDisturbance, StepDisturbance)


class Simulation(Strict):
    """How the plant is integrated (the control period is the controller's)."""

    timestep_s: q.between(1e-7, 0.1) = Field(
        DEFAULT_TIMESTEP_S,
        description="MuJoCo physics step [s]; the control period and the actuator delay must be whole "
        "multiples of it. Smaller steps resolve fast lightly damped modes (jtfsim analyze warns)",
    )


class Stability(Strict):
    max_error_rad: q.between(1e-9, 1e3) = Field(
        0.5, description="tracking-error envelope beyond which the run is declared diverged"
    )
    growth_threshold_per_s: q.between(1e-6, 1e6) = Field(
        0.05,
        description="tolerance [1/s]: the dominant free mode or the envelope overrules a stable "
        "slowest mode when its growth - uncertainty exceeds it. Never makes a growth stable: an "
        "estimate decides alone by its interval against zero",
    )
    max_saturated_s: q.between(1e-3, 1e6) = Field(
        1.0,
        description="a torque limit cycle: the command hits the limit in every 0.1 s block "
        "for this long, and the run is declared diverged",
    )
