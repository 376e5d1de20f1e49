"""The discrete PID of the position loop: its gains, the Tustin derivative filter and C(z)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jtfsim.controller.filters import DiscreteFilter
from jtfsim.scenario import Scenario


@dataclass(frozen=True)
class PidGains:
    """Parallel PID with a first-order filtered derivative (continuous-time gains)."""

    kp: float
    ki: float
    kd: float
    derivative_filter_hz: float
    dt: float

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> PidGains:
        """The scenario's PID at its control period."""
        pid = scenario.controller.pid
        return cls(pid.kp, pid.ki, pid.kd, pid.derivative_filter_hz, scenario.control_period_s)

    @property
    def derivative_coefficients(self) -> tuple[float, float]:
        # Tustin of kd*w s/(s + w): D_k = a D_{k-1} - b (y_k - y_{k-1}) on the measurement
        alpha, w = 2.0 / self.dt, 2.0 * math.pi * self.derivative_filter_hz
        return (alpha - w) / (alpha + w), self.kd * w * alpha / (alpha + w)

    def transfer_function(self) -> DiscreteFilter:
        """C(z) from error to output (with r = 0 the measured-derivative form acts the same)."""
        a, b = self.derivative_coefficients
        half = 0.5 * self.ki * self.dt
        # P: kp;  I: half (z + 1)/(z - 1);  D: b (z - 1)/(z - a)
        p = np.polymul([1.0, -1.0], [1.0, -a]) * self.kp
        i = np.polymul([half, half], [1.0, -a])
        d = np.polymul([b, -b], [1.0, -1.0])
        den = np.polymul([1.0, -1.0], [1.0, -a])
        return DiscreteFilter.from_coefficients(p + i + d, den, self.dt)
