"""The verdict where the slowest mode cannot be identified: the older estimates decide by their
intervals against zero, so a loop that the best estimate sees grow is never called stable."""

import dataclasses
import math

import numpy as np
import pytest

from jtfsim import scenario
from jtfsim.sim.monitor import Ending, Monitor

RATE = 1000.0
# a sine at pi Hz is no whole number of ticks: its steady state cannot be removed exactly, so
# the slowest mode is not identified and the dominant mode and the envelope decide
PI_HZ = dataclasses.replace(Monitor.for_scenario(scenario.from_dict({})), excitation_hz=(math.pi,))


def _log(growth_per_s: float, seconds: float = 6.0) -> dict:
    """A 13 Hz mode e^{growth t} sin(2 pi 13 t) under a pi Hz forcing (growth known in closed form)."""
    t = np.arange(round(seconds * RATE)) / RATE
    x = 1e-3 * np.exp(growth_per_s * t) * np.sin(2 * math.pi * 13.0 * t) + 2e-4 * np.sin(2 * math.pi * math.pi * t)
    zero = np.zeros_like(t)
    return {"t": t, "reference": zero, "theta": -x, "tau_s": 50 * x, "u": zero, "tau_d": zero}


def _metrics(ts: dict):
    return PI_HZ.metrics(ts, Ending("", ts["t"].size))


@pytest.mark.parametrize("growth", [0.0095, 0.03])
def test_slow_growth_below_the_tolerance_is_not_stable(growth):
    # growing at a fifth of the 0.05 /s tolerance, measured exactly (no noise): the numbers say it grows
    m = _metrics(_log(growth))
    assert m.slowest_mode is None
    mode = m.dominant_mode
    assert mode.growth_rate_per_s == pytest.approx(growth, abs=1e-3)  # ESPRIT on an exact exponential
    assert mode.growth_rate_per_s - mode.growth_uncertainty_per_s > 0  # the interval excludes zero
    assert m.stable is False and m.verdict == "unstable", m.stability_note


def test_slow_decay_is_stable():
    m = _metrics(_log(-0.03))
    assert m.slowest_mode is None
    assert m.verdict == "stable", m.stability_note


@pytest.mark.parametrize(("growth", "uncertainty", "verdict"), [(-0.01, 0.03, None), (0.01, 0.03, None), (-0.04, 0.03, True), (0.04, 0.03, False)])
def test_an_interval_that_holds_zero_decides_nothing(growth, uncertainty, verdict):
    # within the old 0.05 /s tolerance on both ends, yet only an interval clear of zero decides
    assert Monitor._decide_by_sign(growth, uncertainty) is verdict
