"""The sampled closed loop of any mechanism at a configuration: MuJoCo's linearisation, delays added exactly.

The physics step is linearised by MuJoCo (`mjd_transitionFD`, centred differences) on the
compiled mechanism without its delay buffers (MuJoCo refuses actuators with a history); each
joint's delay is then put back exactly on the physics-step grid the simulation runs on:
physics step j of control tick k applies joint i's command of tick ``k + floor((j - D_i) / N)``
(``D_i`` steps of delay, ``N`` steps per tick), as MuJoCo's time-stamped buffer does. The
control period's map is the product of the steps' maps; the mechanism's law (every joint's,
or a user's over all joints) closes the loop through its `Realisation` on the joints' rotor
angles and sensor torques. Its poles decide stability, at the configuration the mechanism
starts in (the reference angles at t = 0). A link on its wall's edge is refused: the centred
difference would straddle the contact (`jtfsim.linear.wall_edge`). numpy only (python-control for margins).

For the one-joint link this is the same loop as the analytic model (`jtfsim.linear.loop`,
the exactly sampled continuous plant), up to MuJoCo's integrator: the analytic one stays the
link's reference (the H-infinity design's nominal plant and `linearize`'s answer for a link).
The analytic loop on the stepped plant (`jtfsim.plant.stepped`, MuJoCo's step in closed form)
is this loop to round-off, pole by pole (docs/mechanisms.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from jtfsim.controller import realisation_of
from jtfsim.errors import JtfsimError
from jtfsim.linear import wall_edge
from jtfsim.linear.equilibrium import hold_still
from jtfsim.plant.mjcf import build_spec, unit_names
from jtfsim.scenario import Scenario, signals

FD_EPSILON = 1e-6  # mjd_transitionFD's perturbation (centred): the step is smooth in the state off a wall's edge


@dataclass(frozen=True)
class MechanismLoop:
    """The mechanism's sampled closed loop: its state matrix, poles and the dominant mode."""

    a: np.ndarray
    poles: np.ndarray  # z-plane
    dt: float
    max_pole_magnitude: float
    stable: bool
    dominant_frequency_hz: float
    growth_rate_per_s: float  # ln|z_dom| / dt


def start_angles(scenario: Scenario) -> tuple[float, ...]:
    """The joints' reference angles at t = 0 (where the mechanism starts) [rad]."""
    t0 = np.zeros(1)
    refs = [scenario.joint(i).reference for i in range(1, scenario.n_joints + 1)]
    return tuple(float(signals.reference(r, t0, np.random.default_rng(0))[0]) for r in refs)


def step_jacobians(scenario: Scenario, configuration: tuple[float, ...] | None = None):
    """(A, B, model) of one physics step about the mechanism held still at `configuration` (rotor
    angles; None: the start) at its loaded equilibrium (`jtfsim.linear.equilibrium`: the sensors
    deflected by the static load, each actuator's state and command the holding torque, as the
    loop's integrators settle), state [dq, qvel, act], inputs the joints' commands."""
    spec = build_spec(scenario)
    names = unit_names(scenario)
    for unit in names:
        motor = spec.actuator(unit.motor)
        motor.nsample, motor.delay = 0, 0.0
    m = spec.compile()
    d = mujoco.MjData(m)
    angles = start_angles(scenario) if configuration is None else configuration
    for unit, angle in zip(names, angles, strict=True):
        d.qpos[m.joint(unit.rotor).qposadr[0]] = angle
    rotors = [int(m.joint(unit.rotor).dofadr[0]) for unit in names]
    sensors = [int(m.joint(unit.sensor).dofadr[0]) for unit in names]
    motors = [m.actuator(unit.motor).id for unit in names]
    holding = hold_still(m, d, rotors, sensors)
    _refuse_an_edge(scenario, m, d, names)
    d.ctrl[motors] = holding  # a joint torque, as the actuator's state (filterexact, gain 1/N, gear N)
    d.act[m.actuator_actadr[motors]] = holding
    mujoco.mj_forward(m, d)
    n = 2 * m.nv + m.na
    a, b = np.zeros((n, n)), np.zeros((n, m.nu))
    mujoco.mjd_transitionFD(m, d, FD_EPSILON, True, a, b, None, None)
    return a, b[:, motors], m


def _refuse_an_edge(scenario: Scenario, m, d, names) -> None:
    """Refuse a link on its wall's edge: the centred difference would straddle it and hold half the
    wall (docs/contact.md); `jtfsim.linear.contact` linearises each side."""
    if scenario.environment.type == "none":
        return
    unit = names[0]  # an environment is the one-joint link's
    link = float(d.qpos[m.joint(unit.rotor).qposadr[0]] + d.qpos[m.joint(unit.sensor).qposadr[0]])
    if wall_edge.on_edge(scenario.environment, link, FD_EPSILON):
        raise JtfsimError(wall_edge.refusal(
            "the N-joint loop", scenario.environment, link, "jtfsim.linear.contact's free_loop and contact_loop are its sides"
        ))


def tick_map(a: np.ndarray, b: np.ndarray, steps: int, delay_steps):
    """The control tick's map ``z_{k+1} = Phi z_k + sum_m G_m u_{k-m}`` as (Phi, [G_0, G_1, ...]);
    `delay_steps`: one delay for every input, or one per input (column of b)."""
    delays = [delay_steps] * b.shape[1] if isinstance(delay_steps, int) else list(delay_steps)
    lags = [[-math.floor((j - delay) / steps) for delay in delays] for j in range(steps)]
    g = [np.zeros_like(b) for _ in range(max(max(row) for row in lags) + 1)]
    phi = np.eye(a.shape[0])
    for j in range(steps):  # z after step j: a z + b u_(lag of step j)
        phi = a @ phi
        g = [a @ gm for gm in g]
        if len(set(lags[j])) == 1:
            g[lags[j][0]] += b
        else:
            for column, lag in enumerate(lags[j]):
                g[lag][:, column] += b[:, column]
    return phi, g


@dataclass(frozen=True)
class MechanismSampledLoop:
    """x_{k+1} = a x_k + b r_k, theta_k = c x_k at the ticks: inputs the joints' references,
    outputs their rotor angles; ``command`` maps x to the commands u_k (one row per joint)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    command: np.ndarray  # K: u_k = K x_k + K_r r_k
    command_from_reference: np.ndarray  # K_r
    command_input: np.ndarray  # how u_k enters x_{k+1}: a = (the loop open at the commands) + command_input K
    dt: float
    plant_states: int  # z: MuJoCo's [dq, qvel, act], first in x


def sampled_loop(setup, configuration: tuple[float, ...] | None = None) -> MechanismSampledLoop:
    """The mechanism's sampled closed loop with the setup's law (its realisation), at `configuration`."""
    scenario = setup.scenario
    a_h, b_h, m = step_jacobians(scenario, configuration)
    h = float(m.opt.timestep)
    steps = setup.mechanism.steps_per_tick
    delays = [round(j.scenario.actuator.delay_s / h) for j in setup.joints]
    phi, g = tick_map(a_h, b_h, steps, delays[0] if len(set(delays)) == 1 else delays)
    nz, nu, lags = phi.shape[0], len(setup.joints), len(g) - 1
    law = realisation_of(setup.law)
    size = law.a.shape[0]
    total = nz + nu * lags + size
    # measured rows over z: theta_i and tau_s_i = -k dq_sensor - c v_sensor
    rows = []
    for unit in setup.mechanism.joints:
        rotor, sensor = unit.rotor_dof, unit.sensor_dof
        theta, tau = np.zeros(nz), np.zeros(nz)
        theta[rotor] = 1.0
        tau[sensor] = -m.jnt_stiffness[m.dof_jntid[sensor]]
        tau[m.nv + sensor] = -m.dof_damping[sensor]
        rows.append((theta, tau))
    # u_k = K x_k + K_r r_k: each command from the law's state, the measurements and references
    k, k_r = np.zeros((nu, total)), np.zeros((nu, nu))
    law_at = nz + nu * lags
    block = slice(law_at, law_at + size)
    for i in range(nu):
        for j, (theta, tau) in enumerate(rows):
            k[i, :nz] += law.d[i, 3 * j + 1] * theta + law.d[i, 3 * j + 2] * tau
            k_r[i, j] = law.d[i, 3 * j]
        k[i, block] = law.c[i]
    a, b = np.zeros((total, total)), np.zeros((total, nu))
    a[:nz, :nz] = phi
    a[:nz] += g[0] @ k
    b[:nz] = g[0] @ k_r
    for lag in range(1, lags + 1):  # the delay line holds u_{k-1} .. u_{k-lags}
        at = nz + nu * (lag - 1)
        a[:nz, at : at + nu] += g[lag]
    if lags:
        a[nz : nz + nu], b[nz : nz + nu] = k, k_r
        for lag in range(2, lags + 1):
            at = nz + nu * (lag - 1)
            a[at : at + nu, at - nu : at] = np.eye(nu)
    for j, (theta, tau) in enumerate(rows):
        a[block, :nz] += np.outer(law.b[:, 3 * j + 1], theta) + np.outer(law.b[:, 3 * j + 2], tau)
        b[block, j] = law.b[:, 3 * j]
    a[block, block] = law.a
    c = np.zeros((nu, total))
    for i, (theta, _) in enumerate(rows):
        c[i, :nz] = theta
    command_input = np.zeros((total, nu))
    command_input[:nz] = g[0]
    if lags:
        command_input[nz : nz + nu] = np.eye(nu)
    return MechanismSampledLoop(a, b, c, k, k_r, command_input, steps * h, nz)


def broken_at(loop: MechanismSampledLoop, joint: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the loop opened at joint `joint`'s command: input the command the actuator
    receives, output the one the law computes; the other joints' loops stay closed."""
    i = joint - 1
    b = loop.command_input[:, i : i + 1]
    c = loop.command[i : i + 1]
    return loop.a - b @ c, b, c


def closed_loop(setup, configuration: tuple[float, ...] | None = None) -> MechanismLoop:
    """Poles and dominant mode of the mechanism's sampled closed loop at `configuration`."""
    loop = sampled_loop(setup, configuration)
    return _summarise(loop.a, loop.dt)


def reference_response(loop: MechanismSampledLoop, source: int, target: int, frequency_hz) -> np.ndarray:
    """theta_target / r_source of the sampled loop at z = exp(j 2 pi f dt) (joints numbered from 1)."""
    f = np.atleast_1d(np.asarray(frequency_hz, float))
    z = np.exp(2j * np.pi * f * loop.dt)
    n = loop.a.shape[0]
    x = np.linalg.solve(z[:, None, None] * np.eye(n) - loop.a, np.broadcast_to(loop.b[:, source - 1], (f.size, n))[..., None])
    return (loop.c[target - 1] @ x)[..., 0]


def _summarise(a: np.ndarray, dt: float) -> MechanismLoop:
    poles = np.linalg.eigvals(a)
    mags = np.abs(poles)
    top = float(mags.max())
    near = np.flatnonzero(mags >= top * (1 - 1e-9))
    dom = poles[near[np.argmax(poles[near].imag)]]
    return MechanismLoop(
        a=a,
        poles=poles,
        dt=dt,
        max_pole_magnitude=top,
        stable=top < 1.0,
        dominant_frequency_hz=float(abs(np.angle(dom)) / (2 * math.pi * dt)),
        growth_rate_per_s=float(math.log(max(abs(dom), 1e-300)) / dt),
    )
