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
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence

import mujoco
import mujoco.batch
import numpy as np

from jtfsim.setup import Setup
from jtfsim.sim.batch_models import layout, per_simulation_models
from jtfsim.sim.effect_steps import LaneEffects
from jtfsim.sim.monitor import Ending, Monitor
from jtfsim.sim.result import CaseFailure, RunResult
from jtfsim.sim.sensing import LaneSampler, SensorErrors, SensorTorque

_VEL = mujoco.mjtStage.mjSTAGE_VEL.value
_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


# --- the engine ------------------------------------------------------------------------------


def _padded(columns: Sequence[np.ndarray | None], length: int) -> np.ndarray:
    """(tick, lane) array of per-lane series, zero after each one's end (and for None)."""
    out = np.zeros((length, len(columns)))
    for lane, column in enumerate(columns):
        if column is not None:
            out[: column.size, lane] = column
    return out


def default_threads() -> int:
    """CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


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
        key = (*layout(setup.joint), setup.scenario.controller.rate_hz, *_law_and_effects(setup))
        groups.setdefault(key, []).append(i)
    out: list[RunResult | CaseFailure | None] = [None] * n
    lock = threading.Lock()

    def finish(i: int, result: RunResult | CaseFailure) -> None:
        with lock:
            out[i] = result
            if on_result is not None:
                on_result(i, result)

    for members in groups.values():
        runs = [
            _LockstepRun(
                [setups[i] for i in part],
                threads,
                keep_timeseries,
                lambda j, result, part=part: finish(part[j], result),
            )
            for part, threads in _pipelines(members, nthread)
        ]
        _run_concurrently(runs)
    return out  # type: ignore[return-value]


def _law_and_effects(setup: Setup) -> tuple:
    """What else a batch must share: the law's lane kernel, per-step effects, logged channels."""
    effects = setup.joint.effects
    return (
        type(setup.law),
        any(e.steps_torque for e in effects),
        tuple(name for e in effects for name in e.channels),
    )


def _pipelines(members: list[int], nthread: int) -> list[tuple[list[int], int]]:
    """Split a lockstep group into two pipelines sharing the threads, or keep it whole.

    Two batches on two Python threads overlap one's controller arithmetic (Python, holding
    the GIL) with the other's physics (C, without it); with one batch a core idles while
    the controller runs. Each half gets half the threads.
    """
    if nthread < 2 or len(members) < 2:
        return [(members, max(1, nthread))]
    half = (len(members) + 1) // 2
    return [(members[:half], (nthread + 1) // 2), (members[half:], nthread // 2)]


def _run_concurrently(runs: list[_LockstepRun]) -> None:
    """Run lockstep batches on their own threads; Ctrl-C stops them all at the next check."""
    if len(runs) == 1:
        runs[0].run()
        return
    cancel = threading.Event()
    for run in runs:
        run.cancel = cancel
    errors: list[BaseException] = []

    def target(run: _LockstepRun) -> None:
        try:
            run.run()
        except BaseException as err:  # re-raised in the caller's thread
            errors.append(err)
            cancel.set()

    threads = [threading.Thread(target=target, args=(run,), daemon=True) for run in runs]
    for thread in threads:
        thread.start()
    try:
        for thread in threads:
            while thread.is_alive():
                thread.join(0.2)  # a timed join lets KeyboardInterrupt through
    except BaseException:
        cancel.set()
        for thread in threads:
            thread.join()
        raise
    if errors:
        raise errors[0]


class _LockstepRun:
    """One Batch of setups sharing a model layout, a control rate and a tick length."""

    def __init__(self, setups: list[Setup], nthread: int, keep_timeseries: bool, finish):
        self.setups, self.nthread, self.keep_timeseries, self.finish = (
            setups,
            nthread,
            keep_timeseries,
            finish,
        )
        self.n = len(setups)
        self.cancel: threading.Event | None = None  # set: stop at the next block end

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
        self.ref = _padded([x.reference for x in starts], horizon)
        self.dist = _padded([x.disturbance for x in starts], horizon)
        self.sampler = LaneSampler(
            np.array([s.scenario.controller.encoder_resolution_rad for s in setups]),
            _padded([x.sensor_noise for x in starts], horizon),
            np.array([x.sensor_noise is not None for x in starts]),
            [SensorErrors.of(s.scenario) for s in setups],
        )
        self.bound = np.array([m.max_error_rad for m in self.monitors])
        self.block = self.monitors[0].block_ticks  # one rate per group
        self.blocks_to_limit_cycle = np.array([m.blocks_to_limit_cycle for m in self.monitors])
        self.log = {name: np.zeros((horizon, n)) for name in ("theta", "theta_link", "tau_s", "u", "tau_d")}
        self.effects = LaneEffects([s.joint.effects for s in setups], horizon)
        self.error: list[str | None] = [None] * n
        self.failed = np.zeros(n, bool)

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
        saturated_in_block = np.zeros(n, bool)
        saturated_blocks = np.zeros(n, int)
        cycle = np.zeros(n, bool)
        ended = np.zeros(n, bool)
        any_ended = False
        ids = None  # every simulation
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
                check = not (ok | ended).all() if any_ended else not ok.all()
                if controller.at_limit.any():
                    saturated_in_block |= controller.at_limit
                block_end = k % block == block - 1
                if block_end:
                    if self.cancel is not None and self.cancel.is_set():
                        return
                    saturated_blocks = np.where(saturated_in_block, saturated_blocks + 1, 0)
                    saturated_in_block[:] = False
                    np.greater_equal(saturated_blocks, self.blocks_to_limit_cycle, out=cycle)
                if check:  # the error test, before the command is applied (the single engine's order)
                    stop = [i for i in np.flatnonzero(~ended) if self._error_ends(i, k, theta, u, ref_k)]
                    if stop:
                        ended[stop] = True
                        if ended.all():
                            break
                        any_ended, ids = True, np.flatnonzero(~ended).astype(np.int32)
                command[:] = u
                if push_disturbance:
                    link_torque[:] = dist[k]
                # the whole control period: one call (or one per physics step, with effects' torques)
                if (
                    effects.period(
                        call, step, ids, steps, (rotor_angle, rotor_rate, rotor_force, motor_state), self.failed
                    )
                    if stepping
                    else call(step, ids, nstep=steps)
                ):
                    ended |= self.failed
                    if ended.all():
                        break
                    any_ended, ids = True, np.flatnonzero(~ended).astype(np.int32)
                # limit cycles and full durations end after the tick's physics (as in the single engine)
                if (block_end and cycle.any()) or k in last_ticks:
                    stop = [i for i in np.flatnonzero(~ended) if self._late_ends(i, k, cycle)]
                    if stop:
                        ended[stop] = True
                        if ended.all():
                            break
                        any_ended, ids = True, np.flatnonzero(~ended).astype(np.int32)
        for i in np.flatnonzero(self.failed):  # lanes MuJoCo raised for
            self.finish(int(i), CaseFailure(self.setups[i].scenario, self.error[i]))

    def _call(self, method, ids, **kwargs) -> bool:
        """A Batch call; True if MuJoCo raised for some simulations, which are then marked failed."""
        try:
            method(ids, **kwargs)
        except mujoco.batch.SimulationError as err:
            for i in err.ids:
                self.error[i] = f"MuJoCo: {self.batch.error(int(i))}"
                self.failed[i] = True
            return True
        return False

    def _error_ends(self, i: int, k: int, theta, u, ref_k) -> bool:
        """The single engine's error test for lane i at tick k; True if the run ends."""
        monitor = self.monitors[i]
        th, ui = float(theta[i]), float(u[i])
        if abs(float(ref_k[i]) - th) <= monitor.max_error_rad and ui == ui:
            return False
        self.finish(i, self._result(i, monitor.error_exit(k, th, ui)))
        return True

    def _late_ends(self, i: int, k: int, cycle) -> bool:
        """The single engine's tests after tick k's physics for lane i (limit cycle, full duration)."""
        if cycle[i]:
            ending = self.monitors[i].limit_cycle_exit(k)
        elif k + 1 >= self.n_ticks[i]:
            ending = Ending("", k + 1)
        else:
            return False
        self.finish(i, self._result(i, ending))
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

