"""What the controller reads at a tick: the sensor torque formed from the state, then sampled.

The MJCF `torque` sensor is computed in MuJoCo's acceleration stage, after the command must
already be set, so both engines form the identical value from the state at the tick: the
sensor hinge's spring-damper torque ``-k q - c q'``, exactly as MuJoCo forms
``qfrc_passive`` (tests check both against the MJCF sensor). Sampling then quantises the
encoder angle and forms the measured torque: the seeded sensor noise, the offset and its
linear drift (``offset + drift t``) added, then quantised to the sensor's resolution. The scalar and lane forms sit together so
their arithmetic stays the same operation for operation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jtfsim.scenario import Scenario


@dataclass(frozen=True)
class SensorTorque:
    """tau_s = neg_stiffness * q - damping * q' for the sensor hinge's deflection q."""

    neg_stiffness: float  # -k_s as compiled
    damping: float  # c_s as compiled

    @classmethod
    def at(cls, m, sensor_dof: int) -> SensorTorque:
        """The sensor hinge at dof `sensor_dof` of the compiled model `m`."""
        return cls(-float(m.jnt_stiffness[m.dof_jntid[sensor_dof]]), float(m.dof_damping[sensor_dof]))


@dataclass(frozen=True)
class SensorErrors:
    """The torque sensor's imperfections: resolution (0: ideal), offset and its drift, on the tick grid dt."""

    quantum: float = 0.0  # N m
    offset: float = 0.0  # N m at t = 0
    drift: float = 0.0  # N m/s
    dt: float = 1.0  # s, the control period

    @classmethod
    def of(cls, scenario: Scenario) -> SensorErrors:
        c = scenario.controller
        return cls(c.sensor_resolution_nm, c.sensor_offset_nm, c.sensor_drift_nm_per_s, scenario.control_period_s)

    @property
    def biased(self) -> bool:
        return self.offset != 0 or self.drift != 0


IDEAL = SensorErrors()


class Sampler:
    """Measured (theta, tau_s) for one joint: encoder quantisation; noise, offset and drift, torque quantisation."""

    __slots__ = ("_noise", "_quantum", "_k", "_errors", "active")

    def __init__(self, noise: np.ndarray | None, encoder_resolution: float, errors: SensorErrors = IDEAL):
        """`noise`: the sensor noise of each tick [N m] (None: none); 0 resolution: an ideal encoder."""
        self._noise = None if noise is None else noise.tolist()
        self._quantum = encoder_resolution
        self._k = 0
        self._errors = errors if errors.biased or errors.quantum > 0 else None
        # False: sampling is the identity
        self.active = noise is not None or encoder_resolution > 0 or self._errors is not None

    def sample(self, theta: float, tau_s: float) -> tuple[float, float]:
        """Measured (theta, tau_s) for the next tick."""
        if self._quantum > 0:
            steps = theta / self._quantum
            if steps - steps == 0:  # finite: an angle beyond quantum x 1e308 stays as it is
                theta = self._quantum * round(steps)
        if self._noise is not None:
            tau_s = tau_s + self._noise[self._k]
        errors = self._errors
        if errors is not None:
            if errors.biased:
                tau_s = tau_s + (errors.offset + errors.drift * (self._k * errors.dt))
            if errors.quantum > 0:
                steps = tau_s / errors.quantum
                if steps - steps == 0:
                    tau_s = errors.quantum * round(steps)
        self._k += 1
        return theta, tau_s


class LaneSampler:
    """`Sampler` over array lanes: per-lane quanta (0: ideal) and noise (rows: ticks, None: none)."""

    def __init__(self, quanta: np.ndarray, noise: np.ndarray, noisy: np.ndarray, errors: list[SensorErrors] | None = None):
        self.quantised = quanta > 0
        self.all_quantised, self.any_quantised = bool(self.quantised.all()), bool(self.quantised.any())
        self.quantum = np.where(self.quantised, quanta, 1.0)
        self.noise, self.noisy = noise, noisy
        self.all_noisy, self.any_noisy = bool(noisy.all()), bool(noisy.any())
        errors = errors or [IDEAL] * quanta.size
        self.biased = np.array([e.biased for e in errors])
        self.any_biased = bool(self.biased.any())
        self.offset, self.drift = np.array([e.offset for e in errors]), np.array([e.drift for e in errors])
        self.dt = np.array([e.dt for e in errors])
        self.torque_quantised = np.array([e.quantum > 0 for e in errors])
        self.any_torque_quantised = bool(self.torque_quantised.any())
        self.torque_quantum = np.where(self.torque_quantised, [e.quantum for e in errors], 1.0)
        self.any_torque_error = self.any_biased or self.any_torque_quantised

    def sample(self, k: int, theta: np.ndarray, tau_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured (theta, tau_s) of every lane at tick k."""
        if self.any_quantised:
            steps = theta / self.quantum
            # + 0.0: Python's round gives the int 0 where rint gives -0.0; the same zero as `Sampler`
            rounded = np.where(np.isfinite(steps), self.quantum * (np.rint(steps) + 0.0), theta)
            theta = rounded if self.all_quantised else np.where(self.quantised, rounded, theta)
        if self.any_noisy:
            noisy = tau_s + self.noise[k]
            tau_s = noisy if self.all_noisy else np.where(self.noisy, noisy, tau_s)
        if self.any_torque_error:
            tau_s = self._torque_errors(tau_s, k, self.biased, self.torque_quantised, self.offset, self.drift, self.dt,
                                        self.torque_quantum)
        return theta, tau_s

    @staticmethod
    def _torque_errors(tau_s, k, biased, quantised, offset, drift, dt, quantum):
        """Offset and drift, then quantisation, lane by lane (or tick by tick): the scalar `Sampler`'s operations."""
        if np.any(biased):
            tau_s = np.where(biased, tau_s + (offset + drift * (k * dt)), tau_s)
        if np.any(quantised):
            steps = tau_s / quantum
            tau_s = np.where(quantised & np.isfinite(steps), quantum * (np.rint(steps) + 0.0), tau_s)
        return tau_s

    def measured_torque(self, lane: int, tau_s: np.ndarray) -> np.ndarray:
        """The sampled tau_s of one lane's whole log: the same operations the ticks made."""
        measured = tau_s + self.noise[: tau_s.size, lane] if self.noisy[lane] else tau_s
        if self.biased[lane] or self.torque_quantised[lane]:
            measured = self._torque_errors(
                measured, np.arange(tau_s.size), self.biased[lane], self.torque_quantised[lane], self.offset[lane],
                self.drift[lane], self.dt[lane], self.torque_quantum[lane],
            )
        return measured
