"""The growth rate of a logged run's oscillatory error envelope: the measured side of a stability verdict."""

from __future__ import annotations

import functools
import math

import numpy as np

# the oscillatory modes of interest (10-20 Hz) sit far above any reference used here (<= 1 Hz)
_HIGHPASS_HZ = 3.0
_WINDOW_S = 0.1  # >= one period of the slowest mode of interest
_SKIP_S = 0.2  # start-up transient left out of the fit


@functools.lru_cache(maxsize=8)
def highpass(cutoff_hz: float, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of the second-order Butterworth high-pass, bilinear with the cutoff prewarped.

    The closed form of scipy.signal.butter(2, cutoff_hz, "highpass", fs=rate_hz): with
    K = tan(pi cutoff/rate) and g = 1 + sqrt(2) K + K^2, b = [1, -2, 1]/g and
    a = [1, 2 (K^2 - 1)/g, (1 - sqrt(2) K + K^2)/g].
    """
    k = math.tan(math.pi * cutoff_hz / rate_hz)
    g = 1 + math.sqrt(2) * k + k * k
    return np.array([1.0, -2.0, 1.0]) / g, np.array(
        [1.0, 2 * (k * k - 1) / g, (1 - math.sqrt(2) * k + k * k) / g]
    )


def filter_biquad(b: np.ndarray, a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """y from rest of a0 y_k + a1 y_{k-1} + a2 y_{k-2} = b0 x_k + b1 x_{k-1} + b2 x_{k-2} (a0 = 1).

    The recursion z_k = M z_{k-1} + e1 w_k on z_k = (y_k, y_{k-1}) is summed by recursive
    doubling: after the round with step d each z_k holds its last 2d terms, so log2(n)
    vectorised rounds replace a Python loop over the samples. Rounds stop once M^d has
    decayed below any weight that could show in the output.
    """
    x = np.asarray(x, float)
    w = b[0] * x
    w[1:] += b[1] * x[:-1]
    w[2:] += b[2] * x[:-2]
    z = np.zeros((x.size, 2))
    z[:, 0] = w
    power = np.array([[-a[1], -a[2]], [1.0, 0.0]])
    step = 1
    while step < x.size and np.max(np.abs(power)) > 1e-250:
        z[step:] = z[step:] + z[:-step] @ power.T
        power = power @ power
        step *= 2
    return z[:, 0]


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
    oscillation = filter_biquad(*highpass(_HIGHPASS_HZ, rate_hz), error[:end] - error[0])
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
