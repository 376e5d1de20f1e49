"""The multisine excitation: equal-amplitude lines on a period's harmonics, Schroeder phases (numpy only).

``r(t) = sum_k a cos(2 pi f_k t + phi_k)`` over the harmonics ``f_k = k / period_s`` in
``[f_min_hz, f_max_hz]``, ``a = rms sqrt(2 / N)`` so the signal's RMS over a period is exactly
``rms``, and Schroeder's phases ``phi_k = -pi k (k - 1) / N`` (k = 1..N), which keep the crest
factor low (about 1.7 for a flat spectrum) without any random draw: the same parameters give
the same signal everywhere, on the bench and in simulation. Periodic over ``period_s``, so a
log of whole periods has no spectral leakage at the excited lines.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from jtfsim.scenario.strict import FREQUENCY, Strict, between

MAX_LINES = 10_000  # each line is summed over every tick


def lines_hz(f_min_hz: float, f_max_hz: float, period_s: float) -> np.ndarray:
    """The excited frequencies [Hz]: the period's harmonics within [f_min_hz, f_max_hz]."""
    first = max(1, math.ceil(f_min_hz * period_s - 1e-9))
    last = math.floor(f_max_hz * period_s + 1e-9)
    return np.arange(first, last + 1) / period_s


def multisine(t: np.ndarray, rms: float, f_min_hz: float, f_max_hz: float, period_s: float) -> np.ndarray:
    """The multisine at times t [s] (module doc); zero when the band holds no harmonic."""
    f = lines_hz(f_min_hz, f_max_hz, period_s)
    n = f.size
    if n == 0:
        return np.zeros_like(np.asarray(t, float))
    k = np.arange(1, n + 1)
    phase = -np.pi * k * (k - 1) / n
    amplitude = rms * math.sqrt(2.0 / n)
    t = np.asarray(t, float)
    out = np.zeros_like(t)
    for fk, pk in zip(f, phase, strict=True):  # line by line: no (ticks x lines) array
        out += np.cos(2 * np.pi * fk * t + pk)
    return amplitude * out


class MultisineRef(Strict):
    """Equal-amplitude lines on the period's harmonics, Schroeder phases (jtfsim/scenario/multisine.py):
    the identification excitation `jtfsim excitation` writes."""

    type: Literal["multisine"]
    rms: between(1e-9, 1e3) = Field(0.001, description="RMS over a period [rad]")
    f_min_hz: FREQUENCY = Field(1.0, description="lowest excited line [Hz]")
    f_max_hz: FREQUENCY = Field(450.0, description="highest excited line [Hz], below Nyquist")
    period_s: between(1e-3, 1e4) = Field(1.0, description="period [s]; the lines are its harmonics")

    @model_validator(mode="after")
    def _band(self) -> MultisineRef:
        if not self.f_min_hz <= self.f_max_hz:
            raise ValueError(f"f_min_hz = {self.f_min_hz} must not exceed f_max_hz = {self.f_max_hz}")
        if (self.f_max_hz - self.f_min_hz) * self.period_s > MAX_LINES:
            raise ValueError(
                f"(f_max_hz - f_min_hz) x period_s = {(self.f_max_hz - self.f_min_hz) * self.period_s:g} lines; "
                f"at most {MAX_LINES}"
            )
        return self
