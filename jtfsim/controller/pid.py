"""The discrete PID of the position loop: gains, setpoint weights, the Tustin derivative filter, C(z).

Two-degree-of-freedom parallel form (Åström-Hägglund's setpoint weighting):
``u = kp (b r - y) + ki integral(r - y) + kd D(c r - y)`` with ``D(s) = w s/(s + w)``. The
setpoint weights b and c shape the response to the reference only; the feedback path from
y, and so every pole of the closed loop, is the same for any b and c.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jtfsim.controller.filters import DiscreteFilter
from jtfsim.scenario import Scenario


@dataclass(frozen=True)
class PidGains:
    """Parallel 2-DOF PID with a first-order filtered derivative (continuous-time gains)."""

    kp: float
    ki: float
    kd: float
    derivative_filter_hz: float
    dt: float
    p_weight: float = 1.0  # setpoint weight b of the proportional term
    d_weight: float = 1.0  # setpoint weight c of the derivative term

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> PidGains:
        """The scenario's PID at its control period."""
        pid = scenario.controller.pid
        weight = pid.setpoint_weight
        return cls(
            pid.kp, pid.ki, pid.kd, pid.derivative_filter_hz, scenario.control_period_s, weight.p, weight.d
        )

    @property
    def derivative_coefficients(self) -> tuple[float, float]:
        """(a, g) of the Tustin image of kd w s/(s + w): D_k = a D_{k-1} + g (v_k - v_{k-1}), v = c r - y."""
        alpha, w = 2.0 / self.dt, 2.0 * math.pi * self.derivative_filter_hz
        return (alpha - w) / (alpha + w), self.kd * w * alpha / (alpha + w)

    def _parts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Numerators of P, I, D over the common denominator (z - 1)(z - a), and that denominator."""
        a, g = self.derivative_coefficients
        half = 0.5 * self.ki * self.dt
        # P: kp;  I: half (z + 1)/(z - 1);  D: g (z - 1)/(z - a)
        p = np.convolve([1.0, -1.0], [1.0, -a]) * self.kp
        i = np.convolve([half, half], [1.0, -a])
        d = np.convolve([g, -g], [1.0, -1.0])
        return p, i, d, np.convolve([1.0, -1.0], [1.0, -a])

    def transfer_function(self) -> DiscreteFilter:
        """C(z), the feedback path: from -y to u (the error-to-output PID, whatever the weights)."""
        p, i, d, den = self._parts()
        return DiscreteFilter.from_coefficients(p + i + d, den, self.dt)

    def reference_transfer_function(self) -> DiscreteFilter:
        """C_r(z), the reference path: from r to u, ``kp b + I(z) + c D(z)``."""
        p, i, d, den = self._parts()
        return DiscreteFilter.from_coefficients(self.p_weight * p + i + self.d_weight * d, den, self.dt)
