"""Compile an arm scenario: the arm's model, one control law per joint, signals and start state.

Each joint's law is built from a one-joint scenario derived from the arm's (`Scenario.joint`):
the same rotor, sensor, actuator and controller, the joint's own reference, and, for an
H-infinity Q, the load-inertia range the arm section resolved for that joint (the
load-decoupling design, `w1: load`). So every joint gets exactly the law, design cache and
design the one-joint testbed builds; `jtfsim.setup.compile` hands an arm scenario here with
its way of building a law (no import back into jtfsim.setup).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from jtfsim.errors import JtfsimError
from jtfsim.plant.arm import JOINTS, ArmModel, build
from jtfsim.scenario import NoDisturbance, Scenario, signals

_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


@dataclass(frozen=True, eq=False)
class ArmJointSetup:
    """One joint's compiled controller: its one-joint scenario, Q, its design and its law."""

    scenario: Scenario
    torque_filter: Any  # DiscreteFilter
    design: Any  # TorqueFilterDesign or None
    law: Any
    reference: np.ndarray  # per tick [rad]
    sensor_noise: np.ndarray | None  # per tick [N m]
    preset: tuple[float, float, float, float] | None


@dataclass(frozen=True, eq=False)
class ArmSetup:
    """A compiled arm scenario (the arm's counterpart of `jtfsim.setup.Setup`)."""

    scenario: Scenario
    arm: ArmModel
    joints: tuple[ArmJointSetup, ...]
    state: np.ndarray  # MuJoCo integration state at t = 0

    @property
    def design(self):
        """Joint 1's H-infinity design (the one `Setup.design` readers look for), or None."""
        return self.joints[0].design

    @property
    def torque_filter(self):
        """Joint 1's Q (the one `Setup.torque_filter` readers look for)."""
        return self.joints[0].torque_filter


def start_angles(scenario: Scenario) -> tuple[float, ...]:
    """The joints' reference angles at t = 0 (where the arm starts) [rad]."""
    t0 = np.zeros(1)
    refs = [scenario.joint(i).reference for i in range(1, scenario.n_joints + 1)]
    return tuple(float(signals.reference(r, t0, np.random.default_rng(0))[0]) for r in refs)


def compile_arm(scenario: Scenario, law_of: Callable[[Scenario], tuple[Any, Any, Any]]) -> ArmSetup:
    """Everything an arm run needs; `law_of(one_joint_scenario)` gives (Q, design, law)."""
    refused = _refused(scenario)
    if refused:
        raise JtfsimError(refused)
    model = build(scenario)
    n_ticks = scenario.n_ticks
    t_ticks = np.arange(n_ticks) / scenario.controller.rate_hz
    # one seeded stream per joint and signal, so a joint's noise does not shift the other's
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(scenario.seed).spawn(2 * len(JOINTS))]
    m = model.model
    d = mujoco.MjData(m)
    joints = []
    rms = scenario.controller.sensor_noise_rms
    for i, addresses in zip(JOINTS, model.joints, strict=True):
        own = scenario.joint(i)
        q, design, law = law_of(own)
        reference = signals.reference(own.reference, t_ticks, streams[2 * i - 2])
        noise = streams[2 * i - 1].standard_normal(n_ticks) * rms if rms > 0 else None
        preset = None
        if scenario.start_on_reference and n_ticks:
            preset = place_on_reference(d, addresses.rotor_qpos, addresses.rotor_dof, own, float(reference[0]))
        joints.append(ArmJointSetup(own, q, design, law, reference, noise, preset))
    mujoco.mj_forward(m, d)
    for addresses in model.joints:  # an idle actuator before t = 0
        history = m.actuator_history[addresses.motor]
        mujoco.mj_initCtrlHistory(m, d, addresses.motor, None, np.zeros((history[0], 1)))
    state = np.empty(mujoco.mj_stateSize(m, _INTEGRATION))
    mujoco.mj_getState(m, d, state, _INTEGRATION)
    return ArmSetup(scenario, model, tuple(joints), state)


def _refused(scenario: Scenario) -> str | None:
    """What the arm's engines cannot run yet, as a one-line message (None: runs)."""
    for i in range(1, scenario.n_joints + 1):
        own = scenario.joint(i)
        if own.plant.effects:
            return "plant.effects: the arm takes no plant effects yet (give an empty list)"
        if own.actuator.unmodelled is not None:
            return "actuator.unmodelled: the arm's actuators take no unmodelled dynamics yet (leave it out)"
        if own.controller.law != "pid_jtf":
            return f"controller.law: the arm runs pid_jtf on each joint, not {own.controller.law}"
    if not isinstance(scenario.disturbance, NoDisturbance):
        return "disturbance: the arm takes no external disturbance yet (type: none)"
    if scenario.n_joints != 2:
        return f"mechanism.links: the arm's engine runs two links, not {scenario.n_joints}"
    return None


def place_on_reference(d: mujoco.MjData, rotor_qpos: int, rotor_dof: int, scenario: Scenario, r0: float):
    """Put a rotor on its reference's angle r0 and rate at t = 0; the PID preset that goes with it."""
    rate0 = signals.reference_rate(scenario.reference, 0.0)
    d.qpos[rotor_qpos] = r0
    d.qvel[rotor_dof] = rate0
    return bumpless_preset(scenario, r0, rate0)


def bumpless_preset(scenario: Scenario, r0: float, rate0: float) -> tuple[float, float, float, float]:
    """The PID state of a joint that has been tracking r0 at rate0 (no gravity model: the
    integrator holds only what the setpoint weights and the rotor friction need)."""
    pid = scenario.controller.pid
    weight = pid.setpoint_weight
    derivative = pid.kd * (weight.d - 1.0) * rate0
    integral = scenario.plant.rotor.damping * rate0 - derivative - pid.kp * (weight.p - 1.0) * r0
    return (r0, r0, integral, derivative)
