"""The composition root: run one scenario through the fixed-rate controller against MuJoCo."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from jtfsim import model as joint_model
from jtfsim import signals, stability
from jtfsim.controller import JointController, Sampler
from jtfsim.feedback import pid_gains, torque_filter
from jtfsim.filters import DiscreteFilter
from jtfsim.scenario import Scenario

# logged per tick, in this order (units: s, rad, rad, rad, N m, N m, N m, N m, N m)
CHANNELS = ("t", "reference", "theta", "theta_link", "tau_s", "tau_s_measured", "u", "tau_d", "disturbance")


@dataclass
class RunResult:
    """What one run produced: the resolved scenario, the compiled model, the time series and metrics."""

    scenario: Scenario
    model_xml: str
    timeseries: dict[str, np.ndarray]
    metrics: dict[str, float | bool | str] = field(default_factory=dict)


def make_controller(scenario: Scenario, q: DiscreteFilter | None = None) -> JointController:
    """The scenario's controller, with Q designed (or taken from `q`)."""
    q = torque_filter(scenario) if q is None else q
    return JointController(pid_gains(scenario), q, scenario.actuator.torque_limit)


@dataclass
class Start:
    """What a run fixes before its first tick (shared with the batch engine, bit for bit)."""

    reference: np.ndarray  # per tick [rad]
    disturbance: np.ndarray  # per tick [N m]
    sensor_noise: np.ndarray | None  # per tick [N m]; None: no noise
    preset: tuple[float, float, float] | None  # JointController.preset(theta, integral, derivative)


def prepare(scenario: Scenario, jm, d: mujoco.MjData) -> Start:
    """Put `d` (fresh or reset) in the initial state and draw the run's seeded signals."""
    m = jm.model
    rate = scenario.controller.rate_hz
    n_ticks = round(scenario.duration_s * rate)
    t_ticks = np.arange(n_ticks) / rate
    # independent seeded streams, so adding sensor noise does not change the disturbance
    disturbance_rng, sensor_rng, reference_rng = map(
        np.random.default_rng, np.random.SeedSequence(scenario.seed).spawn(3)
    )
    ref = signals.reference(scenario.reference, t_ticks, reference_rng)
    dist = signals.disturbance(scenario.disturbance, t_ticks, rate, disturbance_rng)
    rms = scenario.controller.sensor_noise_rms
    noise = sensor_rng.standard_normal(n_ticks) * rms if rms > 0 else None
    preset = None
    if scenario.start_on_reference and n_ticks:
        rate0 = signals.reference_rate(scenario.reference, 0.0)
        d.qpos[jm.rotor_qpos] = ref[0]
        d.qvel[jm.rotor_dof] = rate0
        # the controller already tracking: the filtered derivative at its steady value -kd rate,
        # the integrator holding what that and the rotor friction need (the joint as if it had
        # been following the reference all along, as the paper's ramp experiment assumes)
        kd = scenario.controller.pid.kd
        preset = (float(ref[0]), (kd + scenario.plant.rotor.damping) * rate0, -kd * rate0)
    mujoco.mj_forward(m, d)
    # a consistent (all-zero) command history: the actuator has been idle before t = 0
    history = m.actuator_history[jm.motor]
    mujoco.mj_initCtrlHistory(m, d, jm.motor, None, np.zeros((history[0], 1)))
    return Start(ref, dist, noise, preset)


def run(scenario: Scenario, *, q: DiscreteFilter | None = None, jm=None) -> RunResult:
    """Simulate `scenario` to its duration or to divergence; never raises for an unstable loop."""
    jm = joint_model.build(scenario) if jm is None else jm
    controller = make_controller(scenario, q)
    m = jm.model
    d = mujoco.MjData(m)
    start = prepare(scenario, jm, d)
    if start.preset is not None:
        controller.preset(*start.preset)
    sampler = Sampler(start.sensor_noise, scenario.controller.encoder_resolution_rad)
    rate = scenario.controller.rate_hz
    ref, dist = start.reference.tolist(), start.disturbance.tolist()
    n_ticks = len(ref)

    qpos, qvel, act, ctrl, xfrc = d.qpos, d.qvel, d.act, d.ctrl, d.xfrc_applied
    ri, li, sdof, motor, link = jm.rotor_qpos, jm.link_qpos, jm.sensor_dof, jm.motor, jm.link_body
    # the sensor hinge's spring-damper torque, exactly as MuJoCo forms qfrc_passive: the
    # axis component of the MJCF torque sensor (tests check both)
    stiffness = float(m.jnt_stiffness[m.dof_jntid[sdof]])
    damping = float(m.dof_damping[sdof])
    # tau_d = gain x actuator state (filterexact, gain 1, no bias): the actuator_force of the
    # tick's own forward pass, read here without one
    act_adr = int(m.actuator_actadr[motor])
    steps = jm.steps_per_tick
    bound = scenario.stability.max_error_rad
    limit = scenario.actuator.torque_limit
    block = max(1, round(stability.SATURATION_BLOCK_S * rate))
    blocks_to_limit_cycle = stability.blocks_to_limit_cycle(scenario.stability.max_saturated_s)
    saturated_in_block, saturated_blocks, until_block_end = False, 0, block
    step = mujoco.mj_step
    update = controller.update
    sample = sampler.sample if sampler.active else None
    disturbed = any(dist)
    log = []
    append = log.append
    reason = ""
    # the hot loop: one MuJoCo call per tick, plain Python floats (.item), no allocation but
    # the log tuple. The state read here is the state at the tick: the controller samples
    # and applies at the same instant, held for the whole control period.
    for k in range(n_ticks):
        theta = qpos.item(ri)
        deflection = qpos.item(li)
        tau_s = -stiffness * deflection - damping * qvel.item(sdof)
        theta_m, tau_m = (theta, tau_s) if sample is None else sample(theta, tau_s)
        u = update(ref[k], theta_m, tau_m)
        append((theta, deflection, tau_s, tau_m, u, act.item(act_adr)))
        if not abs(ref[k] - theta) <= bound:  # also catches NaN
            if math.isfinite(theta) and math.isfinite(u):
                reason = stability.error_bound_reason(bound)
            else:
                reason = stability.NON_FINITE
                log.pop()
            break
        ctrl[motor] = u
        if disturbed:
            xfrc[link, 4] = dist[k]
        step(m, d, steps)
        if u == limit or u == -limit:
            saturated_in_block = True
        until_block_end -= 1
        if not until_block_end:
            until_block_end = block
            saturated_blocks = saturated_blocks + 1 if saturated_in_block else 0
            saturated_in_block = False
            if saturated_blocks >= blocks_to_limit_cycle:
                reason = stability.limit_cycle_reason(scenario.stability.max_saturated_s)
                break

    n = len(log)
    logged = np.array(log, dtype=float).reshape(n, 6)
    timeseries = {
        "t": np.arange(n) / rate,
        "reference": np.asarray(ref[:n], dtype=float),
        "theta": logged[:, 0].copy(),
        "theta_link": logged[:, 0] + logged[:, 1],
        "tau_s": logged[:, 2].copy(),
        "tau_s_measured": logged[:, 3].copy(),
        "u": logged[:, 4].copy(),
        "tau_d": logged[:, 5].copy(),
        "disturbance": np.asarray(dist[:n], dtype=float),
    }
    return RunResult(scenario, jm.xml, timeseries, run_metrics(scenario, timeseries, reason))


def run_metrics(scenario: Scenario, ts: dict[str, np.ndarray], divergence: str) -> dict:
    """Verdict and error metrics of a run."""
    error = ts["reference"] - ts["theta"]
    rate = scenario.controller.rate_hz
    growth = stability.envelope_growth_rate(ts["t"], error, ts["u"], scenario.actuator.torque_limit, rate)
    diverged = bool(divergence)
    stable = not diverged and (growth is None or growth <= scenario.stability.growth_threshold_per_s)
    n = error.size
    return {
        "stable": stable,
        "diverged": diverged,
        "verdict": "stable" if stable else "unstable",
        "divergence": divergence,
        "rms_error_rad": float(np.sqrt(np.mean(error**2))) if n else 0.0,
        "max_abs_error_rad": float(np.max(np.abs(error))) if n else 0.0,
        "growth_rate_per_s": growth,
        "final_time_s": float(ts["t"][-1] + 1 / rate) if n else 0.0,
        "saturated_fraction": float(np.mean(np.abs(ts["u"]) >= scenario.actuator.torque_limit)) if n else 0.0,
        "rms_motor_torque": float(np.sqrt(np.mean(ts["tau_d"] ** 2))) if n else 0.0,
    }
