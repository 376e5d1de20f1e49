"""The error envelope over less than two periods of a periodic forcing traces the forced waveform, not growth."""

import numpy as np

from jtfsim import scenario
from jtfsim.sim.monitor import Ending, Monitor

RATE = 1000.0
ONE_HZ = Monitor.for_scenario(scenario.from_dict({"reference": {"type": "sine", "frequency_hz": 1.0}}))
UNFORCED = Monitor.for_scenario(scenario.from_dict({"reference": {"type": "step", "amplitude": 0.0}}))


def _forced_log(seconds: float, growth_per_s: float = -8.0):
    """A 3.5 Hz mode (e^{growth t}) over a 1 Hz forced response with a strong second harmonic,
    as a robot joint tracks a 1 Hz swing of the other joints (their coupling doubles the frequency)."""
    t = np.arange(round(seconds * RATE)) / RATE
    free = 5e-3 * np.exp(growth_per_s * t) * np.sin(2 * np.pi * 3.5 * t)
    forced = 3e-4 * (np.sin(2 * np.pi * t) + 0.5 * np.sin(4 * np.pi * t + np.pi / 2))
    x, zero = free + forced, np.zeros_like(t)
    return {"t": t, "reference": zero, "theta": -x, "tau_s": 50 * x, "u": zero, "tau_d": zero}


def test_a_periodic_forced_response_within_one_period_is_not_growth():
    # 2 s at 1 Hz: the envelope's later half is one period, whose peaks rise with the waveform's
    # phase (measured +1.07 +- 0.9 /s), while every period of the log repeats the last (closed form)
    ts = _forced_log(2.0)
    m = ONE_HZ.metrics(ts, Ending("", ts["t"].size))
    assert m.growth_rate_per_s > 0.5  # the envelope does read growth here
    assert m.verdict == "stable", m.stability_note


def test_a_growing_mode_under_the_same_forcing_is_still_unstable():
    ts = _forced_log(2.0, growth_per_s=+1.0)
    m = ONE_HZ.metrics(ts, Ending("", ts["t"].size))
    assert m.verdict == "unstable" and m.stable is False


def test_growth_that_is_later_capped_is_unstable_by_the_envelope():
    # an 89 Hz oscillation growing as e^{t} (closed form) until 3.2 s, then held at that amplitude
    # (a nonlinearity caps it), under a 0.5 Hz mode decaying at -0.93 /s, nothing periodic driving:
    # the slowest-mode fit's interval holds zero and the dominant mode's halves disagree (measured
    # +0.16 +- 0.19 /s), so only the envelope (measured +0.58 +- 0.11 /s over the later half) shows
    # the growth, and the worst estimate must count it
    t = np.arange(round(4.0 * RATE)) / RATE
    x = 1e-3 * np.exp(-0.93 * t) * np.sin(2 * np.pi * 0.5 * t + 1) + 1e-5 * np.exp(np.minimum(t, 3.2)) * np.sin(2 * np.pi * 89 * t)
    zero = np.zeros_like(t)
    ts = {"t": t, "reference": zero, "theta": -x, "tau_s": 50 * x, "u": zero, "tau_d": zero}
    m = UNFORCED.metrics(ts, Ending("", t.size))
    assert m.dominant_mode.growth_rate_per_s - m.dominant_mode.growth_uncertainty_per_s <= UNFORCED.growth_threshold_per_s
    assert m.growth_rate_per_s > 0.3  # the envelope reads the growth (e^t before the cap: +1 /s)
    assert m.verdict == "unstable", m.stability_note
    assert "the error envelope grows at" in m.stability_note
