"""Many scenarios stepped in lockstep with `mujoco.batch.Batch`, under one vectorised controller.

Bit-identical to running each scenario alone with `simulate.run` (tests compare the time
series with `assert_array_equal`): the same initial state, the same per-tick order
(sample at the tick, controller, log, divergence tests, command, the control period's
physics steps), the same divergence tests and the same float operations in the same order, one
array lane per scenario.

How the tick maps onto `Batch` (a persistent batch, one MjData per simulation): as in
`simulate.run`, the sensor torque (-k q - c q', MuJoCo's own qfrc_passive bit for bit) and
the actuator output (the actuator state) are read from the state at the tick, then one
`step(nstep=steps_per_tick)` runs the whole control period. Only state fields are bound,
so nothing is copied out of the batch per call.

Each scenario may compile to its own model (payload radius, delay, stiffness...): the few
model fields that differ are expanded per simulation (`Batch.expand`; `Batch.set_models`
if a field cannot be). Scenarios whose models differ in layout or control rate run as
separate batches. With two or more threads a batch is split into two pipelines on two
Python threads, so one's controller (Python) overlaps the other's physics (C, GIL free).
"""

from __future__ import annotations

import concurrent.futures
import functools
import math
import os
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import mujoco.batch
import numpy as np

from jtfsim import model as joint_model
from jtfsim import stability
from jtfsim.controller import PidGains
from jtfsim.feedback import pid_gains, torque_filter
from jtfsim.filters import DiscreteFilter
from jtfsim.scenario import Scenario
from jtfsim.simulate import CHANNELS, RunResult, prepare, run_metrics

_VEL = mujoco.mjtStage.mjSTAGE_VEL.value
_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


@dataclass(frozen=True)
class CaseFailure:
    """A scenario of a batch that MuJoCo raised for: recorded, the other scenarios go on."""

    scenario: Scenario
    error: str


# --- the vectorised controller ---------------------------------------------------------------


class VectorController:
    """`controller.JointController` over arrays: one lane per scenario, per-lane gains and Q filters.

    The arithmetic is the scalar controller's, operation for operation, so each lane is
    bit-identical to a scalar controller with the same gains and filter.
    """

    def __init__(self, gains: Sequence[PidGains], filters: Sequence[DiscreteFilter], limits: Sequence[float]):
        n = len(gains)
        if not n == len(filters) == len(limits):
            raise ValueError(f"{n} gains, {len(filters)} filters and {len(limits)} limits: need one each")
        self.kp = np.array([g.kp for g in gains], float)
        self.limit = np.array(limits, float)
        self._negative_limit = -self.limit
        self._half_ki_dt = np.array([0.5 * g.ki * g.dt for g in gains], float)
        coefficients = np.array([g._derivative_coefficients for g in gains], float).reshape(n, 2)
        self._a, self._b = coefficients[:, 0].copy(), coefficients[:, 1].copy()
        # constant Q (none, unity, gain): one multiplication, as in the scalar controller
        constant = np.array([f.order == 0 for f in filters], bool)
        self._q_gain = np.array([f.num[0] if f.order == 0 else 1.0 for f in filters], float)
        self._sos_lanes = np.flatnonzero(~constant)
        self._all_sos = bool(self._sos_lanes.size == n)
        sections = [filters[i].sos() for i in self._sos_lanes]
        n_sections = max((s.shape[0] for s in sections), default=0)
        # shorter cascades are padded with identity sections (b0 = 1), exact for finite input
        padded = np.zeros((n_sections, self._sos_lanes.size, 6))
        padded[:, :, 0] = 1.0
        for lane, sos in enumerate(sections):
            padded[: sos.shape[0], lane] = sos
        self._sections = [tuple(padded[s, :, c].copy() for c in (0, 1, 2, 4, 5)) for s in range(n_sections)]
        self.reset()

    @classmethod
    def for_scenarios(
        cls, scenarios: Sequence[Scenario], filters: Sequence[DiscreteFilter]
    ) -> VectorController:
        """The controllers of `scenarios`, with the given Q filters."""
        return cls([pid_gains(s) for s in scenarios], filters, [s.actuator.torque_limit for s in scenarios])

    def reset(self) -> None:
        n = self.kp.size
        self._integral = np.zeros(n)
        self._derivative = np.zeros(n)
        self._last_error = np.zeros(n)
        self._last_y = np.zeros(n)
        self._state = [
            (np.zeros(self._sos_lanes.size), np.zeros(self._sos_lanes.size)) for _ in self._sections
        ]
        self._fresh = np.ones(n, bool)  # lanes whose first sample is still to come
        self.at_limit = np.zeros(n, bool)  # lanes whose last output reached +-limit
        self._any_fresh = True

    def preset(self, lane: int, theta: float, integral: float, derivative: float) -> None:
        """Start lane `lane` in a given state, error zero (`JointController.preset`)."""
        self._last_y[lane], self._last_error[lane] = theta, 0.0
        self._integral[lane], self._derivative[lane] = integral, derivative
        self._fresh[lane] = False
        self._any_fresh = bool(self._fresh.any())

    @property
    def integral(self) -> np.ndarray:
        return self._integral

    def update(self, reference: np.ndarray, theta: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        """One control tick for every lane: u = PID(r - theta) + Q tau_s, clipped."""
        error = reference - theta
        if self._any_fresh:  # no derivative kick on the first sample
            self._last_y = np.where(self._fresh, theta, self._last_y)
            self._last_error = np.where(self._fresh, error, self._last_error)
            self._fresh[:], self._any_fresh = False, False
        self._derivative = derivative = self._a * self._derivative - self._b * (theta - self._last_y)
        self._last_y = theta.copy()
        step = self._half_ki_dt * (error + self._last_error)
        self._last_error = error
        u = self.kp * error + self._integral + step + derivative
        q = tau_s * self._q_gain
        if self._sections:
            y = q if self._all_sos else q[self._sos_lanes]
            for (b0, b1, b2, a1, a2), (z1, z2) in zip(self._sections, self._state, strict=True):
                out = b0 * y + z1
                z1[:] = b1 * y - a1 * out + z2
                z2[:] = b2 * y - a2 * out
                y = out
            if self._all_sos:
                q = y
            else:
                q[self._sos_lanes] = y
        u += q
        # the common tick: no lane at its limit (u == limit counts, as in the run's limit-cycle test)
        at_high, at_low = u >= self.limit, u <= self._negative_limit
        self.at_limit = at_limit = at_high | at_low
        if not at_limit.any():
            self._integral = self._integral + step
            return u
        high, low = u > self.limit, u < self._negative_limit
        # clamping anti-windup: hold the integrator while saturated and the error pushes further
        hold = (high & ~(step < 0)) | (low & ~(step > 0))
        self._integral = np.where(hold, self._integral, self._integral + step)
        u[high] = self.limit[high]
        u[low] = self._negative_limit[low]
        return u


# --- the engine ------------------------------------------------------------------------------


@dataclass
class _Start:
    """simulate.prepare's start of one scenario, with the initial state as a state vector."""

    state: np.ndarray  # mjSTATE_INTEGRATION
    reference: np.ndarray
    disturbance: np.ndarray
    noise: np.ndarray | None  # sensor noise per tick, None: none
    preset: tuple[float, float, float] | None  # JointController.preset(theta, integral, derivative)


def _start(scenario: Scenario, jm: joint_model.JointModel, d: mujoco.MjData | None = None) -> _Start:
    """simulate.run's set-up (simulate.prepare), captured as a state vector.

    `d`: an MjData of a model of the same layout to reuse (reset here, as a new one is).
    """
    m = jm.model
    if d is None:
        d = mujoco.MjData(m)
    else:
        mujoco.mj_resetData(m, d)
    start = prepare(scenario, jm, d)
    state = np.empty(mujoco.mj_stateSize(m, _INTEGRATION))
    mujoco.mj_getState(m, d, state, _INTEGRATION)
    return _Start(
        state,
        np.asarray(start.reference, float),
        np.asarray(start.disturbance, float),
        start.sensor_noise,
        start.preset,
    )


def _padded(columns: Sequence[np.ndarray | None], length: int) -> np.ndarray:
    """(tick, lane) array of per-lane series, zero after each one's end (and for None)."""
    out = np.zeros((length, len(columns)))
    for lane, column in enumerate(columns):
        if column is not None:
            out[: column.size, lane] = column
    return out


def _layout(jm: joint_model.JointModel) -> tuple:
    """What must agree for two models to share a Batch and its tick."""
    m = jm.model
    return (
        jm.steps_per_tick,
        m.nq,
        m.nv,
        m.nu,
        m.na,
        m.nbody,
        m.nsensordata,
        mujoco.mj_stateSize(m, _INTEGRATION),
        jm.rotor_qpos,
        jm.rotor_dof,
        jm.link_qpos,
        jm.sensor_dof,
        jm.motor,
        jm.link_body,
    )


def _model_field(m: mujoco.MjModel, name: str) -> np.ndarray:
    return np.asarray(getattr(m.opt, name[4:])) if name.startswith("opt.") else getattr(m, name)


@functools.cache
def _model_array_names() -> tuple[tuple[str, ...], tuple[str, ...]]:
    """MjModel fields a Batch can expand per simulation, and the other MjModel arrays."""
    expandable = tuple(sorted(mujoco.batch.MODEL_FIELDS))
    probe = mujoco.MjModel.from_xml_string("<mujoco/>")
    others = tuple(
        name
        for name in dir(probe)
        if not name.startswith("_")
        and name not in mujoco.batch.MODEL_FIELDS
        and isinstance(getattr(probe, name, None), np.ndarray)
    )
    return expandable, others


def _per_simulation_models(batch: mujoco.batch.Batch, joint_models: Sequence[joint_model.JointModel]) -> None:
    """Run simulation i on joint_models[i]: expand just the fields that differ, else set_models.

    Expanding a few fields (payload position and the constants compiled from it) keeps
    one shared model in cache and steps faster than a model per simulation; both are
    bit-identical to running each model alone. Models compiled from the same MJCF text
    are the same model, so only one of each is compared.
    """
    template = batch.model
    models = [jm.model for jm in joint_models]
    distinct = [jm.model for jm in {jm.xml: jm for jm in joint_models}.values() if jm.model is not template]
    expandable, others = _model_array_names()

    def differs(name: str) -> bool:
        first = _model_field(template, name).tobytes()
        return any(_model_field(m, name).tobytes() != first for m in distinct)

    # any other MjModel array that differs needs a model per simulation
    if any(differs(name) for name in others):
        batch.set_models(list(models))
        return
    for name in expandable:
        if differs(name):
            batch.expand(name)[:] = np.stack([_model_field(m, name) for m in models])


def default_threads() -> int:
    """CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def run_batch(
    scenarios: Sequence[Scenario],
    *,
    filters: Sequence[DiscreteFilter | None] | None = None,
    models: Sequence[joint_model.JointModel | None] | None = None,
    nthread: int | None = None,
    keep_timeseries: bool = True,
    on_result: Callable[[int, RunResult | CaseFailure], None] | None = None,
) -> list[RunResult | CaseFailure]:
    """Simulate every scenario in lockstep; result i is what `simulate.run(scenarios[i])` returns.

    `filters` and `models` may give each scenario's Q filter and compiled model (None:
    build it). A scenario MuJoCo raised for becomes a CaseFailure and the others go on.
    `on_result(i, result)` is called as each scenario ends (a diverged one ends early).
    With keep_timeseries=False the time series are dropped once the metrics are computed.
    Bad input (a scenario that cannot be built) raises JtfsimError before anything runs.
    """
    n = len(scenarios)
    filters = list(filters) if filters is not None else [None] * n
    models = list(models) if models is not None else [None] * n
    if not n == len(filters) == len(models):
        raise ValueError(f"{n} scenarios, {len(filters)} filters and {len(models)} models: need one each")
    filters = [torque_filter(s) if f is None else f for s, f in zip(scenarios, filters, strict=True)]
    nthread = default_threads() if nthread is None else nthread
    models = _build_models(scenarios, models, nthread)

    groups: dict[tuple, list[int]] = {}
    for i, jm in enumerate(models):
        groups.setdefault((*_layout(jm), scenarios[i].controller.rate_hz), []).append(i)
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
                [scenarios[i] for i in part],
                [filters[i] for i in part],
                [models[i] for i in part],
                threads,
                keep_timeseries,
                lambda j, result, part=part: finish(part[j], result),
            )
            for part, threads in _pipelines(members, nthread)
        ]
        _run_concurrently(runs)
    return out  # type: ignore[return-value]


def _build_models(scenarios, models, nthread: int) -> list[joint_model.JointModel]:
    """The compiled models, building the missing ones on `nthread` threads (compiling frees the GIL)."""
    missing = [i for i, m in enumerate(models) if m is None]
    if len(missing) > 1 and nthread > 1:
        with concurrent.futures.ThreadPoolExecutor(min(nthread, len(missing))) as pool:
            built = list(pool.map(joint_model.build, [scenarios[i] for i in missing]))
    else:
        built = [joint_model.build(scenarios[i]) for i in missing]
    models = list(models)
    for i, jm in zip(missing, built, strict=True):
        models[i] = jm
    return models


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
    """One Batch of scenarios sharing a model layout, a control rate and a tick length."""

    def __init__(self, scenarios, filters, models, nthread, keep_timeseries, finish):
        self.scenarios, self.filters, self.models = scenarios, filters, models
        self.nthread, self.keep_timeseries, self.finish = nthread, keep_timeseries, finish
        self.n = len(scenarios)
        self.cancel: threading.Event | None = None  # set: stop at the next block end

    def _set_up(self) -> None:
        """Batch, controller, initial states and signals (on the run's own thread)."""
        scenarios, models, n = self.scenarios, self.models, self.n
        self.controller = VectorController.for_scenarios(scenarios, self.filters)
        self.jm = jm = models[0]
        self.batch = mujoco.batch.Batch(jm.model, n, nthread=max(1, min(self.nthread, n)), persistent=True)
        _per_simulation_models(self.batch, models)
        scratch = mujoco.MjData(jm.model)  # one MjData for every lane's start: same layout
        starts = [_start(s, m, scratch) for s, m in zip(scenarios, models, strict=True)]
        self.batch.state[:] = np.stack([x.state for x in starts])
        for lane, x in enumerate(starts):
            if x.preset is not None:
                self.controller.preset(lane, *x.preset)
        self.rate = scenarios[0].controller.rate_hz  # one rate per group (see run_batch)
        self.n_ticks = np.array([x.reference.size for x in starts])
        horizon = int(self.n_ticks.max())
        self.ref = _padded([x.reference for x in starts], horizon)
        self.dist = _padded([x.disturbance for x in starts], horizon)
        self.noisy = np.array([x.noise is not None for x in starts])
        self.noise = _padded([x.noise for x in starts], horizon)
        self.quantum = np.array([s.controller.encoder_resolution_rad for s in scenarios])
        self.bound = np.array([s.stability.max_error_rad for s in scenarios])
        self.block = max(1, round(stability.SATURATION_BLOCK_S * self.rate))
        self.blocks_to_limit_cycle = np.array(
            [stability.blocks_to_limit_cycle(s.stability.max_saturated_s) for s in scenarios]
        )
        self.log = {name: np.zeros((horizon, n)) for name in ("theta", "theta_link", "tau_s", "u", "tau_d")}
        self.length = self.n_ticks.copy()
        self.reason = [""] * n
        self.error: list[str | None] = [None] * n
        self.failed = np.zeros(n, bool)

    def run(self) -> None:
        self._set_up()
        n, jm, batch, controller = self.n, self.jm, self.batch, self.controller
        # live views, made once: state fields are views of the state rows, outputs are
        # refreshed in place after every call
        qpos, ctrl, xfrc = batch.bind("qpos"), batch.bind("ctrl"), batch.bind("xfrc_applied")
        rotor_angle, link_angle = qpos[:, jm.rotor_qpos], qpos[:, jm.link_qpos]
        sensor_rate = batch.bind("qvel")[:, jm.sensor_dof]
        # simulate.run's reads from the state at the tick: tau_s = -k q - c q' per lane, and
        # tau_d = the actuator state (only state fields: nothing is copied out per call)
        neg_stiffness = -np.array(
            [float(m.model.jnt_stiffness[m.model.dof_jntid[m.sensor_dof]]) for m in self.models]
        )
        damping = np.array([float(m.model.dof_damping[m.sensor_dof]) for m in self.models])
        motor_state = batch.bind("act")[:, int(jm.model.actuator_actadr[jm.motor])]
        command, link_torque = ctrl[:, jm.motor], xfrc[:, jm.link_body, 4]
        steps = jm.steps_per_tick
        log_theta, log_link, log_tau, log_u, log_tau_d = (
            self.log[name] for name in ("theta", "theta_link", "tau_s", "u", "tau_d")
        )
        update, bound = controller.update, self.bound
        ref, dist, noise, noisy = self.ref, self.dist, self.noise, self.noisy
        all_noisy, any_noisy = bool(noisy.all()), bool(noisy.any())
        quantised = self.quantum > 0
        all_quantised, any_quantised = bool(quantised.all()), bool(quantised.any())
        quantum = np.where(quantised, self.quantum, 1.0)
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
                theta_m, tau_m = theta, tau_s
                if any_quantised:
                    rounded = quantum * np.rint(theta / quantum)
                    theta_m = rounded if all_quantised else np.where(quantised, rounded, theta)
                if any_noisy:
                    tau_m = tau_s + noise[k] if all_noisy else np.where(noisy, tau_s + noise[k], tau_s)
                ref_k = ref[k]
                u = update(ref_k, theta_m, tau_m)
                log_u[k] = u
                log_tau_d[k] = motor_state
                # divergence: one vector test; the lanes it flags are sorted out one by one
                ok = np.abs(ref_k - theta) <= bound  # also catches NaN
                check = not (ok | ended).all() if any_ended else not ok.all()
                if controller.at_limit.any():
                    saturated_in_block |= controller.at_limit
                if k % block == block - 1:
                    if self.cancel is not None and self.cancel.is_set():
                        return
                    saturated_blocks = np.where(saturated_in_block, saturated_blocks + 1, 0)
                    saturated_in_block[:] = False
                    np.greater_equal(saturated_blocks, self.blocks_to_limit_cycle, out=cycle)
                    check = check or bool(cycle.any())
                if check or k in last_ticks:
                    stop = [i for i in np.flatnonzero(~ended) if self._ends(i, k, theta, u, ref_k, cycle)]
                    if stop:
                        ended[stop] = True
                        if ended.all():
                            break
                        any_ended, ids = True, np.flatnonzero(~ended).astype(np.int32)
                command[:] = u
                if push_disturbance:
                    link_torque[:] = dist[k]
                # the whole control period: one call
                if call(step, ids, nstep=steps):
                    ended |= self.failed
                    if ended.all():
                        break
                    any_ended, ids = True, np.flatnonzero(~ended).astype(np.int32)
        for i in np.flatnonzero(self.failed):  # lanes MuJoCo raised for
            self.finish(int(i), CaseFailure(self.scenarios[i], self.error[i]))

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

    def _ends(self, i: int, k: int, theta, u, ref_k, cycle) -> bool:
        """simulate.run's divergence tests for lane i at tick k, in its order; True if the run ends."""
        s = self.scenarios[i]
        th, ui = float(theta[i]), float(u[i])
        if not abs(float(ref_k[i]) - th) <= s.stability.max_error_rad:
            if math.isfinite(th) and math.isfinite(ui):
                self.reason[i] = stability.error_bound_reason(s.stability.max_error_rad)
                self.length[i] = k + 1
            else:
                self.reason[i], self.length[i] = stability.NON_FINITE, k  # that tick is not logged
        elif cycle[i]:
            self.reason[i] = stability.limit_cycle_reason(s.stability.max_saturated_s)
            self.length[i] = k + 1
        elif k + 1 >= self.n_ticks[i]:
            self.length[i] = k + 1
        else:
            return False
        self.finish(i, self._result(i))
        return True

    def _result(self, i: int) -> RunResult:
        s, length = self.scenarios[i], int(self.length[i])
        tau_s = self.log["tau_s"][:length, i]
        columns = {
            "t": np.arange(length) / self.rate,
            "reference": self.ref[:length, i],
            "disturbance": self.dist[:length, i],
            # the same addition the tick made
            "tau_s_measured": tau_s + self.noise[:length, i] if self.noisy[i] else tau_s,
            **{name: self.log[name][:length, i] for name in self.log},
        }
        timeseries = {name: np.array(columns[name], dtype=float) for name in CHANNELS}
        metrics = run_metrics(s, timeseries, self.reason[i])
        return RunResult(s, self.models[i].xml, timeseries if self.keep_timeseries else {}, metrics)
