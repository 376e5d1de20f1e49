"""Build the MuJoCo joint model from a scenario: edit the shipped MJCF by name through MjSpec.

Every value the scenario owns is written into the spec by element name; a missing
name or an impossible value raises JtfsimError naming both numbers involved.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco

from jtfsim import resources
from jtfsim.errors import JtfsimError
from jtfsim.plant import mjwarnings  # noqa: F401 - installs MuJoCo's warning handler (no MUJOCO_LOG.TXT)
from jtfsim.plant.effects import Effect, effects_of
from jtfsim.scenario import Scenario
from jtfsim.scenario.timing import history_samples, whole_steps

# fraction of a physics step subtracted from the buffer delay against time round-off
_DELAY_GUARD = 1e-3


def find(spec: mujoco.MjSpec, kind: str, name: str):
    """The spec's element of `kind` called `name`, or a JtfsimError naming both."""
    element = getattr(spec, kind)(name)
    if element is None:
        raise JtfsimError(f"{kind.capitalize()} '{name}' not found in spec {spec.modelname!r}")
    return element


def build_spec(scenario: Scenario, path: str | Path | None = None) -> mujoco.MjSpec:
    """The model spec (the shipped MJCF, or the one at `path`) with the scenario's values written in by name."""
    if path is None:
        spec = mujoco.MjSpec.from_string(resources.model_file().read_text())
    else:
        spec = mujoco.MjSpec.from_file(str(path))
    plant = scenario.plant

    rotor_body = find(spec, "body", "rotor")
    rotor_body.inertia = [plant.rotor.inertia] * 3
    find(spec, "joint", "rotor").damping[0] = plant.rotor.damping

    sensor = find(spec, "joint", "sensor")
    sensor.stiffness[0] = plant.sensor.stiffness
    sensor.damping[0] = plant.sensor.damping

    payload = find(spec, "body", "payload")
    payload.mass = plant.link.mass
    payload.inertia = [plant.link.payload_inertia] * 3
    payload.pos = [0.0, 0.0, -plant.link.radius]  # theta_l = 0 hangs straight down
    _follow_payload(spec, plant.link.radius)

    if not plant.gravity:
        spec.option.gravity = [0.0, 0.0, 0.0]
    # a numerical failure must stay visible to the run, not be reset away (jtfsim.plant.mjwarnings)
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)

    spec.option.timestep = scenario.simulation.timestep_s
    write_actuator(find(spec, "actuator", "motor"), scenario)
    for effect in effects_of(scenario):
        effect.edit(spec)
    return spec


def write_actuator(motor, scenario: Scenario) -> None:
    """The scenario's actuator (lag, delay, torque limit) written into a motor of the spec."""
    actuator = scenario.actuator
    # the scenario checked that the control period and the delay nest in the step (timing.py)
    timestep = scenario.simulation.timestep_s
    motor.nsample = history_samples(timestep)
    # MuJoCo reads the delayed command from a time-stamped buffer (zero-order hold); with
    # round-off accumulated in d.time a read at exactly t - delay can land on either side of
    # a sample stamp, so read a hair later: the same sample, every time
    motor.delay = max(actuator.delay_s - _DELAY_GUARD * timestep, 0.0) if actuator.delay_s else 0.0
    motor.dynprm[0] = actuator.time_constant_s
    motor.ctrlrange = [-actuator.torque_limit, actuator.torque_limit]
    motor.forcerange = [-actuator.torque_limit, actuator.torque_limit]


def _follow_payload(spec: mujoco.MjSpec, radius: float) -> None:
    """Stretch the (visual-only) link bar from the axis to the payload, if the model has one."""
    bar = spec.geom("link_bar")
    if bar is not None:
        x, y, z = bar.fromto[:3]
        bar.fromto = [x, y, z, x, y, -radius]


@dataclass(frozen=True)
class JointModel:
    """A compiled model with the addresses the simulation reads and writes, found by name."""

    model: mujoco.MjModel
    xml: str
    steps_per_tick: int
    rotor_qpos: int
    rotor_dof: int
    link_qpos: int  # the sensor hinge: theta_l - theta
    sensor_dof: int
    motor: int
    link_body: int
    sensor_torque_adr: int
    effects: tuple[Effect, ...] = ()  # the plant effects the engines apply (jtfsim.plant.effects)
    name: str = "joint"  # the joint's name: its channels' suffix once a model has several

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)


def build(scenario: Scenario, path: str | Path | None = None) -> JointModel:
    """Compile the scenario's model and check the control period against the physics step."""
    spec = build_spec(scenario, path)
    try:
        model = spec.compile()
    except ValueError as err:
        raise JtfsimError(f"model: MuJoCo refused to compile ({str(err).splitlines()[0]})") from None
    steps = whole_steps(scenario.control_period_s, model.opt.timestep, "control period 1/controller.rate_hz")
    rotor = model.joint("rotor")
    sensor = model.joint("sensor")
    return JointModel(
        model=model,
        xml=spec.to_xml(),
        steps_per_tick=steps,
        rotor_qpos=int(rotor.qposadr[0]),
        rotor_dof=int(rotor.dofadr[0]),
        link_qpos=int(sensor.qposadr[0]),
        sensor_dof=int(sensor.dofadr[0]),
        motor=int(model.actuator("motor").id),
        link_body=int(model.body("link").id),
        sensor_torque_adr=int(model.sensor("sensor_torque").adr[0]) + 1,  # axis (y) component
        effects=effects_of(scenario),
    )
