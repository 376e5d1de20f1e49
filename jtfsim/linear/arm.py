"""The arm's sampled closed loop at a configuration: MuJoCo's linearisation, delays added exactly.

The physics step is linearised by MuJoCo (`mjd_transitionFD`, centred differences) on the
compiled arm without its delay buffers (MuJoCo refuses actuators with a history); the delay
is then put back exactly on the physics-step grid the simulation runs on: physics step j of
control tick k applies the command of tick ``k + floor((j - D) / N)`` (``D`` steps of delay,
``N`` steps per tick), as MuJoCo's time-stamped buffer does. The control period's map is the
product of the steps' maps; each joint's law closes its loop through its `Realisation` on
that joint's rotor angle and sensor torque. Its poles decide stability, at the configuration
the arm starts in (the reference angles at t = 0). numpy only (python-control for margins).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from jtfsim.arm_setup import ArmSetup, start_angles
from jtfsim.controller import realisation_of
from jtfsim.plant.arm import JOINTS
from jtfsim.plant.arm import build_spec as arm_spec
from jtfsim.scenario import Scenario, from_dict

FD_EPSILON = 1e-6  # mjd_transitionFD's perturbation (centred): the step is smooth in the state


@dataclass(frozen=True)
class ArmLoop:
    """The arm's sampled closed loop: its state matrix, poles and the dominant mode."""

    a: np.ndarray
    poles: np.ndarray  # z-plane
    dt: float
    max_pole_magnitude: float
    stable: bool
    dominant_frequency_hz: float
    growth_rate_per_s: float  # ln|z_dom| / dt


def step_jacobians(scenario: Scenario, configuration: tuple[float, float] | None = None):
    """(A, B, model) of one physics step about the arm at rest at `configuration` (rotor angles,
    sensors undeflected; None: the start), state [dq, qvel, act], inputs the two commands."""
    data = scenario.to_dict()
    data["actuator"]["delay_s"] = 0.0
    spec = arm_spec(from_dict(data))
    for i in JOINTS:
        spec.actuator(f"motor_{i}").nsample = 0
    m = spec.compile()
    d = mujoco.MjData(m)
    angles = start_angles(scenario) if configuration is None else configuration
    for i, angle in zip(JOINTS, angles, strict=True):
        d.qpos[m.joint(f"rotor_{i}").qposadr[0]] = angle
    mujoco.mj_forward(m, d)
    n = 2 * m.nv + m.na
    a, b = np.zeros((n, n)), np.zeros((n, m.nu))
    mujoco.mjd_transitionFD(m, d, FD_EPSILON, True, a, b, None, None)
    return a, b, m


def tick_map(a: np.ndarray, b: np.ndarray, steps: int, delay_steps: int):
    """The control tick's map ``z_{k+1} = Phi z_k + sum_m G_m u_{k-m}`` as (Phi, [G_0, G_1, ...])."""
    lags = [-math.floor((j - delay_steps) / steps) for j in range(steps)]
    g = [np.zeros_like(b) for _ in range(max(lags) + 1)]
    phi = np.eye(a.shape[0])
    for j in range(steps):  # z after step j: a z + b u_(lag of step j)
        phi = a @ phi
        g = [a @ gm for gm in g]
        g[lags[j]] += b
    return phi, g


@dataclass(frozen=True)
class ArmSampledLoop:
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


def sampled_loop(setup: ArmSetup, configuration: tuple[float, float] | None = None) -> ArmSampledLoop:
    """The arm's sampled closed loop with each joint's law (its realisation), at `configuration`."""
    scenario = setup.scenario
    a_h, b_h, m = step_jacobians(scenario, configuration)
    h = float(m.opt.timestep)
    steps = setup.arm.steps_per_tick
    phi, g = tick_map(a_h, b_h, steps, round(scenario.actuator.delay_s / h))
    nz, nu, lags = phi.shape[0], len(JOINTS), len(g) - 1
    laws = [realisation_of(j.law) for j in setup.joints]
    sizes = [law.a.shape[0] for law in laws]
    total = nz + nu * lags + sum(sizes)
    # measured rows over z: theta_i and tau_s_i = -k dq_sensor - c v_sensor
    rows = []
    for i in JOINTS:
        rotor, sensor = m.joint(f"rotor_{i}").dofadr[0], m.joint(f"sensor_{i}").dofadr[0]
        theta, tau = np.zeros(nz), np.zeros(nz)
        theta[rotor] = 1.0
        tau[sensor] = -m.jnt_stiffness[m.dof_jntid[sensor]]
        tau[m.nv + sensor] = -m.dof_damping[sensor]
        rows.append((theta, tau))
    # u_k = K x_k + K_r r_k: joint i's command from its law's state, its measurements and reference
    k, k_r = np.zeros((nu, total)), np.zeros((nu, nu))
    law_at = nz + nu * lags
    for i, (law, (theta, tau)) in enumerate(zip(laws, rows, strict=True)):
        k[i, :nz] = law.d[0, 1] * theta + law.d[0, 2] * tau
        k[i, law_at : law_at + sizes[i]] = law.c[0]
        k_r[i, i] = law.d[0, 0]
        law_at += sizes[i]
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
    law_at = nz + nu * lags
    for i, (law, size, (theta, tau)) in enumerate(zip(laws, sizes, rows, strict=True)):
        block = slice(law_at, law_at + size)
        a[block, :nz] = np.outer(law.b[:, 1], theta) + np.outer(law.b[:, 2], tau)
        a[block, block] = law.a
        b[block, i] = law.b[:, 0]
        law_at += size
    c = np.zeros((nu, total))
    for i, (theta, _) in enumerate(rows):
        c[i, :nz] = theta
    command_input = np.zeros((total, nu))
    command_input[:nz] = g[0]
    if lags:
        command_input[nz : nz + nu] = np.eye(nu)
    return ArmSampledLoop(a, b, c, k, k_r, command_input, steps * h, nz)


def broken_at(loop: ArmSampledLoop, joint: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the loop opened at joint `joint`'s command: input the command the actuator
    receives, output the one the law computes; the other joint's loop stays closed."""
    i = joint - 1
    b = loop.command_input[:, i : i + 1]
    c = loop.command[i : i + 1]
    return loop.a - b @ c, b, c


def closed_loop(setup: ArmSetup, configuration: tuple[float, float] | None = None) -> ArmLoop:
    """Poles and dominant mode of the arm's sampled closed loop at `configuration`."""
    loop = sampled_loop(setup, configuration)
    return _summarise(loop.a, loop.dt)


def reference_response(loop: ArmSampledLoop, source: int, target: int, frequency_hz) -> np.ndarray:
    """theta_target / r_source of the sampled loop at z = exp(j 2 pi f dt) (joints 1 and 2)."""
    f = np.atleast_1d(np.asarray(frequency_hz, float))
    z = np.exp(2j * np.pi * f * loop.dt)
    n = loop.a.shape[0]
    x = np.linalg.solve(z[:, None, None] * np.eye(n) - loop.a, np.broadcast_to(loop.b[:, source - 1], (f.size, n))[..., None])
    return (loop.c[target - 1] @ x)[..., 0]


def _summarise(a: np.ndarray, dt: float) -> ArmLoop:
    poles = np.linalg.eigvals(a)
    mags = np.abs(poles)
    top = float(mags.max())
    near = np.flatnonzero(mags >= top * (1 - 1e-9))
    dom = poles[near[np.argmax(poles[near].imag)]]
    return ArmLoop(
        a=a,
        poles=poles,
        dt=dt,
        max_pole_magnitude=top,
        stable=top < 1.0,
        dominant_frequency_hz=float(abs(np.angle(dom)) / (2 * math.pi * dt)),
        growth_rate_per_s=float(math.log(max(abs(dom), 1e-300)) / dt),
    )
