"""What the controller reads at a tick: the sensor torque formed from the state, then sampled.

The MJCF `torque` sensor is computed in MuJoCo's acceleration stage, after the command must
already be set, so both engines form the identical value from the state at the tick: the
sensor hinge's spring-damper torque ``-k q - c q'``, exactly as MuJoCo forms
``qfrc_passive`` (tests check both against the MJCF sensor). Sampling then adds the seeded
sensor noise and quantises the encoder angle. The scalar and lane forms sit together so
their arithmetic stays the same operation for operation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jtfsim.plant.mjcf import JointModel


@dataclass(frozen=True)
class SensorTorque:
    """tau_s = neg_stiffness * q - damping * q' for the sensor hinge's deflection q."""

    neg_stiffness: float  # -k_s as compiled
    damping: float  # c_s as compiled

    @classmethod
    def of(cls, joint: JointModel) -> SensorTorque:
        m = joint.model
        return cls(
            -float(m.jnt_stiffness[m.dof_jntid[joint.sensor_dof]]), float(m.dof_damping[joint.sensor_dof])
        )


class Sampler:
    """Measured (theta, tau_s) for one joint: encoder quantisation, then seeded sensor noise."""

    __slots__ = ("_noise", "_quantum", "_k", "active")

    def __init__(self, noise: np.ndarray | None, encoder_resolution: float):
        """`noise`: the sensor noise of each tick [N m] (None: none); 0 resolution: an ideal encoder."""
        self._noise = None if noise is None else noise.tolist()
        self._quantum = encoder_resolution
        self._k = 0
        self.active = noise is not None or encoder_resolution > 0  # False: sampling is the identity

    def sample(self, theta: float, tau_s: float) -> tuple[float, float]:
        """Measured (theta, tau_s) for the next tick."""
        if self._quantum > 0:
            steps = theta / self._quantum
            if steps - steps == 0:  # finite: an angle beyond quantum x 1e308 stays as it is
                theta = self._quantum * round(steps)
        if self._noise is not None:
            tau_s = tau_s + self._noise[self._k]
        self._k += 1
        return theta, tau_s


class LaneSampler:
    """`Sampler` over array lanes: per-lane quanta (0: ideal) and noise (rows: ticks, None: none)."""

    def __init__(self, quanta: np.ndarray, noise: np.ndarray, noisy: np.ndarray):
        self.quantised = quanta > 0
        self.all_quantised, self.any_quantised = bool(self.quantised.all()), bool(self.quantised.any())
        self.quantum = np.where(self.quantised, quanta, 1.0)
        self.noise, self.noisy = noise, noisy
        self.all_noisy, self.any_noisy = bool(noisy.all()), bool(noisy.any())

    def sample(self, k: int, theta: np.ndarray, tau_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured (theta, tau_s) of every lane at tick k."""
        if self.any_quantised:
            steps = theta / self.quantum
            rounded = np.where(np.isfinite(steps), self.quantum * np.rint(steps), theta)
            theta = rounded if self.all_quantised else np.where(self.quantised, rounded, theta)
        if self.any_noisy:
            noisy = tau_s + self.noise[k]
            tau_s = noisy if self.all_noisy else np.where(self.noisy, noisy, tau_s)
        return theta, tau_s

    def measured_torque(self, lane: int, tau_s: np.ndarray) -> np.ndarray:
        """The sampled tau_s of one lane's whole log: the same addition the ticks made."""
        return tau_s + self.noise[: tau_s.size, lane] if self.noisy[lane] else tau_s
