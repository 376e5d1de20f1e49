"""How both engines apply plant effects (jtfsim.plant.effects): torques per physics step, channels per tick.

The single engine calls the scalar helpers on plain floats; the lockstep engine calls the
same helpers lane by lane (`LaneEffects`), so each lane's effect torques and logged values
are the single engine's, bit for bit. An effect's torque is written into the rotor's
``qfrc_applied`` before each physics step, from the state at that step (the rotor's angle
and rate and the actuator's state, the delivered torque tau_a).
"""

from __future__ import annotations

import numpy as np

from jtfsim.sim.compiled_effects import lane_kernel, log_kernel


def summed_torque(effects, theta: float, omega: float, tau_a: float) -> float:
    """The summed rotor torque of the effects that act at every physics step [N m] (tau_a: the actuator's state)."""
    total = 0.0
    for effect in effects:
        total += effect.torque_at(theta, omega, tau_a)
    return total


def channel_values(effects, theta: float, omega: float, tau_a: float) -> tuple[float, ...]:
    """The effects' logged values at a tick, in channel order."""
    return tuple(value for effect in effects for value in effect.log_at(theta, omega, tau_a))


def channel_columns(effects, rows: list[tuple[float, ...]], ticks: int) -> dict[str, np.ndarray]:
    """The effects' logged channels as named columns of `ticks` samples."""
    names = [name for effect in effects for name in effect.channels]
    values = np.array(rows[:ticks], dtype=float).reshape(-1, len(names))
    return {name: values[:, i].copy() for i, name in enumerate(names)}


def for_run(effects) -> list:
    """The effect objects one run uses (a fresh copy of each effect with state)."""
    return [effect.for_run() for effect in effects]


class LaneEffects:
    """The effects of each lane of a lockstep batch (the lanes share their channel names)."""

    def __init__(self, per_lane: list[tuple], horizon: int):
        per_lane = [for_run(effects) for effects in per_lane]
        self.stepped = [[e for e in effects if e.steps_torque] for effects in per_lane]
        self.logged = [[e for e in effects if e.channels] for effects in per_lane]
        self.stepping = any(self.stepped)
        self._compiled = lane_kernel(self.stepped) if self.stepping else None
        names = [name for e in self.logged[0] for name in e.channels] if per_lane else []
        self.log = {name: np.zeros((horizon, len(per_lane))) for name in names}
        self._compiled_log = log_kernel(self.logged) if names else None

    def record(self, k: int, theta: np.ndarray, rate: np.ndarray, tau_a: np.ndarray) -> None:
        """Tick k's logged values of every lane."""
        if self._compiled_log is not None:  # the same values, compiled (jtfsim.sim.compiled_effects)
            self._compiled_log(theta, rate, tau_a, [values[k] for values in self.log.values()])
            return
        rows = zip(self.logged, theta.tolist(), rate.tolist(), tau_a.tolist(), strict=True)
        for lane, (effects, th, om, ta) in enumerate(rows):
            for name, value in zip(self.log, channel_values(effects, th, om, ta), strict=True):
                self.log[name][k, lane] = value

    def torques(self, rotor) -> None:
        """Every lane's summed per-step torque on its rotor, from `rotor` = (angle, rate, applied
        force, actuator state) views of the batch (written into the applied force)."""
        if self._compiled is not None:
            self._compiled(rotor)  # the same torques, compiled (jtfsim.sim.compiled_effects)
            return
        angle, rate, force, actuator = rotor
        force[:] = [
            summed_torque(effects, th, om, ta)
            for effects, th, om, ta in zip(self.stepped, angle.tolist(), rate.tolist(), actuator.tolist(), strict=True)
        ]

    def columns(self, lane: int, ticks: int) -> dict[str, np.ndarray]:
        """One lane's logged channels."""
        return {name: values[:ticks, lane].copy() for name, values in self.log.items()}


def lane_period(call, step, ids, steps: int, joints, failed: np.ndarray) -> bool:
    """One control period one physics step at a time, each joint's effect torques (`joints`:
    (LaneEffects, rotor views) per joint that has any) written from the state at each step;
    True if MuJoCo raised for some lanes. `call(step, ids, nstep=1)` marks the lanes MuJoCo
    raised for in `failed`, which then step no further."""
    active = np.arange(failed.size, dtype=np.int32) if ids is None else ids
    raised = False
    for _ in range(steps):
        for effects, rotor in joints:
            effects.torques(rotor)
        if call(step, active if raised else ids, nstep=1):
            raised = True
            active = active[~failed[active]]
    return raised
