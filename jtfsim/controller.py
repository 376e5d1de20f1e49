"""The fixed-rate joint controller: PID on the rotor angle plus positive torque feedback.

numpy only (no MuJoCo), so it runs against MuJoCo, a linear model or a unit test.
u_k = PID(r_k - theta_k) + Q(z) tau_s,k, saturated at the torque limit (DESIGN.md §1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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


class JointController:
    """u = PID(r - theta) + Q tau_s, clipped to +-torque_limit.

    PID: Tustin integral with clamping anti-windup (the integrator holds while the
    output is saturated and the error pushes further into the limit), derivative on
    the measurement through a first-order filter. Kept in one method because it runs
    once per tick inside the simulation loop, where each Python call costs.
    """

    __slots__ = (
        "kp",
        "limit",
        "_half_ki_dt",
        "_a",
        "_b",
        "_q",
        "_q_gain",
        "_integral",
        "_derivative",
        "_last_error",
        "_last_y",
        "_started",
    )

    def __init__(self, gains: PidGains, torque_filter: DiscreteFilter, torque_limit: float):
        self.kp = gains.kp
        self.limit = torque_limit
        self._half_ki_dt = 0.5 * gains.ki * gains.dt
        self._a, self._b = gains._derivative_coefficients
        # a constant Q (none, unity, gain) is a multiplication, not a filter call
        self._q_gain = torque_filter.num[0] if torque_filter.order == 0 else None
        self._q = SosRunner(torque_filter)
        self.reset()

    def reset(self) -> None:
        self._q.reset()
        self._integral = 0.0
        self._derivative = 0.0
        self._last_error = 0.0
        self._last_y = 0.0
        self._started = False

    @property
    def integral(self) -> float:
        return self._integral

    def preset(self, theta: float, integral: float, derivative: float) -> None:
        """Start in a given state (a bumpless start on a moving reference), error zero."""
        self._last_y, self._last_error, self._started = theta, 0.0, True
        self._integral, self._derivative = integral, derivative

    def update(self, reference: float, theta: float, tau_s: float) -> float:
        """One control tick from the measured rotor angle and sensor torque."""
        error = reference - theta
        if not self._started:  # no derivative kick on the first sample
            self._last_y, self._last_error, self._started = theta, error, True
        self._derivative = derivative = self._a * self._derivative - self._b * (theta - self._last_y)
        self._last_y = theta
        step = self._half_ki_dt * (error + self._last_error)
        self._last_error = error
        u = self.kp * error + self._integral + step + derivative
        u += tau_s * self._q_gain if self._q_gain is not None else self._q.update(tau_s)
        limit = self.limit
        if u > limit:
            if step < 0:
                self._integral += step
            return limit
        if u < -limit:
            if step > 0:
                self._integral += step
            return -limit
        self._integral += step
        return u


class Sampler:
    """What the controller reads at a tick: seeded sensor noise and encoder quantisation."""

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
            theta = self._quantum * round(theta / self._quantum)
        if self._noise is not None:
            tau_s = tau_s + self._noise[self._k]
        self._k += 1
        return theta, tau_s
