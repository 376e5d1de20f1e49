"""The single-run engine: one compiled scenario through the fixed-rate controller against MuJoCo."""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from jtfsim.arm_setup import ArmSetup
from jtfsim.plant import mjwarnings
from jtfsim.setup import Setup
from jtfsim.sim import arm
from jtfsim.sim.effect_steps import channel_columns, channel_values, summed_torque
from jtfsim.sim.monitor import Ending, Monitor
from jtfsim.sim.result import RunResult
from jtfsim.sim.sensing import Sampler, SensorErrors, SensorTorque

_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


def run(
    setup: Setup | ArmSetup, observe: Callable[[int, mujoco.MjModel, mujoco.MjData], None] | None = None
) -> RunResult:
    """Simulate a compiled scenario to its duration or to divergence; never raises for an unstable loop.

    `observe(k, model, data)`, if given, is called after tick k's physics (a viewer, pacing the
    loop to the wall clock); it may raise to abandon the run. Forces it applies through
    `data.xfrc_applied` (a viewer's mouse perturbation) act on the run like any disturbance.
    """
    if isinstance(setup, ArmSetup):
        return arm.run(setup, observe)
    scenario, joint, start = setup.scenario, setup.joint, setup.start
    controller = setup.law.kernel()
    if start.preset is not None:
        controller.preset(*start.preset)
    monitor = Monitor.for_scenario(scenario)
    m = joint.model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, start.state, _INTEGRATION)
    sampler = Sampler(start.sensor_noise, scenario.controller.encoder_resolution_rad, SensorErrors.of(scenario))
    ref, dist = start.reference.tolist(), start.disturbance.tolist()
    n_ticks = len(ref)

    qpos, qvel, act, ctrl, xfrc = d.qpos, d.qvel, d.act, d.ctrl, d.xfrc_applied
    ri, li, sdof, motor, link = (
        joint.rotor_qpos,
        joint.link_qpos,
        joint.sensor_dof,
        joint.motor,
        joint.link_body,
    )
    sensor = SensorTorque.of(joint)
    neg_stiffness, damping = sensor.neg_stiffness, sensor.damping
    # tau_d = gain x actuator state (filterexact, gain 1, no bias): the actuator_force of the
    # tick's own forward pass, read here without one
    act_adr = int(m.actuator_actadr[motor])
    steps = joint.steps_per_tick
    bound, limit = monitor.max_error_rad, monitor.torque_limit
    block, blocks_to_limit_cycle = monitor.block_ticks, monitor.blocks_to_limit_cycle
    saturated_in_block, saturated_blocks, until_block_end = False, 0, block
    step = mujoco.mj_step
    # plant effects: torques evaluated at every physics step, channels logged at the tick
    effects = [e.for_run() for e in joint.effects]  # an effect with state gets this run's own
    stepped = [e for e in effects if e.steps_torque]
    logged_effects = [e for e in effects if e.channels]
    rotor_dof, qfrc = joint.rotor_dof, d.qfrc_applied
    effect_log: list[tuple[float, ...]] = []
    update = controller.update
    sample = sampler.sample if sampler.active else None
    disturbed = any(dist)
    log = []
    append = log.append
    ending = Ending("", n_ticks)
    # the hot loop: one MuJoCo call per tick, plain Python floats (.item), no allocation but
    # the log tuple. The state read here is the state at the tick: the controller samples
    # and applies at the same instant, held for the whole control period.
    for k in range(n_ticks):
        theta = qpos.item(ri)
        deflection = qpos.item(li)
        tau_s = neg_stiffness * deflection - damping * qvel.item(sdof)
        theta_m, tau_m = (theta, tau_s) if sample is None else sample(theta, tau_s)
        u = update(ref[k], theta_m, tau_m)
        append((theta, deflection, tau_s, tau_m, u, act.item(act_adr)))
        if logged_effects:
            effect_log.append(channel_values(logged_effects, theta, qvel.item(rotor_dof), act.item(act_adr)))
        if not abs(ref[k] - theta) <= bound or u != u:  # a NaN angle or command fails too
            ending = monitor.error_exit(k, theta, u)
            break
        ctrl[motor] = u
        if disturbed:
            xfrc[link, 4] = dist[k]
        if stepped:
            for _ in range(steps):  # each effect's torque from the state at the physics step
                qfrc[rotor_dof] = summed_torque(stepped, qpos.item(ri), qvel.item(rotor_dof), act.item(act_adr))
                step(m, d)
        else:
            step(m, d, steps)
        if observe is not None:
            observe(k, m, d)
        if u == limit or u == -limit:
            saturated_in_block = True
        until_block_end -= 1
        if not until_block_end:
            until_block_end = block
            saturated_blocks = saturated_blocks + 1 if saturated_in_block else 0
            saturated_in_block = False
            if saturated_blocks >= blocks_to_limit_cycle:
                ending = monitor.limit_cycle_exit(k)
                break

    # the warnings MuJoCo counted up to the run's last physics step (the state's non-finite
    # values are caught by the tests above; autoreset is off, jtfsim.plant.mjwarnings)
    ending = monitor.numerical(ending, mjwarnings.counts(d))
    logged = np.array(log[: ending.ticks], dtype=float).reshape(-1, 6)
    timeseries = monitor.timeseries(
        ending.ticks,
        reference=start.reference,
        theta=logged[:, 0],
        theta_link=logged[:, 0] + logged[:, 1],
        tau_s=logged[:, 2],
        tau_s_measured=logged[:, 3],
        u=logged[:, 4],
        tau_d=logged[:, 5],
        disturbance=start.disturbance,
    )
    if logged_effects:
        timeseries.update(channel_columns(logged_effects, effect_log, ending.ticks))
    return RunResult(scenario, joint.xml, timeseries, monitor.metrics(timeseries, ending))

