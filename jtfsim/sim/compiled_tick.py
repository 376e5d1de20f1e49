"""The serial engine's whole run compiled with numba (optional): the same ticks, bit for bit, without Python per tick.

The reference is the Python loop of `jtfsim.sim.single.run`; this module prepares the arrays
and `jtfsim.sim.kernels.whole_run` runs the same tick (`jtfsim.sim.tick`'s rules) in one
compiled call over the whole run: each joint's rotor angle
and sensor torque from the state, the law `pid_jtf` (`JointController.update`, operation for
operation: first-sample handling, the derivative filter, the Tustin integral with clamping
anti-windup, Q as a gain or its cascade of second-order sections, the clip), the log into a
preallocated array, the error test, the commands and the disturbances' pushes, the control
period's physics steps (`mj_step` by name from MuJoCo's own library on the run's own
``mjModel``/``mjData``, each compiled per-step effect torque written before each step:
`jtfsim.sim.compiled_effects`) and the saturation-block limit-cycle rule. The effects'
logged channels are formed afterwards from the logged angle, rotor rate and delivered torque
of each tick (compiled where the effects say how, `compiled_effects.channel_log`; else by
their own Python ``log_at``).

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


@functools.cache
def _kernel():
    """The module of the compiled whole run (`jtfsim.sim.kernels`), or None without numba."""
    if compiled_effects.torque_kernel() is None:
        return None
    from jtfsim.sim import kernels

    return kernels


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
        self.kernels = _kernel()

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
        k, code, theta, u = self.kernels.whole_run(
            *self.addresses, self.steps, *self.views, self.at, self.sensing, self.sampling, self.noise, self.gains, self.sections, self.n_sections,
            self.state, self.refs, self.pushes, self.push_axis, self.dists, self.limits, self.bound, self.block,
            self.blocks, self.stepped, self.spans, self.rows, self.params, log, rates,
        )
        if code == self.kernels.ERROR:
            ending = self.monitor.error_exit(k, theta, u)
        elif code == self.kernels.LIMIT_CYCLE:
            ending = self.monitor.limit_cycle_exit(k)
        else:
            ending = Ending("", self.n_ticks)
        return ending, log[: ending.ticks], rates[: ending.ticks]
