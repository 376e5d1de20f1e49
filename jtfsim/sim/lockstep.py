"""The lockstep engine: many compiled scenarios stepped together with `mujoco.batch.Batch`.

Bit-identical to running each alone with `jtfsim.sim.single.run` (tests compare the time
series with `assert_array_equal`): the same start state, the same tick (`jtfsim.sim.tick`),
the same rules (`Monitor`), and the same float operations in the same order, over lanes x
joints: one array lane per scenario, one set of lanes per joint (each joint's laws through
its law class's ``lanes(...)``, a `LaneSampler` and the plant effects per joint).

How the tick maps onto `Batch` (a persistent batch, one MjData per simulation): the sensor
torques and the actuator outputs are read from the state at the tick, then one
`step(nstep=steps_per_tick)` runs the whole control period (or one step at a time, with the
plant effects' rotor torques). Only state fields are bound, so nothing is copied out of the
batch per call.

Each scenario may compile to its own model (payload radius, delay, stiffness, link
geometry...): the few model fields that differ are expanded per simulation (`Batch.expand`;
`Batch.set_models` if a field cannot be). Scenarios whose models differ in layout, control
rate or law kinds run as separate batches. With two or more threads a batch is split into
two pipelines on two Python threads, so one's controller (Python) overlaps the other's
physics (C, GIL free). A payload pick-up writes the payload's mass and inertia into that
simulation's own model fields at its tick, as the serial engine writes them into its copy of
the model (no `mj_setConst`, in neither engine).
"""

from __future__ import annotations

import copy
import threading
from collections.abc import Callable, Sequence

import mujoco
import mujoco.batch
import numpy as np

from jtfsim.assembly import Setup
from jtfsim.estimation import blas
from jtfsim.scenario.mechanism import payload_inertia
from jtfsim.sim import per_joint, tick
from jtfsim.sim.batch_models import layout, per_simulation_models
from jtfsim.sim.compiled_effects import LanePeriods
from jtfsim.sim.effect_steps import LaneEffects, lane_period
from jtfsim.sim.lanes import LaneRun, Lanes, default_threads, padded, pipelines, run_concurrently
from jtfsim.sim.monitor import Ending, Monitor
from jtfsim.sim.result import CaseFailure, RunResult
from jtfsim.sim.sensing import LaneSampler, SensorErrors, SensorTorque

_LOGGED = ("theta", "theta_link", "tau_s", "u", "tau_d")


def run_batch(
    setups: Sequence[Setup],
    *,
    nthread: int | None = None,
    keep_timeseries: bool = True,
    on_result: Callable[[int, RunResult | CaseFailure], None] | None = None,
) -> list[RunResult | CaseFailure]:
    """Simulate every compiled scenario in lockstep; result i is what `single.run(setups[i])` returns.

    A scenario MuJoCo raised for becomes a CaseFailure and the others go on.
    `on_result(i, result)` is called as each scenario ends (a diverged one ends early).
    With keep_timeseries=False the time series are dropped once the metrics are computed.
    """
    n = len(setups)
    nthread = default_threads() if nthread is None else nthread
    groups: dict[tuple, list[int]] = {}
    for i, setup in enumerate(setups):
        groups.setdefault(group_key(setup), []).append(i)
    out: list[RunResult | CaseFailure | None] = [None] * n
    lock = threading.Lock()

    def finish(i: int, result: RunResult | CaseFailure) -> None:
        with lock:
            out[i] = result
            if on_result is not None:
                on_result(i, result)

    # one BLAS thread for the whole batch, not set and restored around each lane's verdict:
    # each restore woke OpenBLAS's second thread, which then spun for work (on the busy 2-core
    # machine a Panda batch of 8 lanes on two threads took 3 times the CPU); the same numbers
    with blas.one_thread():
        for members in groups.values():
            runs = [
                _LockstepRun(
                    [setups[i] for i in part], threads, keep_timeseries, lambda j, result, part=part: finish(part[j], result)
                )
                for part, threads in pipelines(members, nthread)
            ]
            run_concurrently(runs)
    return out  # type: ignore[return-value]


def group_key(setup: Setup) -> tuple:
    """What setups sharing a batch must agree in: the model layout, the rate, the law's kinds,
    and per joint whether effects act at every physics step and which channels they log."""
    effects = tuple(
        (any(e.steps_torque for e in u.effects), tuple(name for e in u.effects for name in e.channels))
        for u in setup.mechanism.joints
    )
    return (*layout(setup.mechanism), setup.scenario.controller.rate_hz, type(setup.law), setup.law.kinds, effects)


class _LockstepRun(LaneRun):
    """One Batch of setups sharing a model layout, a control rate, the law's kinds and the effects' kinds."""

    def _set_up(self) -> None:
        """Batch, laws, samplers and effects per joint, initial states and signals (on the run's own thread)."""
        setups, n = self.setups, self.n
        self.monitors = [Monitor.for_scenario(s.scenario) for s in setups]
        self.mechanism = mechanism = setups[0].mechanism
        self.batch = mujoco.batch.Batch(mechanism.model, n, nthread=max(1, min(self.nthread, n)), persistent=True)
        self.batch.state[:] = np.stack([s.state for s in setups])
        self.law = type(setups[0].law).lanes([s.law for s in setups])
        joints = range(len(mechanism.joints))
        for lane, s in enumerate(setups):
            for j in joints:
                if s.joints[j].preset is not None:
                    self.law.preset(lane, j, *s.joints[j].preset)
        self.n_ticks = np.array([s.joints[0].reference.size for s in setups])
        horizon = int(self.n_ticks.max())
        # (tick, joint, lane): one array operation a tick samples, logs and tests every joint
        self.refs = np.stack([padded([s.joints[j].reference for s in setups], horizon) for j in joints], axis=1)
        self.ref = [self.refs[:, j] for j in joints]
        self.dist = [padded([s.joints[j].disturbance for s in setups], horizon) for j in joints]
        self.samplers = [
            LaneSampler(
                np.array([s.joints[j].scenario.controller.encoder_resolution_rad for s in setups]),
                padded([s.joints[j].sensor_noise for s in setups], horizon),
                np.array([s.joints[j].sensor_noise is not None for s in setups]),
                [SensorErrors.of(s.joints[j].scenario) for s in setups],
            )
            for j in joints
        ]
        self.limits = [np.array([s.joints[j].scenario.joint_torque_limit for s in setups]) for j in joints]
        self.bound = np.array([m.max_error_rad for m in self.monitors])
        self.block = self.monitors[0].block_ticks  # one rate per group
        self.blocks_to_limit_cycle = np.array([m.blocks_to_limit_cycle for m in self.monitors])
        self.logs = {name: np.zeros((horizon, len(joints), n)) for name in _LOGGED}
        self.log = [{name: self.logs[name][:, j] for name in _LOGGED} for j in joints]
        self.effects = [LaneEffects([s.mechanism.joints[j].effects for s in setups], horizon) for j in joints]
        self.pick_ups: dict[int, list[int]] = {}
        for lane, s in enumerate(setups):
            at = tick.pick_up_tick(s.scenario)
            if at is not None:
                self.pick_ups.setdefault(at, []).append(lane)
        # per-step effects compiled: every lane's control period in one native call, on its own model
        stepping = [(u, e) for u, e in zip(mechanism.joints, self.effects, strict=True) if e.stepping]
        picking = {lane for lanes in self.pick_ups.values() for lane in lanes}
        self.native = LanePeriods.for_lanes(
            [copy.copy(s.mechanism.model) if i in picking else s.mechanism.model for i, s in enumerate(setups)],
            self.batch.state,
            [u for u, _ in stepping],
            [[e.stepped[i] for _, e in stepping] for i in range(n)],
        ) if stepping else None
        if self.native is None:  # the Batch steps the lanes: on their own models' fields
            per_simulation_models(self.batch, [s.mechanism for s in setups])
        if self.pick_ups and self.batch.models is not None:  # a model per simulation: edit copies
            models = self.batch.models
            models = [models] * n if isinstance(models, mujoco.MjModel) else models
            self.models = [copy.copy(m) for m in models]
            self.batch.set_models(self.models)

    def _pick_up(self, lanes: list[int]) -> None:
        """The lanes whose chain picks up its payload at this tick: `set_payload` on their own model."""
        body = self.mechanism.payload_body
        if self.native is not None:  # the lanes step on their own models, not the batch's
            for i in lanes:
                tick.set_payload(self.native.models[i].body(body), self.setups[i].scenario.chain.payload.mass)
            return
        if self.batch.models is not None:
            for i in lanes:
                tick.set_payload(self.models[i].body(body), self.setups[i].scenario.chain.payload.mass)
            self.batch.set_models(self.models)
            return
        mass, inertia = self.batch.expand("body_mass"), self.batch.expand("body_inertia")
        for i in lanes:
            carried = self.setups[i].scenario.chain.payload.mass
            mass[i, body] = carried
            inertia[i, body] = payload_inertia(carried)

    def run(self) -> None:
        self._set_up()
        batch, units = self.batch, self.mechanism.joints
        qpos, qvel, ctrl, act = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl"), batch.bind("act")
        xfrc, qfrc = batch.bind("xfrc_applied"), batch.bind("qfrc_applied")
        # live views, made once: state fields are views of the state rows
        rotor = [qpos[:, u.rotor_qpos] for u in units]
        rotor_rate = [qvel[:, u.rotor_dof] for u in units]
        rotor_force = [qfrc[:, u.rotor_dof] for u in units]
        motor_state = [act[:, u.motor_state] for u in units]
        link_torque = [xfrc[:, u.link_body, 4] for u in units]
        axes = [u.axis for u in units]
        # every joint's columns of the state: (lane, joint) gathers, transposed to (joint, lane)
        rotor_at, link_at = [u.rotor_qpos for u in units], [u.link_qpos for u in units]
        sensor_at, motor_at = [u.sensor_dof for u in units], [u.motor_state for u in units]
        commands = [u.motor for u in units]
        sensors = [[SensorTorque.at(s.mechanism.model, u.sensor_dof) for u in units] for s in self.setups]
        neg_stiffness = np.array([[x[j].neg_stiffness for x in sensors] for j in range(len(units))])
        damping = np.array([[x[j].damping for x in sensors] for j in range(len(units))])
        sampling = [s.any_quantised or s.any_noisy or s.any_torque_error for s in self.samplers]
        sampled = [(j, sampler) for j, (sampler, on) in enumerate(zip(self.samplers, sampling, strict=True)) if on]
        logs, refs = self.logs, self.refs
        pushing = [bool(np.any(dist != 0)) for dist in self.dist]  # the applied force starts at zero
        stepping = [(e, (angle, rate, force, motor)) for e, angle, rate, force, motor in zip(
            self.effects, rotor, rotor_rate, rotor_force, motor_state, strict=True) if e.stepping]
        logging = [(j, e, rate, motor) for j, (e, rate, motor) in enumerate(zip(
            self.effects, rotor_rate, motor_state, strict=True)) if e.log]
        steps, bound, block = self.mechanism.steps_per_tick, self.bound, self.block
        last_ticks = set((self.n_ticks - 1).tolist())
        state = Lanes(self.n, self.blocks_to_limit_cycle)
        law, step, call, pick_ups, native = self.law, batch.step, self._call, self.pick_ups, self.native
        every_lane = np.arange(self.n, dtype=np.int32)
        with np.errstate(all="ignore"):  # lanes that ended compute on stale values, unused
            for k in range(self.ref[0].shape[0]):
                if k in pick_ups:
                    self._pick_up(pick_ups[k])
                # sample every joint at the tick, from the state
                theta = logs["theta"][k]
                theta[:] = qpos[:, rotor_at].T
                bent = qpos[:, link_at].T
                np.add(theta, bent, out=logs["theta_link"][k])
                tau_s = logs["tau_s"][k]
                np.subtract(neg_stiffness * bent, damping * qvel[:, sensor_at].T, out=tau_s)
                thetas = list(theta)
                measured_theta, measured_tau = list(theta), list(tau_s)
                for j, sampler in sampled:  # the sensors' errors, joint after joint
                    measured_theta[j], measured_tau[j] = sampler.sample(k, thetas[j], measured_tau[j])
                us = law.update(list(refs[k]), measured_theta, measured_tau)
                u = logs["u"][k]
                u[:] = us
                logs["tau_d"][k] = act[:, motor_at].T
                for j, effects, omega, motor in logging:
                    effects.record(k, thetas[j], omega, motor)
                # a NaN angle or command fails too
                ok = ((np.abs(refs[k] - theta) <= bound) & (u == u)).all(axis=0)
                if law.at_limit.any():
                    state.saturated_in_block |= law.at_limit
                block_end = k % block == block - 1
                if block_end:
                    if self.cancel is not None and self.cancel.is_set():
                        return
                    state.block_end()
                if not state.all_ok(ok):  # the error test, joint after joint, before the commands are applied
                    stop = [i for i in state.running() if self._error_ends(i, k, thetas, us)]
                    if stop and state.end(stop):
                        break
                ctrl[:, commands] = u.T
                for column, dist, axis, pushed in zip(link_torque, self.dist, axes, pushing, strict=True):
                    if pushed:
                        column[:] = axis * dist[k]
                # the whole control period: one call (or one per physics step, with effects' torques)
                if native is not None:
                    native(every_lane if state.ids is None else state.ids, steps)
                elif (
                    lane_period(call, step, state.ids, steps, stepping, self.failed)
                    if stepping
                    else call(step, state.ids, nstep=steps)
                ) and state.end(self.failed):
                    break
                if self._after_physics(k, state, block_end, last_ticks):
                    break
        self._report_failures()

    def _error_ends(self, i: int, k: int, thetas, us) -> bool:
        """The serial engine's error test for lane i at tick k, joint after joint; True if the run ends."""
        monitor = self.monitors[i]
        for j in range(len(thetas)):
            th, ui = float(thetas[j][i]), float(us[j][i])
            if not (abs(float(self.ref[j][k, i]) - th) <= monitor.max_error_rad and ui == ui):
                self.finish(i, self._law_failure(i) or self._result(i, monitor.error_exit(k, th, ui)))
                return True
        return False

    def _result(self, i: int, ending: Ending) -> RunResult:
        monitor = self.monitors[i]
        warnings = self.batch.warning[i] if self.native is None else self.native.warnings(i)
        ending = monitor.numerical(ending, warnings)
        ticks = ending.ticks
        logged = []
        for j in range(len(self.log)):
            own = {name: self.log[j][name][:ticks, i] for name in _LOGGED}
            own["reference"] = self.ref[j][:ticks, i]
            own["disturbance"] = self.dist[j][:ticks, i]
            own["tau_s_measured"] = self.samplers[j].measured_torque(i, own["tau_s"])
            own.update(self.effects[j].columns(i, ticks))
            logged.append(own)
        return per_joint.result(self.setups[i], monitor, ending, logged, self.keep_timeseries)
