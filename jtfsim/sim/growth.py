"""The growth rate of a logged run's oscillatory error envelope: the measured side of a stability verdict."""

from __future__ import annotations

import functools

import numpy as np
from scipy import signal

# the oscillatory modes of interest (10-20 Hz) sit far above any reference used here (<= 1 Hz)
_HIGHPASS_HZ = 3.0
_WINDOW_S = 0.1  # >= one period of the slowest mode of interest
_SKIP_S = 0.2  # start-up transient left out of the fit


@functools.lru_cache(maxsize=8)
def _highpass(rate_hz: float) -> np.ndarray:
    # designed once per rate: sweeps call the fit for every case
    return signal.butter(2, _HIGHPASS_HZ, btype="highpass", fs=rate_hz, output="sos")


def envelope_growth_rate(
    t: np.ndarray, error: np.ndarray, u: np.ndarray, torque_limit: float, rate_hz: float
) -> float | None:
    """Exponential growth rate [1/s] of the oscillatory error envelope, fitted before saturation.

    The error is high-passed to strip the reference-tracking part, split into windows
    of 0.1 s, and log(max |e|) per window over the later half is fitted by a straight line. The fit stops
    at the first tick where u reaches the torque limit, since saturation caps the growth.
    None when fewer than three windows precede saturation: there is nothing to fit.
    """
    saturated = np.flatnonzero(np.abs(u) >= torque_limit * (1 - 1e-9))
    end = saturated[0] if saturated.size else t.size
    per_window = max(1, round(_WINDOW_S * rate_hz))
    skip = round(_SKIP_S * rate_hz)
    if end - skip < 3 * per_window:
        skip = 0
    if end < 3 * per_window:
        return None
    sos = _highpass(rate_hz)
    oscillation = signal.sosfilt(sos, error[:end] - error[0])
    n_windows = (end - skip) // per_window
    segment = np.abs(oscillation[skip : skip + n_windows * per_window]).reshape(n_windows, per_window)
    peak = segment.max(axis=1)
    if not np.all(np.isfinite(peak)) or peak.max() <= 0:
        return 0.0
    floor = peak.max() * 1e-12  # keeps log finite for a signal that decays to round-off
    centres = t[skip : skip + n_windows * per_window].reshape(n_windows, per_window).mean(axis=1)
    # the later half: faster modes excited at start-up have died out by then
    half = slice(n_windows // 2 if n_windows >= 6 else 0, None)
    slope = np.polyfit(centres[half], np.log(np.maximum(peak[half], floor)), 1)[0]
    return float(slope)
