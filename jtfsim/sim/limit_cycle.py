"""A limit cycle in a run's log: an oscillation that holds its amplitude to the end of a run
that no random input drives, and that no periodic forcing explains.

An unstable loop whose growth a nonlinearity caps short of the torque limit cycle (friction,
a quantum, a wall's chatter, a limit touched briefly) settles to such an oscillation. The
slowest-mode fit can miss it: the difference x(t) - x(t - P) over the forcing's period (1 s
with none) removes any oscillation that repeats within P, so one at a whole number of cycles
per P looks like a steady state that has decayed. Here the forced part is removed by what is
known of it: with no forcing the steady state is constant (or a ramp's settled trend), so only
a quadratic trend is removed; under a periodic forcing whose period P is a whole number of
ticks, the difference over P (a limit cycle at f survives it as a sine of the same f and
2 |sin(pi f P)| times its amplitude); otherwise the forcing's fitted harmonics and the trend
(`modes.remove_deterministic`).

What is left counts only where, over the later half of the stretch, the slope of its log RMS
(in windows of whole cycles of its largest line, at least 0.1 s) is measured to within the
tolerance (half its 95 % interval at most `tolerance_per_s`: a ragged envelope, modes that
beat, tells nothing), its RMS at the end holds `HELD_SHARE` of its largest in the stretch (a
transient decayed to round-off or to a sensor's quantum does not) and stands above
`FLOOR_RAD`. Set against the slowest decay the measurement tells from none (`RESOLUTION` over
the later half), its interval then says: a limit cycle if it lies wholly above (held, or
growing), perhaps one if it holds that decay (the run cannot tell), none if it lies below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jtfsim.sim import modes

MIN_LATER_S = 1.0  # the later half of the stretch must hold at least this much
WINDOW_S = 0.1  # the envelope's windows: the fewest whole cycles of the oscillation that last this long
# the envelope's change over the later half below which it reads as none: twice the largest the
# measurement itself makes of a held sine (measured 1.1e-3 over 4 s at 5-40 Hz: the trend's and
# the windows' leakage), whatever its interval says
RESOLUTION = 2e-3  # an envelope that changes by less than this share over the later half is held
HELD_SHARE = 1e-3  # the oscillation at the end holds at least this share of its largest 0.1 s RMS
FLOOR_RAD = 1e-10  # below any encoder's quantum (a 32-bit one is 1.5e-9 rad): round-off, not motion


@dataclass(frozen=True)
class LimitCycle:
    """The sustained oscillation at the end of a run: its amplitude [rad] (that of a sine of its
    RMS over the last window) and frequency [Hz],
    and the growth rate of its envelope over the later half of the stretch with half its 95 % interval."""

    amplitude_rad: float
    frequency_hz: float
    growth_rate_per_s: float
    half_interval_per_s: float
    # the envelope's whole interval lies above the slowest decay the measurement tells from none
    # (it is held or grows); False: the interval holds such a decay too, and the run cannot tell
    shown: bool = True

    def describe(self) -> str:
        held = "it does not decay" if self.shown else "the run cannot tell whether it decays: a longer run narrows it"
        return (
            f"{'a limit cycle' if self.shown else 'perhaps a limit cycle'}: the tracking error oscillates at "
            f"{self.frequency_hz:.4g} Hz with an amplitude of {self.amplitude_rad:.3g} rad to the end of the run, "
            f"which no periodic forcing explains (its envelope over the later half changes at "
            f"{self.growth_rate_per_s:+.3g} ± {self.half_interval_per_s:.2g} /s: {held})"
        )


def named_in(note: str) -> bool:
    """Whether a run's stability note gives a limit cycle (`LimitCycle.describe`, shown) as its verdict's reason."""
    return note.startswith("a limit cycle:")


def sustained(
    t: np.ndarray, error: np.ndarray, rate_hz: float, tolerance_per_s: float, excitation_hz: tuple[float, ...] = ()
) -> LimitCycle | None:
    """The limit cycle in the tracking error of a deterministic stretch, or None if its free
    part decays (or is round-off, or its envelope or the stretch cannot tell)."""
    if t.size < 2 * MIN_LATER_S * rate_hz:
        return None
    error = np.asarray(error, float)
    left = _unforced(t, error, rate_hz, excitation_hz)
    later = left[left.size // 2 :]
    if later.size < MIN_LATER_S * rate_hz:
        return None
    if left.size == t.size:  # a fitted trend (and harmonics): fitted again on the later half alone, where
        # the start transient's share in it (a decaying sine's mean) leaves no smooth residue
        second = slice(t.size - later.size, t.size)
        later = modes.remove_deterministic(t[second], error[second], excitation_hz, rate_hz)
    frequency = _peak_hz(later, rate_hz)
    # windows of whole cycles of the oscillation: a window's RMS then does not ripple with its phase
    window = max(1, math.ceil(WINDOW_S * frequency)) * rate_hz / frequency if frequency > 0 else WINDOW_S * rate_hz
    whole, held = _window_rms(left, window), _window_rms(later, window)
    if held.size < 4 or not np.all(held > 0):
        return None
    fitted = _log_slope(held, window / rate_hz)
    growth, half = fitted
    end = float(held[-1])
    if half > tolerance_per_s or end < HELD_SHARE * float(whole.max()) or end < FLOOR_RAD:
        return None
    decay = -RESOLUTION / (later.size / rate_hz)  # the slowest decay the measurement tells from none
    if growth + half < decay:
        return None  # it decays
    # held or growing by its whole interval; else the interval holds a decay too: the run cannot tell
    shown = growth - half >= decay
    # the amplitude of a sine of the last window's RMS (the windows hold whole cycles), and, where
    # the difference over the forcing's period P removed the forced part, of the sine it came from
    gain = 1.0 if left.size == t.size else 2 * abs(math.sin(math.pi * frequency * (t.size - left.size) / rate_hz))
    return LimitCycle(math.sqrt(2) * end / gain if gain > 0 else math.inf, frequency, growth, half, shown)


def _window_rms(y: np.ndarray, window: float) -> np.ndarray:
    """The RMS of `y` over consecutive windows of `window` ticks (a fractional length: the sum of
    squares interpolated at the windows' edges)."""
    count = int(y.size // window)
    if count < 1:
        return np.empty(0)
    summed = np.concatenate([[0.0], np.cumsum(y * y)])
    edges = np.interp(np.arange(count + 1) * window, np.arange(summed.size), summed)
    return np.sqrt(np.maximum(np.diff(edges), 0.0) / window)


def _log_slope(rms: np.ndarray, window_s: float) -> tuple[float, float]:
    """(slope [1/s], half its 95 % interval) of the straight line fitted to log(rms) against time."""
    centres = (np.arange(rms.size) + 0.5) * window_s
    slope, intercept = np.polyfit(centres, np.log(rms), 1)
    residual = np.log(rms) - (slope * centres + intercept)
    error = math.sqrt(float(np.sum(residual**2)) / (rms.size - 2) / float(np.sum((centres - centres.mean()) ** 2)))
    return float(slope), modes.Z95 * error


def _unforced(t: np.ndarray, error: np.ndarray, rate_hz: float, excitation_hz: tuple[float, ...]) -> np.ndarray:
    """The tracking error less what the forcing explains (the module's doc says how)."""
    period = modes.common_period(excitation_hz, rate_hz) if excitation_hz else None
    if period is not None and error.size > 2 * period:
        return error[period:] - error[:-period]
    return modes.remove_deterministic(t, error, excitation_hz, rate_hz)


def _peak_hz(y: np.ndarray, rate_hz: float) -> float:
    """The frequency of the largest line of `y`'s spectrum (Hann-windowed, zero-padded eightfold,
    the peak placed between bins by the parabola through the log magnitudes about it); 0 if none."""
    n = 8 * y.size
    spectrum = np.abs(np.fft.rfft((y - y.mean()) * np.hanning(y.size), n))
    spectrum[0] = 0.0
    k = int(np.argmax(spectrum))
    if not (0 < k < spectrum.size - 1 and np.all(spectrum[k - 1 : k + 2] > 0) and np.all(np.isfinite(spectrum[k - 1 : k + 2]))):
        return k * rate_hz / n
    low, mid, high = np.log(spectrum[k - 1 : k + 2])
    curvature = low - 2 * mid + high
    shift = 0.5 * (low - high) / curvature if curvature < 0 else 0.0
    return float((k + shift) * rate_hz / n)
