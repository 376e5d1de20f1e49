"""The serial engine: one compiled scenario, every joint, through the fixed-rate controller against MuJoCo.

The tick is `jtfsim.sim.tick`'s, on plain Python floats (`.item`), joint after joint; the run
policy is the `Monitor`'s; the columns and metrics `jtfsim.sim.per_joint`'s.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Callable

import mujoco
import numpy as np

from jtfsim.assembly import Setup
from jtfsim.plant import mjwarnings
from jtfsim.sim import per_joint, tick
from jtfsim.sim.compiled_effects import SerialPeriod, channel_log
from jtfsim.sim.compiled_tick import WholeRun
from jtfsim.sim.effect_steps import channel_columns, channel_values, summed_torque
from jtfsim.sim.monitor import Ending, Monitor
from jtfsim.sim.result import RunResult
from jtfsim.sim.sensing import Sampler, SensorErrors, SensorTorque

_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION
_WIDTH = 6  # logged per joint and tick: theta, deflection, tau_s, tau_s measured, u, tau_d


def run(setup: Setup, observe: Callable[[int, mujoco.MjModel, mujoco.MjData], None] | None = None) -> RunResult:
    """Simulate a compiled scenario to its duration or to divergence; never raises for an unstable loop.

    `observe(k, model, data)`, if given, is called after tick k's physics (a viewer, pacing the
    loop to the wall clock); it may raise to abandon the run. Forces it applies through
    `data.xfrc_applied` (a viewer's mouse perturbation) act on the run like any disturbance.
    """
    scenario, mechanism = setup.scenario, setup.mechanism
    monitor = Monitor.for_scenario(scenario)
    m = mechanism.model
    pick_up = tick.pick_up_tick(scenario)
    if pick_up is not None:
        m = copy.copy(m)  # the payload changes mid-run: never in the setup's own model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, setup.state, _INTEGRATION)
    units, joints = mechanism.joints, setup.joints
    n = len(units)
    # plant effects: torques evaluated at every physics step, channels logged at the tick
    effects = [[e.for_run() for e in u.effects] for u in units]  # an effect with state gets this run's own
    stepped = [
        (u.rotor_qpos, u.rotor_dof, u.motor_state, own)
        for u, own in ((u, [e for e in own if e.steps_torque]) for u, own in zip(units, effects, strict=True))
        if own
    ]
    logged_effects = [[e for e in own if e.channels] for own in effects]
    effect_logs: list[list[tuple[float, ...]]] = [[] for _ in units]
    logging = [
        (4 * i, own, out, u.rotor_dof, u.motor_state)
        for i, (own, out, u) in enumerate(zip(logged_effects, effect_logs, units, strict=True))
        if own
    ]
    whole = None
    if observe is None and pick_up is None:  # the whole run compiled, where it is exactly this loop
        whole = WholeRun.for_run(setup, m, d, monitor, stepped)
    if whole is not None:
        ending, logged, rates = whole()
        for at, own, out, _, _ in logging:  # the channels from the logged tick values, as the loop forms them
            tick_values = logged[:, at], rates[:, at // 4], logged[:, 5 * n + at // 4]
            channels = channel_log(own, *tick_values)
            out.extend(map(functools.partial(channel_values, own), *(x.tolist() for x in tick_values)) if channels is None else channels)
        return _result(setup, monitor, d, ending, logged, logged_effects, effect_logs)
    law = setup.law.kernel()
    for j, joint in enumerate(setup.joints):
        if joint.preset is not None:
            law.preset(j, *joint.preset)
    samplers = [
        Sampler(j.sensor_noise, j.scenario.controller.encoder_resolution_rad, SensorErrors.of(j.scenario)) for j in joints
    ]
    samples = [s.sample if s.active else None for s in samplers]
    refs = [j.reference.tolist() for j in joints]
    references = list(zip(*refs, strict=True))  # each tick's references of every joint, in one tuple
    dists = [j.disturbance.tolist() if j.disturbance.any() else None for j in joints]
    limits = [j.scenario.joint_torque_limit for j in joints]
    n_ticks = len(refs[0])
    qpos, qvel, act, ctrl, xfrc, qfrc = d.qpos, d.qvel, d.act, d.ctrl, d.xfrc_applied, d.qfrc_applied
    sensors = [SensorTorque.at(m, u.sensor_dof) for u in units]
    compiled = SerialPeriod.for_run(m, d, stepped)
    # per joint: (rotor angle, deflection, sensor rate, -k_s, c_s, sample) addresses and values
    reads = [
        (u.rotor_qpos, u.link_qpos, u.sensor_dof, s.neg_stiffness, s.damping, sample)
        for u, s, sample in zip(units, sensors, samples, strict=True)
    ]
    motors, motor_states = [u.motor for u in units], [u.motor_state for u in units]
    pushes = [(u.link_body, u.axis, dist) for u, dist in zip(units, dists, strict=True) if dist is not None]
    on_limit = [(i, limit, -limit) for i, limit in enumerate(limits)]
    steps = mechanism.steps_per_tick
    bound = monitor.max_error_rad
    block, blocks_to_limit_cycle = monitor.block_ticks, monitor.blocks_to_limit_cycle
    saturated_in_block, saturated_blocks, until_block_end = False, 0, block
    step, update = mujoco.mj_step, law.update
    log: list[tuple[float, ...]] = []
    ending = Ending("", n_ticks)
    for k in range(n_ticks):
        if k == pick_up:
            tick.set_payload(m.body(mechanism.payload_body), scenario.chain.payload.mass)
        # sample every joint at the tick, from the state: the law samples and applies at the
        # same instant, its command held for the whole control period
        row: list[float] = []
        measured_theta, measured_tau = [], []
        for ri, li, sdof, neg_stiffness, damping, sample in reads:
            theta = qpos.item(ri)
            deflection = qpos.item(li)
            tau_s = neg_stiffness * deflection - damping * qvel.item(sdof)
            if sample is not None:
                theta_m, tau_m = sample(theta, tau_s)
                measured_theta.append(theta_m)
                measured_tau.append(tau_m)
                row += (theta, deflection, tau_s, tau_m)
            else:
                measured_theta.append(theta)
                measured_tau.append(tau_s)
                row += (theta, deflection, tau_s, tau_s)
        reference = references[k]
        us = update(reference, measured_theta, measured_tau)
        row += us
        for adr in motor_states:
            row.append(act.item(adr))
        log.append(tuple(row))  # a tuple: the log's memory is what limits.py budgets
        for at, own, out, rotor_dof, state in logging:
            out.append(channel_values(own, row[at], qvel.item(rotor_dof), act.item(state)))
        failed = None
        for i in range(n):
            theta, u = row[4 * i], us[i]
            if not abs(reference[i] - theta) <= bound or u != u:  # a NaN angle or command fails too
                failed = (theta, u)
                break
        if failed is not None:
            ending = monitor.error_exit(k, *failed)
            break
        for motor, u in zip(motors, us, strict=True):
            ctrl[motor] = u
        for body, axis, dist in pushes:
            xfrc[body, 4] = axis * dist[k]
        if compiled is not None:
            compiled(steps)  # the same torques and steps, compiled (jtfsim.sim.compiled_effects)
        elif stepped:
            for _ in range(steps):  # each effect's torque from the state at the physics step
                for ri, rotor_dof, state, own in stepped:
                    qfrc[rotor_dof] = summed_torque(own, qpos.item(ri), qvel.item(rotor_dof), act.item(state))
                step(m, d)
        else:
            step(m, d, steps)
        if observe is not None:
            observe(k, m, d)
        for i, high, low in on_limit:
            if us[i] == high or us[i] == low:
                saturated_in_block = True
                break
        until_block_end -= 1
        if not until_block_end:
            until_block_end = block
            saturated_blocks = saturated_blocks + 1 if saturated_in_block else 0
            saturated_in_block = False
            if saturated_blocks >= blocks_to_limit_cycle:
                ending = monitor.limit_cycle_exit(k)
                break

    logged = np.array(log[: ending.ticks], dtype=float).reshape(-1, _WIDTH * n)
    return _result(setup, monitor, d, ending, logged, logged_effects, effect_logs)


def _result(setup: Setup, monitor: Monitor, d, ending: Ending, logged: np.ndarray, logged_effects, effect_logs) -> RunResult:
    """The run's result from its log (a row of `_WIDTH` values per joint and tick) and its effects' channels."""
    # the warnings MuJoCo counted up to the run's last physics step (the state's non-finite
    # values are caught by the tests above; autoreset is off, jtfsim.plant.mjwarnings)
    ending = monitor.numerical(ending, mjwarnings.counts(d))
    joints = setup.joints
    n = len(joints)
    out = []
    for i, joint in enumerate(joints):
        samples_at = 4 * i
        own = {
            "reference": joint.reference,
            "theta": logged[:, samples_at],
            "theta_link": logged[:, samples_at] + logged[:, samples_at + 1],
            "tau_s": logged[:, samples_at + 2],
            "tau_s_measured": logged[:, samples_at + 3],
            "u": logged[:, 4 * n + i],
            "tau_d": logged[:, 5 * n + i],
            "disturbance": joint.disturbance,
        }
        if logged_effects[i]:
            own.update(channel_columns(logged_effects[i], effect_logs[i], ending.ticks))
        out.append(own)
    return per_joint.result(setup, monitor, ending, out)
