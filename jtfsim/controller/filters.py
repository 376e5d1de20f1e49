"""Discrete LTI filters: the one Tustin discretisation, and a fast scalar second-order-section runner.

numpy/scipy only, so the same filters run against MuJoCo, a linear model or a unit test.
scipy.signal (about a second to import) is loaded only by the methods that use it: a gain,
the only filter of a unity or no-feedback run, needs none.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from jtfsim.errors import JtfsimError


@dataclass(frozen=True)
class DiscreteFilter:
    """A discrete transfer function num(z)/den(z), highest power first, den[0] == 1.

    `sections` may carry the filter's second-order sections, computed once (`with_sections`)
    and stored with it, so that a filter read back from a file runs without scipy.signal.
    """

    num: tuple[float, ...]
    den: tuple[float, ...]
    dt: float
    sections: tuple[tuple[float, ...], ...] | None = dataclasses.field(
        default=None, compare=False, repr=False
    )

    @classmethod
    def gain(cls, value: float, dt: float) -> DiscreteFilter:
        """A constant gain (order 0)."""
        return cls((float(value),), (1.0,), dt)

    @classmethod
    def from_continuous(cls, num, den, dt: float, prewarp_hz: float | None = None) -> DiscreteFilter:
        """Tustin (bilinear) image of a proper continuous num(s)/den(s), highest power first.

        Mapped through poles and zeros (`scipy.signal.bilinear_zpk`): better conditioned than
        the polynomial or state-space routes for order-8 filters whose coefficients span 20
        decades. A static gain stays a gain (the bilinear map would add a cancelling pole).
        ``prewarp_hz``: s = w_c/tan(w_c dt/2) (z - 1)/(z + 1), so that Q(z) equals Q(s) exactly
        at that frequency (below Nyquist) instead of at DC only.
        """
        num = np.trim_zeros(np.atleast_1d(np.asarray(num, float)), "f")
        den = np.trim_zeros(np.atleast_1d(np.asarray(den, float)), "f")
        if num.size == 0:
            return cls.gain(0.0, dt)
        if den.size == 0:
            raise JtfsimError("torque_feedback.den: all zeros")
        if num.size > den.size:
            raise JtfsimError(
                f"torque_feedback: numerator degree {num.size - 1} exceeds denominator degree "
                f"{den.size - 1} (not proper)"
            )
        if den.size == 1:
            return cls.gain(num[0] / den[0], dt)
        from scipy import signal

        zeros = np.roots(num) if num.size > 1 else np.zeros(0)
        rate = 1.0 / dt
        if prewarp_hz:
            if not 0 < prewarp_hz < 0.5 / dt:
                raise JtfsimError(f"prewarp frequency {prewarp_hz:g} Hz must lie between 0 and Nyquist {0.5 / dt:g} Hz")
            w = 2 * np.pi * prewarp_hz
            rate = w / (2 * np.tan(w * dt / 2))  # bilinear_zpk maps s = 2 rate (z - 1)/(z + 1)
        zd, pd, kd = signal.bilinear_zpk(zeros, np.roots(den), num[0] / den[0], rate)
        return cls.from_coefficients(np.real(kd * np.poly(zd)), np.real(np.poly(pd)), dt)

    @classmethod
    def from_coefficients(cls, num, den, dt: float) -> DiscreteFilter:
        """Normalise so den[0] == 1 and both polynomials have the same length."""
        num = np.atleast_1d(np.asarray(num, float))
        den = np.atleast_1d(np.asarray(den, float))
        if den[0] == 0:
            raise JtfsimError("discrete filter: leading denominator coefficient is zero")
        n = max(num.size, den.size)
        num = np.concatenate([np.zeros(n - num.size), num]) / den[0]
        den = np.concatenate([den, np.zeros(n - den.size)]) / den[0]
        return cls(tuple(num.tolist()), tuple(den.tolist()), float(dt))

    @property
    def order(self) -> int:
        return len(self.den) - 1

    @property
    def poles(self) -> np.ndarray:
        return np.roots(self.den) if self.order else np.zeros(0)

    def is_stable(self) -> bool:
        """All poles strictly inside the unit circle."""
        return bool(np.all(np.abs(self.poles) < 1.0))

    def frequency_response(self, frequency_hz) -> np.ndarray:
        """Complex response at the given frequencies."""
        z = np.exp(2j * np.pi * np.asarray(frequency_hz, float) * self.dt)
        return np.polyval(self.num, z) / np.polyval(self.den, z)

    def sos(self) -> np.ndarray:
        """Second-order sections (scipy layout: b0 b1 b2 1 a1 a2 per row)."""
        if self.order == 0:
            return np.array([[self.num[0], 0.0, 0.0, 1.0, 0.0, 0.0]])
        if self.sections is not None:
            return np.array(self.sections, dtype=float)
        from scipy import signal

        return signal.tf2sos(self.num, self.den)

    def with_sections(self) -> DiscreteFilter:
        """This filter with its second-order sections computed now and carried along."""
        return dataclasses.replace(self, sections=tuple(tuple(row) for row in self.sos().tolist()))

    def lfilter(self, x) -> np.ndarray:
        """Filter a whole signal from rest (reference path for tests)."""
        from scipy import signal

        return signal.sosfilt(self.sos(), np.asarray(x, float))


class SosRunner:
    """Scalar, allocation-free runner of a DiscreteFilter (transposed direct form II per section).

    Plain Python floats: a 1 kHz loop calls `update` once per tick, and numpy's
    per-call overhead would cost more than the arithmetic.
    """

    __slots__ = ("_gain", "_sections")

    def __init__(self, filt: DiscreteFilter):
        if filt.order == 0:
            self._gain, rows = float(filt.num[0]), []
        else:
            self._gain, rows = 1.0, filt.sos()
        # one list per section: b0 b1 b2 a1 a2, then the two states
        self._sections = [
            [float(b0), float(b1), float(b2), float(a1), float(a2), 0.0, 0.0]
            for b0, b1, b2, _, a1, a2 in rows
        ]

    def reset(self) -> None:
        for section in self._sections:
            section[5] = section[6] = 0.0

    @property
    def gain(self) -> float:
        """The input's gain (1 for a filter with sections)."""
        return self._gain

    def sections(self) -> tuple[tuple[float, ...], ...]:
        """The sections' coefficients (b0, b1, b2, a1, a2), in cascade order."""
        return tuple(tuple(s[:5]) for s in self._sections)

    def update(self, x: float) -> float:
        """Feed one sample, return one output sample."""
        x *= self._gain
        for s in self._sections:
            out = s[0] * x + s[5]
            s[5] = s[1] * x - s[3] * out + s[6]
            s[6] = s[2] * x - s[4] * out
            x = out
        return x
