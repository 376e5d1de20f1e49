"""The lockstep engine: many compiled scenarios stepped together with `mujoco.batch.Batch`.

Bit-identical to running each alone with `jtfsim.sim.single.run` (tests compare the time
series with `assert_array_equal`): the same start state, the same per-tick order (sample at
the tick, controller, log, divergence tests, command, the control period's physics steps),
the same rules (`Monitor`), and the same float operations in the same order, one array lane
per scenario (`VectorController`, `LaneSampler`).

How the tick maps onto `Batch` (a persistent batch, one MjData per simulation): the sensor
torque and the actuator output are read from the state at the tick, then one
`step(nstep=steps_per_tick)` runs the whole control period. Only state fields are bound,
so nothing is copied out of the batch per call.

Each scenario may compile to its own model (payload radius, delay, stiffness...): the few
model fields that differ are expanded per simulation (`Batch.expand`; `Batch.set_models`
if a field cannot be). Scenarios whose models differ in layout or control rate run as
separate batches. With two or more threads a batch is split into two pipelines on two
Python threads, so one's controller (Python) overlaps the other's physics (C, GIL free).

Arm setups (`jtfsim.arm_setup.ArmSetup`) may be mixed in: they are grouped apart and run by
`jtfsim.sim.arm_lockstep`, each bit-identical to `jtfsim.sim.arm.run`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence

import mujoco
import mujoco.batch
import numpy as np

from jtfsim.arm_setup import ArmSetup
from jtfsim.setup import Setup
from jtfsim.sim import arm_lockstep
from jtfsim.sim.batch_models import layout, per_simulation_models
from jtfsim.sim.effect_steps import LaneEffects
from jtfsim.sim.lanes import LaneRun, Lanes, default_threads, padded, pipelines, run_concurrently
from jtfsim.sim.monitor import Ending, Monitor
from jtfsim.sim.result import CaseFailure, RunResult
from jtfsim.sim.sensing import LaneSampler, SensorErrors, SensorTorque

_VEL = mujoco.mjtStage.mjSTAGE_VEL.value
_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


def run_batch(
    setups: Sequence[Setup | ArmSetup],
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
        if isinstance(setup, ArmSetup):
            key = ("arm", *arm_lockstep.group_key(setup))
        else:
            key = (*layout(setup.joint), setup.scenario.controller.rate_hz, *_law_and_effects(setup))
        groups.setdefault(key, []).append(i)
    out: list[RunResult | CaseFailure | None] = [None] * n
    lock = threading.Lock()

    def finish(i: int, result: RunResult | CaseFailure) -> None:
        with lock:
            out[i] = result
            if on_result is not None:
                on_result(i, result)

    for key, members in groups.items():
        engine = arm_lockstep.ArmLockstepRun if key[0] == "arm" else _LockstepRun
        runs = [
            engine(
                [setups[i] for i in part],
                threads,
                keep_timeseries,
                lambda j, result, part=part: finish(part[j], result),
            )
            for part, threads in pipelines(members, nthread)
        ]
        run_concurrently(runs)
    return out  # type: ignore[return-value]


def _law_and_effects(setup: Setup) -> tuple:
    """What else a batch must share: the law's lane kernel, per-step effects, logged channels."""
    effects = setup.joint.effects
    return (
        type(setup.law),
        any(e.steps_torque for e in effects),
        tuple(name for e in effects for name in e.channels),
    )


class _LockstepRun(LaneRun):
    """One Batch of setups sharing a model layout, a control rate and a tick length."""

    def _set_up(self) -> None:
        """Batch, controller, initial states and signals (on the run's own thread)."""
        setups, n = self.setups, self.n
        self.monitors = [Monitor.for_scenario(s.scenario) for s in setups]
        self.controller = type(setups[0].law).lanes([s.law for s in setups])
        self.joint = joint = setups[0].joint
        self.batch = mujoco.batch.Batch(joint.model, n, nthread=max(1, min(self.nthread, n)), persistent=True)
        per_simulation_models(self.batch, [s.joint for s in setups])
        starts = [s.start for s in setups]
        self.batch.state[:] = np.stack([x.state for x in starts])
        for lane, x in enumerate(starts):
            if x.preset is not None:
                self.controller.preset(lane, *x.preset)
        self.n_ticks = np.array([x.reference.size for x in starts])
        horizon = int(self.n_ticks.max())
        self.ref = padded([x.reference for x in starts], horizon)
        self.dist = padded([x.disturbance for x in starts], horizon)
        self.sampler = LaneSampler(
            np.array([s.scenario.controller.encoder_resolution_rad for s in setups]),
            padded([x.sensor_noise for x in starts], horizon),
            np.array([x.sensor_noise is not None for x in starts]),
            [SensorErrors.of(s.scenario) for s in setups],
        )
        self.bound = np.array([m.max_error_rad for m in self.monitors])
        self.block = self.monitors[0].block_ticks  # one rate per group
        self.blocks_to_limit_cycle = np.array([m.blocks_to_limit_cycle for m in self.monitors])
        self.log = {name: np.zeros((horizon, n)) for name in ("theta", "theta_link", "tau_s", "u", "tau_d")}
        self.effects = LaneEffects([s.joint.effects for s in setups], horizon)

    def run(self) -> None:
        self._set_up()
        n, joint, batch, controller = self.n, self.joint, self.batch, self.controller
        # live views, made once: state fields are views of the state rows, outputs are
        # refreshed in place after every call
        qpos, ctrl, xfrc = batch.bind("qpos"), batch.bind("ctrl"), batch.bind("xfrc_applied")
        rotor_angle, link_angle = qpos[:, joint.rotor_qpos], qpos[:, joint.link_qpos]
        sensor_rate = batch.bind("qvel")[:, joint.sensor_dof]
        rotor_rate = batch.bind("qvel")[:, joint.rotor_dof]
        rotor_force = batch.bind("qfrc_applied")[:, joint.rotor_dof]
        effects = self.effects
        stepping, logging = effects.stepping, bool(effects.log)
        # the single engine's reads from the state at the tick (jtfsim.sim.sensing), per lane
        sensors = [SensorTorque.of(s.joint) for s in self.setups]
        neg_stiffness = np.array([x.neg_stiffness for x in sensors])
        damping = np.array([x.damping for x in sensors])
        motor_state = batch.bind("act")[:, int(joint.model.actuator_actadr[joint.motor])]
        command, link_torque = ctrl[:, joint.motor], xfrc[:, joint.link_body, 4]
        steps = joint.steps_per_tick
        log_theta, log_link, log_tau, log_u, log_tau_d = (
            self.log[name] for name in ("theta", "theta_link", "tau_s", "u", "tau_d")
        )
        update, bound, sample = controller.update, self.bound, self.sampler.sample
        ref, dist = self.ref, self.dist
        sampling = self.sampler.any_quantised or self.sampler.any_noisy or self.sampler.any_torque_error
        push_disturbance = bool(np.any(dist != 0))  # the applied force starts at zero
        block = self.block
        last_ticks = set((self.n_ticks - 1).tolist())
        lanes = Lanes(n, self.blocks_to_limit_cycle)
        step, call = batch.step, self._call
        with np.errstate(all="ignore"):  # lanes that ended compute on stale values, unused
            for k in range(ref.shape[0]):
                # sample at the tick, from the state
                theta = log_theta[k]
                theta[:] = rotor_angle
                np.add(theta, link_angle, out=log_link[k])
                tau_s = log_tau[k]
                np.subtract(neg_stiffness * link_angle, damping * sensor_rate, out=tau_s)
                theta_m, tau_m = sample(k, theta, tau_s) if sampling else (theta, tau_s)
                ref_k = ref[k]
                u = update(ref_k, theta_m, tau_m)
                log_u[k] = u
                log_tau_d[k] = motor_state
                if logging:
                    effects.record(k, theta, rotor_rate, motor_state)
                # divergence: one vector test; the lanes it flags are sorted out one by one
                ok = (np.abs(ref_k - theta) <= bound) & (u == u)  # a NaN angle or command fails too
                if controller.at_limit.any():
                    lanes.saturated_in_block |= controller.at_limit
                block_end = k % block == block - 1
                if block_end:
                    if self.cancel is not None and self.cancel.is_set():
                        return
                    lanes.block_end()
                if not lanes.all_ok(ok):  # the error test, before the command is applied (the single engine's order)
                    stop = [i for i in lanes.running() if self._error_ends(i, k, theta, u, ref_k)]
                    if stop and lanes.end(stop):
                        break
                command[:] = u
                if push_disturbance:
                    link_torque[:] = dist[k]
                # the whole control period: one call (or one per physics step, with effects' torques)
                if (
                    effects.period(
                        call, step, lanes.ids, steps, (rotor_angle, rotor_rate, rotor_force, motor_state), self.failed
                    )
                    if stepping
                    else call(step, lanes.ids, nstep=steps)
                ) and lanes.end(self.failed):
                    break
                if self._after_physics(k, lanes, block_end, last_ticks):
                    break
        self._report_failures()

    def _error_ends(self, i: int, k: int, theta, u, ref_k) -> bool:
        """The single engine's error test for lane i at tick k; True if the run ends."""
        monitor = self.monitors[i]
        th, ui = float(theta[i]), float(u[i])
        if abs(float(ref_k[i]) - th) <= monitor.max_error_rad and ui == ui:
            return False
        self.finish(i, self._law_failure(i) or self._result(i, monitor.error_exit(k, th, ui)))
        return True

    def _result(self, i: int, ending: Ending) -> RunResult:
        setup, monitor = self.setups[i], self.monitors[i]
        ending = monitor.numerical(ending, self.batch.warning[i])
        ticks = ending.ticks
        log = {name: self.log[name][:ticks, i] for name in self.log}
        timeseries = monitor.timeseries(
            ticks,
            reference=self.ref[:, i],
            disturbance=self.dist[:, i],
            tau_s_measured=self.sampler.measured_torque(i, log["tau_s"]),
            **log,
        )
        timeseries.update(self.effects.columns(i, ticks))
        metrics = monitor.metrics(timeseries, ending)
        return RunResult(setup.scenario, setup.joint.xml, timeseries if self.keep_timeseries else {}, metrics)

