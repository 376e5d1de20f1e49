"""The arm's lockstep engine: many compiled arm scenarios stepped together with `mujoco.batch.Batch`.

Bit-identical to running each alone with `jtfsim.sim.arm.run` (tests compare the time series
with `assert_array_equal`): the same start state and the same tick, joint after joint (sample
each joint's rotor angle and sensor torque at the tick, run its law, log), then the error
test of either joint (the first failing joint's values end the run), the commands, and the
control period's physics steps in one `Batch.step`; the same `Monitor` rules, and the same
float operations in the same order, one array lane per scenario and joint (each joint's laws
through its law class's ``lanes(...)``, `LaneSampler`).

The models of a batch may differ in their fields (payload, link geometry, delay...): those
are expanded per simulation (`jtfsim.sim.batch_models`). A payload pick-up
(`arm.payload.pick_up_s`) writes the payload's mass and inertia into that simulation's own
model fields at its tick, as the single engine writes them into its copy of the model (no
`mj_setConst`, in neither engine).
"""

from __future__ import annotations

import copy

import mujoco
import mujoco.batch
import numpy as np

from jtfsim.arm_setup import ArmSetup
from jtfsim.plant.arm import JOINTS, ArmModel, set_payload
from jtfsim.scenario.mechanism import payload_inertia
from jtfsim.sim import arm
from jtfsim.sim.batch_models import per_simulation_models
from jtfsim.sim.lanes import LaneRun, Lanes, padded
from jtfsim.sim.monitor import Ending, Monitor
from jtfsim.sim.sensing import LaneSampler, SensorErrors, SensorTorque

_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION
_LOGGED = ("theta", "theta_link", "tau_s", "u", "tau_d")


def layout(model: ArmModel) -> tuple:
    """What must agree for two arm models to share a Batch and its tick."""
    m = model.model
    sizes = (m.nq, m.nv, m.nu, m.nactuator, m.na, m.nbody, m.nsensordata, mujoco.mj_stateSize(m, _INTEGRATION))
    return (model.steps_per_tick, *sizes, model.joints, model.payload_body)


def group_key(setup: ArmSetup) -> tuple:
    """What arm setups sharing a batch must agree in: the model layout, the rate, each joint's law kind."""
    return (*layout(setup.arm), setup.scenario.controller.rate_hz, *(type(j.law) for j in setup.joints))


def pick_up_tick(setup: ArmSetup) -> int | None:
    """The tick at which the arm picks its payload up (`jtfsim.sim.arm.run`'s), or None."""
    scenario = setup.scenario
    pick_up = scenario.chain.payload.pick_up_s
    return None if pick_up is None else round(pick_up * scenario.controller.rate_hz)


class ArmLockstepRun(LaneRun):
    """One Batch of arm setups sharing a model layout, a control rate and each joint's law kind."""

    def _set_up(self) -> None:
        """Batch, the joints' lane laws and samplers, initial states and signals."""
        setups, n = self.setups, self.n
        self.monitors = [Monitor.for_scenario(s.scenario) for s in setups]
        self.arm = model = setups[0].arm
        self.batch = mujoco.batch.Batch(model.model, n, nthread=max(1, min(self.nthread, n)), persistent=True)
        per_simulation_models(self.batch, [s.arm for s in setups])
        self.batch.state[:] = np.stack([s.state for s in setups])
        self.laws = []
        for j in range(len(JOINTS)):
            laws = type(setups[0].joints[j].law).lanes([s.joints[j].law for s in setups])
            for lane, s in enumerate(setups):
                if s.joints[j].preset is not None:
                    laws.preset(lane, *s.joints[j].preset)
            self.laws.append(laws)
        self.n_ticks = np.array([s.joints[0].reference.size for s in setups])
        horizon = int(self.n_ticks.max())
        self.ref = [padded([s.joints[j].reference for s in setups], horizon) for j in range(len(JOINTS))]
        resolution = np.array([s.scenario.controller.encoder_resolution_rad for s in setups])
        errors = [SensorErrors.of(s.scenario) for s in setups]
        self.samplers = [
            LaneSampler(
                resolution,
                padded([s.joints[j].sensor_noise for s in setups], horizon),
                np.array([s.joints[j].sensor_noise is not None for s in setups]),
                errors,
            )
            for j in range(len(JOINTS))
        ]
        self.bound = np.array([m.max_error_rad for m in self.monitors])
        self.block = self.monitors[0].block_ticks  # one rate per group
        self.blocks_to_limit_cycle = np.array([m.blocks_to_limit_cycle for m in self.monitors])
        self.log = [{name: np.zeros((horizon, n)) for name in _LOGGED} for _ in JOINTS]
        self.pick_ups: dict[int, list[int]] = {}
        for lane, s in enumerate(setups):
            tick = pick_up_tick(s)
            if tick is not None:
                self.pick_ups.setdefault(tick, []).append(lane)
        if self.pick_ups and self.batch.models is not None:  # a model per simulation: edit copies
            models = self.batch.models
            models = [models] * n if isinstance(models, mujoco.MjModel) else models
            self.models = [copy.copy(m) for m in models]
            self.batch.set_models(self.models)

    def _pick_up(self, lanes: list[int]) -> None:
        """The lanes whose arm picks up its payload at this tick: `set_payload` on their own model."""
        body = self.arm.payload_body
        if self.batch.models is not None:
            for i in lanes:
                set_payload(self.models[i].body(body), self.setups[i].scenario.chain.payload.mass)
            self.batch.set_models(self.models)
            return
        mass, inertia = self.batch.expand("body_mass"), self.batch.expand("body_inertia")
        for i in lanes:
            carried = self.setups[i].scenario.chain.payload.mass
            mass[i, body] = carried
            inertia[i, body] = payload_inertia(carried)

    def run(self) -> None:
        self._set_up()
        n, batch, joints = self.n, self.batch, self.arm.joints
        qpos, qvel, ctrl, act = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl"), batch.bind("act")
        m = self.arm.model
        rotor = [qpos[:, a.rotor_qpos] for a in joints]
        deflection = [qpos[:, a.sensor_qpos] for a in joints]
        sensor_rate = [qvel[:, a.sensor_dof] for a in joints]
        motor_state = [act[:, int(m.actuator_actadr[a.motor])] for a in joints]
        command = [ctrl[:, a.motor] for a in joints]
        sensors = [[SensorTorque.at(s.arm.model, a.sensor_dof) for a in joints] for s in self.setups]
        neg_stiffness = [np.array([x[j].neg_stiffness for x in sensors]) for j in range(len(joints))]
        damping = [np.array([x[j].damping for x in sensors]) for j in range(len(joints))]
        sampling = [s.any_quantised or s.any_noisy or s.any_torque_error for s in self.samplers]
        lanes = list(zip(rotor, deflection, sensor_rate, motor_state, neg_stiffness, damping, sampling,
                         self.samplers, self.laws, self.ref, self.log, strict=True))
        steps, bound, block = self.arm.steps_per_tick, self.bound, self.block
        last_ticks = set((self.n_ticks - 1).tolist())
        state = Lanes(n, self.blocks_to_limit_cycle)
        step, call, pick_ups = batch.step, self._call, self.pick_ups
        with np.errstate(all="ignore"):  # lanes that ended compute on stale values, unused
            for k in range(self.ref[0].shape[0]):
                if k in pick_ups:
                    self._pick_up(pick_ups[k])
                thetas, us, ok = [], [], True
                for angle, bent, rate, motor, stiff, damp, sampled, sampler, law, ref, log in lanes:
                    # joint after joint: sample at the tick, from the state, then the joint's law
                    theta = log["theta"][k]
                    theta[:] = angle
                    np.add(theta, bent, out=log["theta_link"][k])
                    tau_s = log["tau_s"][k]
                    np.subtract(stiff * bent, damp * rate, out=tau_s)
                    theta_m, tau_m = sampler.sample(k, theta, tau_s) if sampled else (theta, tau_s)
                    u = law.update(ref[k], theta_m, tau_m)
                    log["u"][k] = u
                    log["tau_d"][k] = motor
                    ok = ok & (np.abs(ref[k] - theta) <= bound) & (u == u)  # a NaN angle or command fails too
                    if law.at_limit.any():
                        state.saturated_in_block |= law.at_limit
                    thetas.append(theta)
                    us.append(u)
                block_end = k % block == block - 1
                if block_end:
                    if self.cancel is not None and self.cancel.is_set():
                        return
                    state.block_end()
                if not state.all_ok(ok):  # either joint's error test, before the commands are applied
                    stop = [i for i in state.running() if self._error_ends(i, k, thetas, us)]
                    if stop and state.end(stop):
                        break
                for column, u in zip(command, us, strict=True):
                    column[:] = u
                if call(step, state.ids, nstep=steps) and state.end(self.failed):  # the whole control period
                    break
                if self._after_physics(k, state, block_end, last_ticks):
                    break
        self._report_failures()

    def _error_ends(self, i: int, k: int, thetas, us) -> bool:
        """The single engine's error test for lane i at tick k, joint after joint; True if the run ends."""
        monitor = self.monitors[i]
        for j in range(len(JOINTS)):
            th, ui = float(thetas[j][i]), float(us[j][i])
            if not (abs(float(self.ref[j][k, i]) - th) <= monitor.max_error_rad and ui == ui):
                self.finish(i, self._result(i, monitor.error_exit(k, th, ui)))
                return True
        return False

    def _result(self, i: int, ending: Ending):
        monitor = self.monitors[i]
        ending = monitor.numerical(ending, self.batch.warning[i])
        ticks = ending.ticks
        logged = {}
        for j, joint in enumerate(JOINTS):
            log = {name: self.log[j][name][:ticks, i] for name in _LOGGED}
            log["reference"] = self.ref[j][:ticks, i]
            log["tau_s_measured"] = self.samplers[j].measured_torque(i, log["tau_s"])
            logged.update({f"{name}_{joint}": log[name] for name in arm.JOINT_CHANNELS})
        return arm.result(self.setups[i], monitor, ending, logged, self.keep_timeseries)
