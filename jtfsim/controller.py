"""The fixed-rate joint controller: PID on the rotor angle plus positive torque feedback.

numpy only (no MuJoCo), so it runs against MuJoCo, a linear model or a unit test.
u_k = PID(r_k - theta_k) + Q(z) tau_s,k, saturated at the torque limit (DESIGN.md §1).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from jtfsim.filters import DiscreteFilter, SosRunner


@dataclass(frozen=True)
class PidGains:
    """Parallel PID with a first-order filtered derivative (continuous-time gains)."""

    kp: float
    ki: float
    kd: float
    derivative_filter_hz: float
    dt: float

    @property
    def _derivative_coefficients(self) -> tuple[float, float]:
        # Tustin of kd*w s/(s + w): D_k = a D_{k-1} - b (y_k - y_{k-1}) on the measurement
        alpha, w = 2.0 / self.dt, 2.0 * math.pi * self.derivative_filter_hz
        return (alpha - w) / (alpha + w), self.kd * w * alpha / (alpha + w)

    def transfer_function(self) -> DiscreteFilter:
        """C(z) from error to output (with r = 0 the measured-derivative form acts the same)."""
        a, b = self._derivative_coefficients
        half = 0.5 * self.ki * self.dt
        # P: kp;  I: half (z + 1)/(z - 1);  D: b (z - 1)/(z - a)
        p = np.polymul([1.0, -1.0], [1.0, -a]) * self.kp
        i = np.polymul([half, half], [1.0, -a])
        d = np.polymul([b, -b], [1.0, -1.0])
        den = np.polymul([1.0, -1.0], [1.0, -a])
        return DiscreteFilter.from_coefficients(p + i + d, den, self.dt)


class Pid:
    """Discrete PID: Tustin integral with clamping anti-windup, derivative on measurement."""

    __slots__ = ("kp", "_half_ki_dt", "_a", "_b", "_integral", "_derivative", "_last_error",
                 "_last_y", "_started")

    def __init__(self, gains: PidGains):
        self.kp = gains.kp
        self._half_ki_dt = 0.5 * gains.ki * gains.dt
        self._a, self._b = gains._derivative_coefficients
        self.reset()

    def reset(self) -> None:
        self._integral = 0.0
        self._derivative = 0.0
        self._last_error = 0.0
        self._last_y = 0.0
        self._started = False

    def update(self, error: float, y: float) -> float:
        """Tentative output for this tick; call `commit` once the saturation is known."""
        if not self._started:  # no derivative kick on the first sample
            self._last_y, self._last_error, self._started = y, error, True
        self._derivative = self._a * self._derivative - self._b * (y - self._last_y)
        self._last_y = y
        return self.kp * error + self._integral + self._half_ki_dt * (error + self._last_error) + self._derivative

    def commit(self, error: float, saturated_sign: int) -> None:
        """Advance the integrator unless the output is saturated and error pushes further (clamping)."""
        step = self._half_ki_dt * (error + self._last_error)
        if saturated_sign == 0 or (step > 0) != (saturated_sign > 0):
            self._integral += step
        self._last_error = error


class JointController:
    """u = PID(r - theta) + Q tau_s, clipped to +-torque_limit."""

    __slots__ = ("pid", "q", "limit", "_q_is_zero")

    def __init__(self, gains: PidGains, torque_filter: DiscreteFilter, torque_limit: float):
        self.pid = Pid(gains)
        self.q = SosRunner(torque_filter)
        self._q_is_zero = torque_filter.order == 0 and torque_filter.num[0] == 0.0
        self.limit = torque_limit

    def reset(self) -> None:
        self.pid.reset()
        self.q.reset()

    def update(self, reference: float, theta: float, tau_s: float) -> float:
        """One control tick from measured rotor angle and sensor torque."""
        error = reference - theta
        u = self.pid.update(error, theta)
        if not self._q_is_zero:
            u += self.q.update(tau_s)
        limit = self.limit
        if u > limit:
            self.pid.commit(error, 1)
            return limit
        if u < -limit:
            self.pid.commit(error, -1)
            return -limit
        self.pid.commit(error, 0)
        return u


class Sampler:
    """What the controller reads at a tick: seeded sensor noise and encoder quantisation."""

    __slots__ = ("_noise", "_quantum", "_k")

    def __init__(self, n_ticks: int, noise_rms: float, encoder_resolution: float, rng: np.random.Generator):
        self._noise = (rng.standard_normal(n_ticks) * noise_rms).tolist() if noise_rms > 0 else None
        self._quantum = encoder_resolution
        self._k = 0

    def sample(self, theta: float, tau_s: float) -> tuple[float, float]:
        """Measured (theta, tau_s) for the next tick."""
        if self._quantum > 0:
            theta = self._quantum * round(theta / self._quantum)
        if self._noise is not None:
            tau_s = tau_s + self._noise[self._k]
        self._k += 1
        return theta, tau_s
