"""Compile a scenario into everything a run needs: the one way to build a run.

`compile(scenario)` builds the MuJoCo model (checking the physics step against the delay
and the control period), the PID gains, the discrete torque filter Q (designing the
H-infinity one if asked, through the design cache), the run's seeded signals and its start
state. Both simulation engines, the linear analysis and the sweeps take a `Setup`; nothing
downstream builds one in another way.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np

from jtfsim.arm_setup import ArmSetup, compile_arm, place_on_reference
from jtfsim.controller import DiscreteFilter, PidGains, PidJtf, UserLaw
from jtfsim.controller.observer import PidCompensated
from jtfsim.errors import JtfsimError
from jtfsim.hinf.cache import DesignCache, default_cache, design_key
from jtfsim.hinf.result import TorqueFilterDesign
from jtfsim.plant import observers
from jtfsim.plant.mjcf import JointModel, build
from jtfsim.scenario import Gain, Hinf, Scenario, TransferFunction, signals

_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


@dataclass(frozen=True, eq=False)
class Start:
    """What a run fixes before its first tick (both engines start from it, bit for bit)."""

    state: np.ndarray  # the MuJoCo integration state (mjSTATE_INTEGRATION) at t = 0
    reference: np.ndarray  # per tick [rad]
    disturbance: np.ndarray  # per tick [N m]
    sensor_noise: np.ndarray | None  # per tick [N m]; None: no noise
    preset: (
        tuple[float, float, float, float] | None
    )  # JointController.preset(reference, theta, integral, derivative)


@dataclass(frozen=True, eq=False)
class Setup:
    """A compiled scenario: model, controller parts, signals and start state."""

    scenario: Scenario
    joint: JointModel
    pid: PidGains
    torque_filter: DiscreteFilter
    design: TorqueFilterDesign | None  # the H-infinity design behind torque_filter, if any
    start: Start
    law: Any  # the built control law the engines run (jtfsim.controller.law)

    def with_law(self, law: Any) -> Setup:
        """This setup running a user's law object (`jtfsim.controller.UserLaw` adapts it)."""
        return replace(self, law=UserLaw(law, self.scenario.actuator.torque_limit, self.scenario.control_period_s))


def _pid_jtf(scenario: Scenario, q: DiscreteFilter) -> PidJtf:
    return PidJtf(PidGains.from_scenario(scenario), q, scenario.actuator.torque_limit)


def _pid_dob(scenario: Scenario, q: DiscreteFilter) -> PidCompensated:
    """PID + disturbance observer (uses u and the encoder only; Q is not used)."""
    pid = PidGains.from_scenario(scenario)
    return PidCompensated(pid, observers.dob_compensator(scenario), scenario.actuator.torque_limit, "pid_dob")


def _pid_kalman(scenario: Scenario, q: DiscreteFilter) -> PidCompensated:
    """PID + the Kalman filter's estimate of the rotor-side disturbance (Q is not used)."""
    pid = PidGains.from_scenario(scenario)
    return PidCompensated(pid, observers.kalman_compensator(scenario), scenario.actuator.torque_limit, "pid_kalman")


# the built-in laws by `controller.law`, each built from the scenario and its torque filter Q:
# a new law is one module in controller/ and one line here
LAWS: dict[str, Callable[[Scenario, DiscreteFilter], Any]] = {
    "pid_jtf": _pid_jtf,
    "pid_dob": _pid_dob,
    "pid_kalman": _pid_kalman,
}


def control_law(scenario: Scenario, q: DiscreteFilter | None = None, cache: DesignCache | None = None) -> Any:
    """The scenario's built control law (its Q given, or the scenario's own through the cache)."""
    if q is None:
        q = torque_filter(scenario, cache)[0]
    return LAWS[scenario.controller.law](scenario, q)


def compile(scenario: Scenario, *, cache: DesignCache | None = None) -> Setup | ArmSetup:  # noqa: A001 - the verb
    """Everything a run of `scenario` needs; JtfsimError for anything that cannot be built.

    An arm scenario (`arm` set) compiles to an `ArmSetup` (jtfsim.arm_setup), one law per joint.

    `cache`: where H-infinity designs are looked up and stored (None: the default cache).
    """
    if scenario.chain is not None:
        return compile_arm(scenario, lambda own: _law_of(own, cache))
    joint = build(scenario)
    q, design, law = _law_of(scenario, cache)
    return Setup(scenario, joint, PidGains.from_scenario(scenario), q, design, start(scenario, joint), law)


def _law_of(scenario: Scenario, cache: DesignCache | None):
    q, design = torque_filter(scenario, cache)
    return q, design, LAWS[scenario.controller.law](scenario, q)


def torque_filter(
    scenario: Scenario, cache: DesignCache | None = None
) -> tuple[DiscreteFilter, TorqueFilterDesign | None]:
    """Q(z) of the scenario: the Tustin image of a fixed Q(s), or the H-infinity design."""
    fixed = fixed_torque_feedback(scenario)
    if fixed is not None:
        return DiscreteFilter.from_continuous(*fixed, scenario.control_period_s), None
    design = hinf_design(scenario, cache)
    if not design.stable:
        raise JtfsimError("controller.torque_feedback.hinf: the designed Q is unstable; change w1/w2")
    return design.q_discrete, design


def fixed_torque_feedback(scenario: Scenario) -> tuple[list[float], list[float]] | None:
    """(num, den) of Q(s) for the fixed forms (none 0, unity 1, a gain, {num, den}); None for H-infinity."""
    spec = scenario.controller.torque_feedback
    if spec in ("none", "unity"):
        return [0.0 if spec == "none" else 1.0], [1.0]
    if isinstance(spec, Gain):
        return [spec.gain], [1.0]
    if isinstance(spec, TransferFunction):
        return list(spec.num), list(spec.den)
    assert isinstance(spec, Hinf)
    return None


def hinf_design(scenario: Scenario, cache: DesignCache | None = None) -> TorqueFilterDesign:
    """The scenario's H-infinity design, from the cache or synthesised (and then cached)."""
    cache = default_cache() if cache is None else cache
    key = design_key(scenario)
    found = cache.get(key, scenario)
    if found is not None:
        return found
    # synthesis pulls in python-control and slycot (about a second to import): only on a miss
    from jtfsim.hinf.design import synthesise

    design = synthesise(scenario)
    cache.put(key, design)
    return design


def start(scenario: Scenario, joint: JointModel) -> Start:
    """The initial state and the run's seeded signals.

    With `start_on_reference` the joint starts at the reference's angle and rate, and the
    controller as if it had been tracking all along: the filtered derivative of c r - y at its
    steady value kd (c - 1) rate, the integrator holding what that, the proportional term's
    kp (b - 1) r and the rotor friction need (the paper's ramp experiment assumes the joint
    already follows the ramp).
    """
    m = joint.model
    rate = scenario.controller.rate_hz
    n_ticks = scenario.n_ticks
    t_ticks = np.arange(n_ticks) / rate
    # independent seeded streams, so adding sensor noise does not change the disturbance
    disturbance_rng, sensor_rng, reference_rng = map(
        np.random.default_rng, np.random.SeedSequence(scenario.seed).spawn(3)
    )
    reference = signals.reference(scenario.reference, t_ticks, reference_rng)
    disturbance = signals.disturbance(scenario.disturbance, t_ticks, rate, disturbance_rng)
    rms = scenario.controller.sensor_noise_rms
    noise = sensor_rng.standard_normal(n_ticks) * rms if rms > 0 else None
    d = mujoco.MjData(m)
    preset = None
    if scenario.start_on_reference and n_ticks:
        preset = place_on_reference(d, joint.rotor_qpos, joint.rotor_dof, scenario, float(reference[0]))
    mujoco.mj_forward(m, d)
    # a consistent (all-zero) command history: the actuator has been idle before t = 0
    history = m.actuator_history[joint.motor]
    mujoco.mj_initCtrlHistory(m, d, joint.motor, None, np.zeros((history[0], 1)))
    state = np.empty(mujoco.mj_stateSize(m, _INTEGRATION))
    mujoco.mj_getState(m, d, state, _INTEGRATION)
    return Start(state, reference, disturbance, noise, preset)
