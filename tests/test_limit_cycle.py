"""A limit cycle is not stable: an oscillation that grows and then holds its amplitude to the end
of a run that no random input drives, and that no periodic forcing explains (jtfsim.sim.limit_cycle).

The logs are closed forms: a mode e^{sigma t} sin(2 pi f t) growing at the unity loop's rate at
1.1 kg m^2 (+0.655 /s, the sampled linear loop's slowest pole) until a nonlinearity caps it at
t_cap, then held: the linearisation about the operating point grows, so the run is not stable.
"""

import math

import numpy as np
import pytest

from jtfsim import scenario
from jtfsim.sim import limit_cycle
from jtfsim.sim.monitor import Ending, Monitor, unknown_forcing

RATE = 1000.0
GROWTH = 0.655  # /s
CAP_S = 1.5
START = 1e-4  # rad
UNFORCED = Monitor.for_scenario(scenario.from_dict({"reference": {"type": "step", "amplitude": 0.0}}))
HALF_HZ = Monitor.for_scenario(scenario.from_dict({"reference": {"type": "sine", "frequency_hz": 0.5, "amplitude": 0.3}}))


def _log(frequency_hz: float, growth_per_s: float = GROWTH, cap_s: float = CAP_S, forced: float = 0.0, seconds: float = 8.0):
    """The channels of a run whose error is START e^{growth min(t, cap)} sin(2 pi f t) over a
    0.5 Hz forced response of amplitude `forced` (the reference tracked with a lag)."""
    t = np.arange(round(seconds * RATE)) / RATE
    x = START * np.exp(growth_per_s * np.minimum(t, cap_s)) * np.sin(2 * math.pi * frequency_hz * t)
    reference = 0.3 * np.sin(math.pi * t) if forced else np.zeros_like(t)
    error = x + forced * np.sin(math.pi * t - 0.4)
    zero = np.zeros_like(t)
    return {"t": t, "reference": reference, "theta": reference - error, "tau_s": 50 * error, "u": zero, "tau_d": zero}


def _metrics(monitor: Monitor, ts: dict):
    return monitor.metrics(ts, Ending("", ts["t"].size))


def test_a_capped_growth_at_a_whole_number_of_cycles_per_second_is_not_stable():
    # 13 Hz repeats within the 1 s lag that removes an unforced run's steady state, so the
    # slowest-mode fit sees a free response that has "decayed" (before this rule: stable)
    ts = _log(13.0)
    m = _metrics(UNFORCED, ts)
    assert m.stable is False and m.verdict == "unstable", m.stability_note
    assert m.stability_note.startswith("a limit cycle: the tracking error oscillates at 13 Hz")
    cycle = limit_cycle.sustained(ts["t"], -ts["theta"], RATE, UNFORCED.growth_threshold_per_s)
    assert cycle.frequency_hz == pytest.approx(13.0, abs=1e-3)
    # the amplitude it holds, START e^{GROWTH CAP_S} (closed form): measured within 1.2e-5
    assert cycle.amplitude_rad == pytest.approx(START * math.exp(GROWTH * CAP_S), rel=1e-3)
    assert abs(cycle.growth_rate_per_s) <= cycle.half_interval_per_s + limit_cycle.RESOLUTION / 4.0


@pytest.mark.parametrize("frequency_hz", [13.25, 13.31, 41.25])
def test_a_capped_growth_under_a_periodic_forcing_is_not_stable(frequency_hz):
    # off the 0.5 Hz forcing's harmonics (its 2 s period holds 26.5, 26.62 and 82.5 cycles), so
    # the difference over the period keeps them, scaled by 2 |sin(pi f P)|
    ts = _log(frequency_hz, forced=2e-3)
    m = _metrics(HALF_HZ, ts)
    assert m.stable is False, m.stability_note
    assert f"oscillates at {frequency_hz:.4g} Hz" in m.stability_note
    # the cycle's own amplitude, not its difference over the period's (measured within 3.3e-5)
    cycle = limit_cycle.sustained(ts["t"], ts["reference"] - ts["theta"], RATE, HALF_HZ.growth_threshold_per_s, HALF_HZ.excitation_hz)
    assert cycle.amplitude_rad == pytest.approx(START * math.exp(GROWTH * CAP_S), rel=1e-3)


def test_an_oscillation_at_a_harmonic_of_the_forcing_is_the_forcing():
    # 13 Hz is the 26th harmonic of 0.5 Hz: the log cannot tell it from a forced response,
    # which repeats every period; the rule does not call it a limit cycle
    m = _metrics(HALF_HZ, _log(13.0, forced=2e-3))
    assert "limit cycle" not in m.stability_note


@pytest.mark.parametrize("growth", [-0.2, -2.0])
def test_a_decaying_mode_stays_stable(growth):
    # decaying from the start (no cap): the envelope falls by 0.2 x 4 s = 55 % or more over the later half
    for monitor, forced in ((UNFORCED, 0.0), (HALF_HZ, 2e-3)):
        m = _metrics(monitor, _log(13.25, growth_per_s=growth, cap_s=math.inf, forced=forced))
        assert m.verdict == "stable", m.stability_note


def test_a_decay_twice_the_measurements_resolution_is_stable():
    # -0.001 /s shrinks the envelope by 0.4 % over the later half (4 s), twice what the measurement
    # makes of a held sine (limit_cycle.RESOLUTION): it decays, and the loop is stable
    m = _metrics(UNFORCED, _log(13.0, growth_per_s=-0.001, cap_s=math.inf))
    assert m.verdict == "stable", m.stability_note


def test_a_held_oscillation_beside_a_decaying_mode_is_at_least_not_stable():
    # the capped 13 Hz mode with a 13.7 Hz one of 5 % of its amplitude decaying at -0.3 /s: their beat
    # widens the envelope's interval (measured -0.0013 +- 0.0023 /s) over decays the run could
    # tell (0.2 % over the later half, -0.0005 /s): perhaps a limit cycle, undetermined
    ts, beside = _log(13.0), _log(13.7, growth_per_s=-0.3, cap_s=math.inf)
    for name in ("theta", "tau_s"):
        ts[name] = ts[name] + 0.05 * math.exp(GROWTH * CAP_S) * beside[name]
    m = _metrics(UNFORCED, ts)
    assert m.stable is None and m.verdict == "undetermined", m.stability_note
    assert m.stability_note.startswith("perhaps a limit cycle")


def test_two_decaying_modes_that_beat_are_stable():
    # 13 and 13.5 Hz of equal amplitude, both decaying at -0.2 /s: their envelope beats to zero at
    # 0.5 Hz, a ragged line (measured -0.21 +- 0.25 /s over the later half) that tells nothing, not
    # a held oscillation
    ts, beside = _log(13.0, growth_per_s=-0.2, cap_s=math.inf), _log(13.5, growth_per_s=-0.2, cap_s=math.inf)
    for name in ("theta", "tau_s"):
        ts[name] = ts[name] + beside[name]
    m = _metrics(UNFORCED, ts)
    assert m.verdict == "stable", m.stability_note


def test_a_ripple_left_at_a_sensors_quantum_after_the_transient_decayed_is_stable():
    # the start transient decays at -6 /s from 1e-2 rad (to 4e-13 rad over the later half); what
    # holds is a 30 Hz ripple of 1e-7 rad, 1e-5 of the transient (a quantum's chatter about a
    # stable loop), not a grown mode
    ts = _log(13.0, growth_per_s=-6.0, cap_s=math.inf)
    t = ts["t"]
    error = 100 * (ts["reference"] - ts["theta"]) + 1e-7 * np.sin(2 * math.pi * 30.0 * t)
    ts["theta"], ts["tau_s"] = -error, 50 * error
    m = _metrics(UNFORCED, ts)
    assert m.verdict == "stable", m.stability_note


@pytest.mark.parametrize(
    ("values", "unknown"),
    [
        ({"reference": {"type": "noise"}}, True),
        ({"reference": {"type": "ramp", "rate": 0.5}, "plant": {"effects": [{"type": "cogging", "harmonics": [{"periods_per_rev": 16, "amplitude": 0.5}]}]}}, True),
        ({"reference": {"type": "sine"}, "plant": {"effects": [{"type": "cogging", "harmonics": [{"periods_per_rev": 16, "amplitude": 0.5}]}]}}, False),
        ({"reference": {"type": "ramp", "rate": 0.5}}, False),
    ],
)
def test_forcings_the_rule_cannot_remove(values, unknown):
    # a noise reference, and a position-periodic torque under a ramp (a line at 16 x 0.5 / 2 pi Hz
    # that follows the motion): a sustained oscillation there may be forced
    assert unknown_forcing(scenario.from_dict(values)) is unknown


def test_where_the_forcing_is_unknown_the_rule_does_not_apply():
    import dataclasses

    m = _metrics(dataclasses.replace(UNFORCED, unknown_forcing=True), _log(13.0))
    assert "limit cycle" not in m.stability_note


def test_a_limit_cycle_after_a_large_start_transient_is_seen():
    # a 1e-2 rad transient decaying at -6 /s (a step's), then the capped 13 Hz growth holding
    # 2.7e-4 rad: the transient's share in a trend fitted over the whole stretch would leave a
    # smooth residue of 4.5e-5 rad over the later half; the trend refitted there leaves the cycle
    ts, transient = _log(13.0), _log(13.0, growth_per_s=-6.0, cap_s=math.inf)
    for name in ("theta", "tau_s"):
        ts[name] = ts[name] + 100 * transient[name]
    m = _metrics(UNFORCED, ts)
    assert m.stable is False and m.stability_note.startswith("a limit cycle"), m.stability_note
