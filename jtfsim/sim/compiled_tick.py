"""The serial engine's whole run compiled with numba (optional): the same ticks, bit for bit, without Python per tick.

The reference is the Python loop of `jtfsim.sim.single.run`; this module runs the same tick
(`jtfsim.sim.tick`'s rules) in one compiled call over the whole run: each joint's rotor angle
and sensor torque from the state, the law `pid_jtf` (`JointController.update`, operation for
operation: first-sample handling, the derivative filter, the Tustin integral with clamping
anti-windup, Q as a gain or its cascade of second-order sections, the clip), the log into a
preallocated array, the error test, the commands and the disturbances' pushes, the control
period's physics steps (`mj_step` by name from MuJoCo's own library on the run's own
``mjModel``/``mjData``, each compiled per-step effect torque written before each step:
`jtfsim.sim.compiled_effects`) and the saturation-block limit-cycle rule. The effects'
logged channels are formed afterwards by the same Python functions from the logged
angle, rotor rate and delivered torque of each tick.

The sampling is `jtfsim.sim.sensing.Sampler`'s, operation for operation: the encoder's
quantisation, the seeded sensor noise (the setup's precomputed array), the offset and its
drift, the torque sensor's quantisation (``round`` as `numpy.rint`: both round half to even;
plus 0.0, since Python's ``round`` returns an int, which has no negative zero).
A run the kernel cannot represent exactly takes the Python loop unchanged (`WholeRun.for_run`
says None): a law other than the built-in `pid_jtf` (a user's, an observer's, an impedance
law), a payload picked up mid-run, an ``observe`` callback, a per-step effect without
compiled terms. numba absent: nothing changes. ``JTFSIM_PYTHON_TICKS=1``
forces the Python loop (per-step effects still compiled), ``JTFSIM_PYTHON_EFFECTS=1``
forces Python everywhere. Tests compare both paths over every family the kernel covers
(tests/test_compiled_tick.py).

numba keeps LLVM from reassociating or fusing floating-point operations (no fastmath,
no FMA contraction), so each operation rounds as Python's does.
"""

from __future__ import annotations

import functools

import numpy as np

from jtfsim.sim import compiled_effects
from jtfsim.sim.monitor import Ending, Monitor

__all__ = ["WholeRun"]
_ENV = "JTFSIM_PYTHON_TICKS"
_FULL, _ERROR, _LIMIT_CYCLE = 0, 1, 2  # how the kernel's run ended


@functools.cache
def _kernel():
    """The compiled whole run, or None without numba."""
    summed = compiled_effects.torque_kernel()  # also loads MuJoCo's library for mj_step by name
    if summed is None:
        return None
    from numba import njit, types

    mj_step = types.ExternalFunction("mj_step", types.void(types.uint64, types.uint64))

    @njit(nogil=True, cache=True)
    def run(model, data, steps, qpos, qvel, act, ctrl, xfrc, qfrc, at, sensing, sampling, noise, gains, sections,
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
                    return k, _ERROR, theta, us[j]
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
                    return k, _LIMIT_CYCLE, 0.0, 0.0
        return n_ticks, _FULL, 0.0, 0.0

    return run


def _pid_jtf_kernels(law) -> list | None:
    """Each joint's fresh `JointController` if every joint runs exactly the built-in `pid_jtf`, else None."""
    from jtfsim.controller.joint import JointController
    from jtfsim.controller.joint_laws import JointLaws
    from jtfsim.controller.pid_jtf import PidJtf

    if type(law) is not JointLaws or any(type(own) is not PidJtf for own in law.laws):
        return None  # a user's law or another built-in law: its own update, in Python
    kernels = [own.kernel() for own in law.laws]
    return kernels if all(type(k) is JointController for k in kernels) else None


class WholeRun:
    """One serial run's ticks in one compiled call (`__call__`), from the arrays `for_run` builds."""

    def __init__(self, setup, model, data, monitor: Monitor, controllers: list, stepped: list):
        units, joints = setup.mechanism.joints, setup.joints
        n, n_ticks = len(units), len(joints[0].reference)
        self.n_ticks, self.steps = n_ticks, setup.mechanism.steps_per_tick
        from jtfsim.sim.sensing import SensorErrors, SensorTorque

        sensors = [SensorTorque.at(model, u.sensor_dof) for u in units]
        self.at = np.array(
            [(u.rotor_qpos, u.link_qpos, u.sensor_dof, u.motor, u.motor_state, u.rotor_dof) for u in units], dtype=np.int64
        )
        self.sensing = np.array([(s.neg_stiffness, s.damping) for s in sensors], dtype=float)
        # the samplers' operations, from what `single.run` builds its `Sampler`s of
        errors = [SensorErrors.of(j.scenario) for j in joints]
        self.sampling = np.array([
            (j.scenario.controller.encoder_resolution_rad, j.sensor_noise is not None, e.biased, e.offset, e.drift, e.dt, e.quantum)
            for j, e in zip(joints, errors, strict=True)
        ], dtype=float)
        self.noise = np.zeros((n_ticks, n))
        for i, j in enumerate(joints):
            if j.sensor_noise is not None:
                self.noise[:, i] = j.sensor_noise
        for j, joint in enumerate(joints):
            if joint.preset is not None:
                controllers[j].preset(*joint.preset)
        coefficients = [c.coefficients() for c in controllers]
        self.gains = np.array([scalars for scalars, _ in coefficients], dtype=float)
        self.n_sections = np.array([len(rows) for _, rows in coefficients], dtype=np.int64)
        self.sections = np.zeros((n, max(1, int(self.n_sections.max())), 5))
        for j, (_, rows) in enumerate(coefficients):
            if rows:
                self.sections[j, : len(rows)] = rows
        # the presets' state (the sections' states start at rest, as a fresh controller's do)
        self.state = np.array([c.state() for c in controllers], dtype=float)
        self.refs = np.ascontiguousarray(np.stack([j.reference for j in joints], axis=1), dtype=float)
        pushed = [i for i, j in enumerate(joints) if j.disturbance.any()]
        self.pushes = np.array([(units[i].link_body, i) for i in pushed], dtype=np.int64).reshape(-1, 2)
        self.push_axis = np.array([float(units[i].axis) for i in pushed], dtype=float)
        self.dists = np.ascontiguousarray(np.stack([j.disturbance for j in joints], axis=1), dtype=float)
        self.limits = np.array([j.scenario.joint_torque_limit for j in joints], dtype=float)
        self.bound, self.block, self.blocks = monitor.max_error_rad, monitor.block_ticks, monitor.blocks_to_limit_cycle
        found = compiled_effects.tables([own for *_, own in stepped]) if stepped else None
        if found is None:
            found = np.zeros((0, 2), np.int64), np.zeros((0, 3), np.int64), np.zeros(1)
        self.spans, self.rows, self.params = found
        self.stepped = np.array([(ri, dof, s) for ri, dof, s, _ in stepped], dtype=np.int64).reshape(-1, 3)
        self.monitor = monitor
        self.addresses = (np.uint64(model._address), np.uint64(data._address))
        self.views = (data.qpos, data.qvel, data.act, data.ctrl, data.xfrc_applied, data.qfrc_applied)
        self.kernel = _kernel()

    @classmethod
    def for_run(cls, setup, model, data, monitor: Monitor, stepped: list) -> WholeRun | None:
        """The compiled run of a serial run, or None for a run it cannot represent exactly.

        `stepped`: (rotor qpos, rotor dof, actuator state, effects) of each joint with per-step
        effects, as `single.run` builds it. The caller has ruled out an ``observe`` callback and
        a pick-up.
        """
        if compiled_effects.forced_python() or compiled_effects.forced_python(_ENV):
            return None
        if stepped and compiled_effects.tables([own for *_, own in stepped]) is None:
            return None
        controllers = _pid_jtf_kernels(setup.law)
        if controllers is None or _kernel() is None:
            return None
        return cls(setup, model, data, monitor, controllers, stepped)

    def __call__(self) -> tuple[Ending, np.ndarray, np.ndarray]:
        """Run every tick: (how it ended, the log as `single.run` lays it out, each tick's rotor rates)."""
        n = self.refs.shape[1]
        log = np.empty((self.n_ticks, 6 * n))
        rates = np.empty((self.n_ticks, n))
        k, code, theta, u = self.kernel(
            *self.addresses, self.steps, *self.views, self.at, self.sensing, self.sampling, self.noise, self.gains, self.sections, self.n_sections,
            self.state, self.refs, self.pushes, self.push_axis, self.dists, self.limits, self.bound, self.block,
            self.blocks, self.stepped, self.spans, self.rows, self.params, log, rates,
        )
        if code == _ERROR:
            ending = self.monitor.error_exit(k, theta, u)
        elif code == _LIMIT_CYCLE:
            ending = self.monitor.limit_cycle_exit(k)
        else:
            ending = Ending("", self.n_ticks)
        return ending, log[: ending.ticks], rates[: ending.ticks]
