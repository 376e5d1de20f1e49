"""The arm's single-run engine: two joints, one law each, against the MuJoCo arm.

The tick is the one-joint engine's (jtfsim.sim.single), joint after joint: sample each
joint's rotor angle and sensor torque at the tick, run its law, log, test, command; then the
control period's physics steps. The run policy is the `Monitor`'s: the run ends when either
joint's error leaves `stability.max_error_rad`, a value stops being finite, or either command
sits on the torque limit long enough for a limit cycle. Each joint gets its own metrics; the
arm's are the worse joint's (`combined`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable

import mujoco
import numpy as np

from jtfsim.arm_setup import ArmSetup
from jtfsim.plant import mjwarnings
from jtfsim.plant.arm import JOINTS, set_payload
from jtfsim.sim.monitor import CHANNELS, Ending, Monitor
from jtfsim.sim.result import VERDICT_OF, RunMetrics, RunResult
from jtfsim.sim.sensing import Sampler, SensorErrors, SensorTorque

_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION
# per joint and tick, in this order; the columns are these names with the joint's suffix _1, _2
JOINT_CHANNELS = ("reference", "theta", "theta_link", "tau_s", "tau_s_measured", "u", "tau_d")


def columns(joint: int) -> tuple[str, ...]:
    """The time-series columns of joint `joint` (1 or 2)."""
    return tuple(f"{name}_{joint}" for name in JOINT_CHANNELS)


def run(setup: ArmSetup, observe: Callable[[int, mujoco.MjModel, mujoco.MjData], None] | None = None) -> RunResult:
    """Simulate the arm to its duration or to divergence; never raises for an unstable loop."""
    scenario, arm = setup.scenario, setup.arm
    monitor = Monitor.for_scenario(scenario)
    m = arm.model
    pick_up = scenario.chain.payload.pick_up_s
    pick_up_tick = None if pick_up is None else round(pick_up * scenario.controller.rate_hz)
    if pick_up_tick is not None:
        m = copy.copy(m)  # the payload changes mid-run: never in the setup's own model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, setup.state, _INTEGRATION)
    laws = [j.law.kernel() for j in setup.joints]
    for law, joint in zip(laws, setup.joints, strict=True):
        if joint.preset is not None:
            law.preset(*joint.preset)
    errors = SensorErrors.of(scenario)
    resolution = scenario.controller.encoder_resolution_rad
    samplers = [Sampler(j.sensor_noise, resolution, errors) for j in setup.joints]
    samples = [s.sample if s.active else None for s in samplers]
    refs = [j.reference.tolist() for j in setup.joints]
    n_ticks = len(refs[0])
    qpos, qvel, act, ctrl = d.qpos, d.qvel, d.act, d.ctrl
    addresses = arm.joints
    sensors = [SensorTorque.at(m, a.sensor_dof) for a in addresses]
    act_adr = [int(m.actuator_actadr[a.motor]) for a in addresses]
    steps = arm.steps_per_tick
    bound, limit = monitor.max_error_rad, monitor.torque_limit
    block, blocks_to_limit_cycle = monitor.block_ticks, monitor.blocks_to_limit_cycle
    saturated_in_block, saturated_blocks, until_block_end = False, 0, block
    log: list[tuple[float, ...]] = []
    ending = Ending("", n_ticks)
    for k in range(n_ticks):
        if k == pick_up_tick:
            set_payload(m.body(arm.payload_body), scenario.chain.payload.mass)
        row: list[float] = []
        failed = None
        for i, a in enumerate(addresses):
            theta = qpos.item(a.rotor_qpos)
            deflection = qpos.item(a.sensor_qpos)
            tau_s = sensors[i].neg_stiffness * deflection - sensors[i].damping * qvel.item(a.sensor_dof)
            theta_m, tau_m = (theta, tau_s) if samples[i] is None else samples[i](theta, tau_s)
            u = laws[i].update(refs[i][k], theta_m, tau_m)
            row += (refs[i][k], theta, theta + deflection, tau_s, tau_m, u, act.item(act_adr[i]))
            if failed is None and (not abs(refs[i][k] - theta) <= bound or u != u):
                failed = (theta, u)
            ctrl[a.motor] = u
            if u == limit or u == -limit:
                saturated_in_block = True
        log.append(tuple(row))
        if failed is not None:
            ending = monitor.error_exit(k, *failed)
            break
        mujoco.mj_step(m, d, steps)
        if observe is not None:
            observe(k, m, d)
        until_block_end -= 1
        if not until_block_end:
            until_block_end = block
            saturated_blocks = saturated_blocks + 1 if saturated_in_block else 0
            saturated_in_block = False
            if saturated_blocks >= blocks_to_limit_cycle:
                ending = monitor.limit_cycle_exit(k)
                break
    ending = monitor.numerical(ending, mjwarnings.counts(d))
    width = len(JOINT_CHANNELS)
    logged = np.array(log[: ending.ticks], dtype=float).reshape(-1, width * len(JOINTS))
    named = {name: logged[:, j * width + c] for j, joint in enumerate(JOINTS) for c, name in enumerate(columns(joint))}
    return result(setup, monitor, ending, named)


def result(
    setup: ArmSetup, monitor: Monitor, ending: Ending, logged: dict[str, np.ndarray], keep_timeseries: bool = True
) -> RunResult:
    """An arm run's result from its logged columns (each at least `ending.ticks` long): the
    time series, each joint's metrics and the arm's (both engines end here)."""
    ticks = ending.ticks
    timeseries = {"t": np.arange(ticks) / monitor.rate_hz}
    for joint in JOINTS:
        for name in columns(joint):
            timeseries[name] = np.array(logged[name][:ticks], dtype=float)
    per_joint = tuple(monitor.metrics(joint_view(timeseries, joint), ending) for joint in JOINTS)
    kept = timeseries if keep_timeseries else {}
    return RunResult(setup.scenario, setup.arm.xml, kept, combined(per_joint), joint_metrics=per_joint)


def joint_view(timeseries: dict[str, np.ndarray], joint: int) -> dict[str, np.ndarray]:
    """One joint's columns under the one-joint channel names (no disturbance: zeros)."""
    view = {name: timeseries[f"{name}_{joint}"] for name in JOINT_CHANNELS}
    view["t"] = timeseries["t"]
    view["disturbance"] = np.zeros_like(timeseries["t"])
    return {name: view[name] for name in CHANNELS}


def joint_series(result: RunResult) -> list[tuple[str, str, dict[str, np.ndarray], str]]:
    """(file suffix, title, one-joint time series, verdict) per joint: one for a joint's run, two for an arm's."""
    name, ts = result.scenario.name, result.timeseries
    if not result.joint_metrics:
        return [("", name, ts, result.metrics.verdict)]
    return [
        (f"_joint{i}", f"{name}, joint {i}", joint_view(ts, i), m.verdict)
        for i, m in enumerate(result.joint_metrics, start=1)
    ]


def combined(per_joint: tuple[RunMetrics, ...]) -> RunMetrics:
    """The arm's metrics: the worse joint's. Unstable if either is, stable only if both are,
    else undetermined; the errors, growth and torques are the larger joint's."""
    flags = [m.stable for m in per_joint]
    stable = False if False in flags else (True if all(flags) else None)
    finite = not any(m.verdict == "non_finite" for m in per_joint)
    growths = [m.growth_rate_per_s for m in per_joint]
    modes = [m.dominant_mode for m in per_joint if m.dominant_mode is not None]
    first = per_joint[0]
    return RunMetrics(
        stable=stable,
        diverged=first.diverged,
        verdict=VERDICT_OF[stable] if finite else "non_finite",
        divergence=first.divergence,
        rms_error_rad=max(m.rms_error_rad for m in per_joint),
        max_abs_error_rad=max(m.max_abs_error_rad for m in per_joint),
        growth_rate_per_s=None if None in growths else max(growths),
        dominant_mode=max(modes, key=lambda mode: mode.growth_rate_per_s) if modes else None,
        stability_note="; ".join(f"joint {j}: {m.stability_note}" for j, m in zip(JOINTS, per_joint, strict=True) if m.stability_note),
        final_time_s=first.final_time_s,
        saturated_fraction=max(m.saturated_fraction for m in per_joint),
        rms_motor_torque=max(m.rms_motor_torque for m in per_joint),
    )


def error_rms(result: RunResult, joint: int, start_s: float = 0.0) -> float:
    """RMS tracking error of one joint from `start_s` on [rad] (nan for an empty span)."""
    ts = result.timeseries
    keep = ts["t"] >= start_s
    error = ts[f"reference_{joint}"][keep] - ts[f"theta_{joint}"][keep]
    return float(np.sqrt(np.mean(error**2))) if error.size else math.nan
