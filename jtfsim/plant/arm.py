"""Build the two-link arm's MuJoCo model from a scenario: edit `models/arm2.xml` by name.

Each joint gets the scenario's rotor, sensor and actuator values exactly as the one-joint
model does (jtfsim.plant.mjcf); the links, the elbow motor's mass and the payload come from
the `arm` section. The joints' addresses are found by name, one `ArmJoint` per joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

from jtfsim import resources
from jtfsim.errors import JtfsimError
from jtfsim.plant import mjwarnings  # noqa: F401 - installs MuJoCo's warning handler
from jtfsim.plant.mjcf import find, write_actuator
from jtfsim.scenario import Scenario
from jtfsim.scenario.mechanism import payload_inertia
from jtfsim.scenario.timing import whole_steps

JOINTS = (1, 2)
# gravity along the joint axes: the horizontal arm (no gravity torque on either joint)
_HORIZONTAL_GRAVITY = (0.0, -9.81, 0.0)


def build_spec(scenario: Scenario) -> mujoco.MjSpec:
    """The arm's spec with the scenario's values written in by name."""
    arm = scenario.chain
    if arm is None:
        raise JtfsimError("mechanism: the scenario has no chain")
    upper, fore = arm.links
    spec = mujoco.MjSpec.from_string(resources.model_file("arm2.xml").read_text())
    plant = scenario.plant
    for i in JOINTS:
        find(spec, "body", f"rotor_{i}").inertia = [plant.rotor.inertia] * 3
        find(spec, "joint", f"rotor_{i}").damping[0] = plant.rotor.damping
        sensor = find(spec, "joint", f"sensor_{i}")
        sensor.stiffness[0] = plant.sensor.stiffness
        sensor.damping[0] = plant.sensor.damping
        write_actuator(find(spec, "actuator", f"motor_{i}"), scenario)
    find(spec, "body", "rotor_2").mass = fore.motor_mass
    for name, link in (("link_1", upper), ("link_2", fore)):
        body = find(spec, "body", name)
        body.mass, body.inertia, body.ipos = link.mass, [link.inertia] * 3, [link.com, 0.0, 0.0]
    find(spec, "body", "rotor_2").pos = [upper.length, 0.0, 0.0]
    find(spec, "body", "payload").pos = [fore.length, 0.0, 0.0]
    _stretch(spec, "link_1_bar", upper.length)
    _stretch(spec, "link_2_bar", fore.length)
    find(spec, "geom", "stator_2").pos = [upper.length, -0.08, 0.0]
    carried = arm.payload.mass if arm.payload.pick_up_s is None else 0.0
    set_payload(find(spec, "body", "payload"), carried)
    if arm.plane == "horizontal":
        spec.option.gravity = list(_HORIZONTAL_GRAVITY)
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    spec.option.timestep = scenario.simulation.timestep_s
    return spec


def set_payload(body, mass: float) -> None:
    """The tip payload (a spec body or a compiled model's body view) carrying `mass` [kg]."""
    body.mass = mass
    body.inertia = [payload_inertia(mass)] * 3


def _stretch(spec: mujoco.MjSpec, name: str, length: float) -> None:
    bar = find(spec, "geom", name)
    x, y, z = bar.fromto[:3]
    bar.fromto = [x, y, z, length, y, z]


@dataclass(frozen=True)
class ArmJoint:
    """One joint's addresses in the compiled arm (as `jtfsim.plant.mjcf.JointModel` has them)."""

    rotor_qpos: int
    rotor_dof: int
    sensor_qpos: int  # the sensor hinge: link angle minus rotor angle
    sensor_dof: int
    motor: int


@dataclass(frozen=True)
class ArmModel:
    """The compiled arm, its joints' addresses and the payload body."""

    model: mujoco.MjModel
    xml: str
    steps_per_tick: int
    joints: tuple[ArmJoint, ...]
    payload_body: int

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)


def build(scenario: Scenario) -> ArmModel:
    """Compile the scenario's arm and check the control period against the physics step."""
    spec = build_spec(scenario)
    try:
        model = spec.compile()
    except ValueError as err:
        raise JtfsimError(f"model: MuJoCo refused to compile the arm ({str(err).splitlines()[0]})") from None
    steps = whole_steps(scenario.control_period_s, model.opt.timestep, "control period 1/controller.rate_hz")
    joints = []
    for i in JOINTS:
        rotor, sensor = model.joint(f"rotor_{i}"), model.joint(f"sensor_{i}")
        joints.append(
            ArmJoint(
                int(rotor.qposadr[0]),
                int(rotor.dofadr[0]),
                int(sensor.qposadr[0]),
                int(sensor.dofadr[0]),
                int(model.actuator(f"motor_{i}").id),
            )
        )
    return ArmModel(model, spec.to_xml(), steps, tuple(joints), int(model.body("payload").id))
