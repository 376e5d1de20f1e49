"""The numba kernels of the compiled paths (jtfsim.sim.compiled_effects, jtfsim.sim.compiled_tick).

Imported only where numba is installed (the `fast` extra): importing it loads MuJoCo's own
library, so that ``mj_step`` and the C library's ``sin``, ``exp`` and ``pow`` are called by
name. The kernels sit at module level, not in a closure, because numba's disk cache keys a
closure by its cells, which differ in every process: defined here, a process after the first
loads them from the cache instead of compiling them again (seconds).
"""

from __future__ import annotations

import os

import llvmlite.binding as llvm
import mujoco
import numpy as np
from numba import njit, types

_LIBRARY = [f for f in os.listdir(os.path.dirname(mujoco.__file__)) if f.startswith("libmujoco.so")]
if not _LIBRARY:
    raise ImportError("MuJoCo's shared library was not found beside the mujoco package")
llvm.load_library_permanently(os.path.join(os.path.dirname(mujoco.__file__), sorted(_LIBRARY)[0]))
c_sin = types.ExternalFunction("sin", types.float64(types.float64))
c_exp = types.ExternalFunction("exp", types.float64(types.float64))
c_pow = types.ExternalFunction("pow", types.float64(types.float64, types.float64))
# mj_step(const mjModel*, mjData*): addresses as integers (the same registers on LP64)
mj_step = types.ExternalFunction("mj_step", types.void(types.uint64, types.uint64))
# mj_setState / mj_getState(m, d, state, sig): a simulation's state row in and out of its MjData
mj_set_state = types.ExternalFunction("mj_setState", types.void(types.uint64, types.uint64, types.uint64, types.int32))
mj_get_state = types.ExternalFunction("mj_getState", types.void(types.uint64, types.uint64, types.uint64, types.int32))
FULL, ERROR, LIMIT_CYCLE = 0, 1, 2  # how a whole run ended


@njit(nogil=True, cache=True)
def one(rows, params, r, theta, omega, tau_a):
    # row r's effect, operation for operation
    kind, at, n = rows[r, 0], rows[r, 1], rows[r, 2]
    if kind == 1:  # FrictionEffect.rotor_torque
        slide = omega / params[at + 3]
        slide = 1.0 if slide > 1.0 else (-1.0 if slide < -1.0 else slide)
        coulomb = params[at]
        level = coulomb + (params[at + 1] - coulomb) * c_exp(-c_pow(omega / params[at + 2], params[0]))
        return -level * slide
    harmonic = 0.0  # rotor_effects._harmonic_sum
    for h in range(at, at + n, 3):
        harmonic += params[h + 1] * c_sin(params[h] * theta + params[h + 2])
    if kind == 3:  # CoggingEffect.torque: the harmonic sum
        return harmonic
    return tau_a * harmonic  # RippleEffect.torque_at: tau_a times the harmonic sum


@njit(nogil=True, cache=True)
def summed(rows, params, first, count, theta, omega, tau_a):
    # jtfsim.sim.effect_steps.summed_torque over each effect's torque_at, operation for operation
    total = 0.0
    for r in range(first, first + count):
        total += one(rows, params, r, theta, omega, tau_a)
    return total


@njit(nogil=True, cache=True)
def channels(rows, params, theta, omega, tau_a, out):
    # out[k, r]: row r's effect's one channel at tick k (effect_steps.channel_values)
    for k in range(out.shape[0]):
        for r in range(rows.shape[0]):
            out[k, r] = one(rows, params, r, theta[k], omega[k], tau_a[k])


@njit(nogil=True, cache=True)
def period(model, data, steps, qpos, qvel, act, qfrc, joints, spans, rows, params):
    # joints[j] = (rotor qpos, rotor dof, actuator state); spans[j] its effects' rows
    for _ in range(steps):
        for j in range(joints.shape[0]):
            dof = joints[j, 1]
            qfrc[dof] = summed(rows, params, spans[j, 0], spans[j, 1], qpos[joints[j, 0]], qvel[dof], act[joints[j, 2]])
        mj_step(model, data)


@njit(nogil=True, cache=True)
def lane_torques(angle, rate, actuator, force, spans, rows, params):
    for i in range(force.shape[0]):
        force[i] = summed(rows, params, spans[i, 0], spans[i, 1], angle[i], rate[i], actuator[i])


@njit(nogil=True, cache=True)
def lane_periods(models, datas, state, ids, steps, sig, joints, spans, rows, params, qpos, qvel, act, qfrc):
    # state[i]: lane i's integration-state row (mujoco.batch.Batch.state), loaded into its
    # MjData for the period and saved back after it (as a Batch call does); joints[j] =
    # (rotor qpos, rotor dof, actuator state) of joint j; qpos[i]... lane i's MjData fields;
    # spans lane-major (lane i, joint j at i * joints + j)
    n = joints.shape[0]
    width = state.shape[1] * 8  # bytes per row (float64)
    base = state.ctypes.data
    for at in range(ids.shape[0]):
        i = ids[at]
        address = np.uint64(base + i * width)
        mj_set_state(models[i], datas[i], address, sig)
        position, velocity, actuator, force = qpos[i], qvel[i], act[i], qfrc[i]
        for _ in range(steps):
            for j in range(n):
                span = i * n + j
                dof = joints[j, 1]
                force[dof] = summed(
                    rows, params, spans[span, 0], spans[span, 1], position[joints[j, 0]], velocity[dof], actuator[joints[j, 2]]
                )
            mj_step(models[i], datas[i])
        mj_get_state(models[i], datas[i], address, sig)


@njit(nogil=True, cache=True)
def lane_terms(angle, rate, actuator, out, spans, rows, params):
    # each lane's one effect's value, unsummed (a logged channel, as its log_at returns it)
    for i in range(out.shape[0]):
        out[i] = one(rows, params, spans[i, 0], angle[i], rate[i], actuator[i])


@njit(nogil=True, cache=True)
def whole_run(model, data, steps, qpos, qvel, act, ctrl, xfrc, qfrc, at, sensing, sampling, noise, gains, sections,
        n_sections, state, refs, pushes, push_axis, dists, limits, bound, block, blocks_to_limit_cycle,
        stepped, spans, rows, params, log, rates):
    # at[j] = (rotor qpos, deflection qpos, sensor dof, motor, actuator state, rotor dof)
    # sampling[j] = (encoder quantum, noisy, biased, offset, drift, dt, torque quantum); noise[k, j]
    # state[j] = (integral, derivative, last error, last v, started); z[j, s] each section's two states
    n_ticks, n = refs.shape
    us = np.empty(n)
    z = np.zeros((n, sections.shape[1], 2))
    saturated_in_block, saturated_blocks, until_block_end = False, 0, block
    for k in range(n_ticks):
        for j in range(n):
            true_theta = qpos[at[j, 0]]
            deflection = qpos[at[j, 1]]
            tau_s = sensing[j, 0] * deflection - sensing[j, 1] * qvel[at[j, 2]]
            log[k, 4 * j] = true_theta
            log[k, 4 * j + 1] = deflection
            log[k, 4 * j + 2] = tau_s
            rates[k, j] = qvel[at[j, 5]]
            theta = true_theta  # Sampler.sample: what the controller measures
            quantum = sampling[j, 0]
            if quantum > 0:
                steps_of = theta / quantum
                if steps_of - steps_of == 0:  # finite
                    # Python's round: half to even, and an int, so -0.5 rounds to +0 (x + 0.0 makes -0.0 +0.0)
                    theta = quantum * (np.rint(steps_of) + 0.0)
            if sampling[j, 1] != 0.0:
                tau_s = tau_s + noise[k, j]
            if sampling[j, 2] != 0.0:
                tau_s = tau_s + (sampling[j, 3] + sampling[j, 4] * (k * sampling[j, 5]))
            quantum = sampling[j, 6]
            if quantum > 0:
                steps_of = tau_s / quantum
                if steps_of - steps_of == 0:
                    tau_s = quantum * (np.rint(steps_of) + 0.0)
            log[k, 4 * j + 3] = tau_s
            # JointController.update
            kp, p_weight, d_weight, half_ki_dt = gains[j, 0], gains[j, 1], gains[j, 2], gains[j, 3]
            reference = refs[k, j]
            error = reference - theta
            v = d_weight * reference - theta
            if state[j, 4] == 0.0:  # no derivative kick on the first sample
                state[j, 3], state[j, 2], state[j, 4] = v, error, 1.0
            derivative = gains[j, 4] * state[j, 1] + gains[j, 5] * (v - state[j, 3])
            state[j, 1] = derivative
            state[j, 3] = v
            step = half_ki_dt * (error + state[j, 2])
            state[j, 2] = error
            u = kp * (p_weight * reference - theta) + state[j, 0] + step + derivative
            x = tau_s * gains[j, 6]
            for s in range(n_sections[j]):  # SosRunner.update: transposed direct form II
                out = sections[j, s, 0] * x + z[j, s, 0]
                z[j, s, 0] = sections[j, s, 1] * x - sections[j, s, 3] * out + z[j, s, 1]
                z[j, s, 1] = sections[j, s, 2] * x - sections[j, s, 4] * out
                x = out
            u += x
            limit = gains[j, 7]
            if u > limit:
                if step < 0:
                    state[j, 0] += step
                u = limit
            elif u < -limit:
                if step > 0:
                    state[j, 0] += step
                u = -limit
            else:
                state[j, 0] += step
            us[j] = u
            log[k, 4 * n + j] = u
            log[k, 5 * n + j] = act[at[j, 4]]
        for j in range(n):  # the error test, joint after joint (a NaN angle or command fails too)
            theta = log[k, 4 * j]
            if not abs(refs[k, j] - theta) <= bound or us[j] != us[j]:
                return k, ERROR, theta, us[j]
        for j in range(n):
            ctrl[at[j, 3]] = us[j]
        for p in range(pushes.shape[0]):
            xfrc[pushes[p, 0], 4] = push_axis[p] * dists[k, pushes[p, 1]]
        for _ in range(steps):
            for e in range(stepped.shape[0]):  # each effect's torque from the state at the physics step
                dof = stepped[e, 1]
                qfrc[dof] = summed(rows, params, spans[e, 0], spans[e, 1], qpos[stepped[e, 0]], qvel[dof],
                                   act[stepped[e, 2]])
            mj_step(model, data)
        for j in range(n):
            if us[j] == limits[j] or us[j] == -limits[j]:
                saturated_in_block = True
                break
        until_block_end -= 1
        if until_block_end == 0:
            until_block_end = block
            saturated_blocks = saturated_blocks + 1 if saturated_in_block else 0
            saturated_in_block = False
            if saturated_blocks >= blocks_to_limit_cycle:
                return k, LIMIT_CYCLE, 0.0, 0.0
    return n_ticks, FULL, 0.0, 0.0
